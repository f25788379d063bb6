"""Optuna storages: a journal file on one machine, or an RDB URL (PostgreSQL) with heartbeats.

Storage URLs may carry a password. It is never printed, logged or stored: :func:`redact` is the
only form that reaches output, and error messages have it scrubbed. ``postgresql://`` (which
SQLAlchemy 2 maps to psycopg 3) is served by psycopg2 when psycopg 3 is not installed.
"""

from __future__ import annotations

import importlib.util
import time
import warnings
from pathlib import Path

import optuna
from optuna.exceptions import ExperimentalWarning
from optuna.storages import JournalStorage, RDBStorage, RetryHeartbeatStaleTrialCallback
from optuna.storages.journal import JournalFileBackend
from sqlalchemy.engine import make_url
from sqlalchemy.exc import ArgumentError

from harness.core.errors import HarnessError

DRIVERS = {"postgresql+psycopg": "psycopg", "postgresql+psycopg2": "psycopg2", "mysql+pymysql": "pymysql"}


def is_journal(url: str | None) -> bool:
    return url is None or url.endswith(".log")


def redact(url: str) -> str:
    """``url`` with any password shown as ***."""
    if is_journal(url):
        return url
    try:
        return make_url(url).render_as_string(hide_password=True)
    except ArgumentError:
        return "<a storage URL that does not parse>"


def _password(url: str) -> str | None:
    try:
        return None if is_journal(url) else make_url(url).password
    except ArgumentError:
        return None


def scrub(text: str, url: str) -> str:
    """``text`` with the URL's password, if any, replaced by ***."""
    password = _password(url)
    return text.replace(str(password), "***") if password else text


def normalize(url: str) -> str:
    """``postgresql://`` served by psycopg2 where psycopg 3 is missing; one clear error per bad URL."""
    try:
        parsed = make_url(url)
    except ArgumentError:
        raise HarnessError(
            "--storage is not a URL SQLAlchemy can parse (dialect+driver://user@host/db)"
        ) from None
    if parsed.drivername == "postgresql" and importlib.util.find_spec("psycopg") is None:
        parsed = parsed.set(drivername="postgresql+psycopg2")
    module = DRIVERS.get(parsed.drivername)
    if module and importlib.util.find_spec(module) is None:
        raise HarnessError(
            f"the storage driver {module} for {parsed.drivername}:// is not installed: pip install {module}"
        )
    return parsed.render_as_string(hide_password=False)


def _rdb_storage(url: str, heartbeat: int, grace: int) -> RDBStorage:
    """RDBStorage with heartbeats; retried when another worker is creating the same tables right now."""
    for attempt in range(6):
        try:
            with warnings.catch_warnings():  # heartbeats are Optuna's "experimental" feature, used on purpose
                warnings.simplefilter("ignore", ExperimentalWarning)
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


def settle_running(study: optuna.Study, storage: optuna.storages.BaseStorage) -> int:
    """Fail the trials whose worker died, once their heartbeat is stale; returns how many stay running.

    Optuna fails a stale trial (and :class:`RetryHeartbeatStaleTrialCallback` queues its retry) only
    when some worker starts another trial. A worker killed near the end of a study leaves its trial
    RUNNING for good; this waits at most one grace period plus a heartbeat for such trials, so the
    study ends with them failed and their retries waiting for the next run. Trials that keep beating
    (another machine's workers) are left alone.
    """
    if not isinstance(storage, RDBStorage) or storage.get_heartbeat_interval() is None:
        return 0
    beat = storage.heartbeat_interval or 0
    deadline = time.monotonic() + (storage.grace_period or 2 * beat) + beat + 1
    while True:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ExperimentalWarning)
            optuna.storages.fail_stale_trials(study)
        running = len(study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.RUNNING,)))
        if not running or time.monotonic() > deadline:
            return running
        time.sleep(0.5)


def open_storage(url: str | None, study_dir: Path, heartbeat: int, grace: int) -> optuna.storages.BaseStorage:
    """The journal file under ``study_dir`` by default, else an RDB URL with heartbeats."""
    if url is None or is_journal(url):
        path = Path(url) if url else study_dir / "journal.log"
        path.parent.mkdir(parents=True, exist_ok=True)  # a new study's folder, as for the default
        return JournalStorage(JournalFileBackend(str(path)))
    full = normalize(url)
    try:
        return _rdb_storage(full, heartbeat, grace)
    except Exception as error:  # sqlalchemy and driver errors: a bad or unreachable URL
        text = str(error).strip()
        reason = text.splitlines()[0] if text else type(error).__name__
        raise HarnessError(scrub(f"cannot open storage {redact(url)}: {reason}", url)) from None
