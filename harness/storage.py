"""Optuna storages: a journal file on one machine, or an RDB URL (PostgreSQL) with heartbeats."""

from __future__ import annotations

import time
from pathlib import Path

import optuna
from optuna.storages import JournalStorage, RDBStorage, RetryHeartbeatStaleTrialCallback
from optuna.storages.journal import JournalFileBackend

from harness.errors import HarnessError


def _rdb_storage(url: str, heartbeat: int, grace: int) -> RDBStorage:
    """RDBStorage with heartbeats; retried when another worker is creating the same tables right now."""
    for attempt in range(6):
        try:
            return RDBStorage(
                url,
                heartbeat_interval=heartbeat,
                grace_period=grace,
                heartbeat_stale_trial_callback=RetryHeartbeatStaleTrialCallback(max_retry=3),
                engine_kwargs={"pool_pre_ping": True},
            )
        except Exception as error:
            racing = "duplicate key" in str(error) or "already exists" in str(error)
            if not racing or attempt == 5:
                raise
            time.sleep(0.5 * (attempt + 1))
    raise AssertionError("unreachable")


def open_storage(url: str | None, study_dir: Path, heartbeat: int, grace: int) -> optuna.storages.BaseStorage:
    """The journal file under ``study_dir`` by default, else an RDB URL with heartbeats."""
    try:
        if url is None or url.endswith(".log"):
            study_dir.mkdir(parents=True, exist_ok=True)
            return JournalStorage(JournalFileBackend(url or str(study_dir / "journal.log")))
        return _rdb_storage(url, heartbeat, grace)
    except Exception as error:  # sqlalchemy and driver errors: a bad or unreachable URL
        reason = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
        raise HarnessError(f"cannot open storage {url}: {reason}") from None
