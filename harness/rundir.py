"""Run folders (``runs/EXPERIMENT/seed-N/``): atomic status, the finished rule, the never-overwrite guard."""

from __future__ import annotations

import os
import shutil
import socket
from pathlib import Path

from harness.errors import HarnessError

RUNS_DIR = Path("runs")
# What a training run writes; a restart removes exactly these and nothing else.
ARTIFACTS = ("config.yaml", "episodes.csv", "epochs.csv", "model.zip", "test.json", "videos")
TENSORBOARD_GLOB = "events.out.tfevents.*"


def default_run_dir(experiment: str, seed: int) -> Path:
    return RUNS_DIR / experiment / f"seed-{seed}"


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file and a rename, so readers never see half."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def read_status(run_dir: Path) -> str | None:
    """``running``, ``done``, ``failed`` or None when the folder holds no run."""
    path = Path(run_dir) / "status"
    if not path.is_file():
        return None
    words = path.read_text().split()
    return words[0].rstrip(":") if words else None


def is_finished(run_dir: Path) -> bool:
    """The one "finished run" rule: trained to the end (status done) and tested (test.json)."""
    return read_status(run_dir) == "done" and (Path(run_dir) / "test.json").is_file()


def set_status(run_dir: Path, state: str, reason: str = "") -> None:
    """Write ``running`` (with pid and host), ``done`` or ``failed: reason`` atomically."""
    if state == "running":
        text = f"running\npid={os.getpid()} host={socket.gethostname()}\n"
    elif state == "failed":
        text = f"failed: {' '.join(reason.split()) or 'unknown reason'}\n"
    else:
        text = f"{state}\n"
    write_atomic(Path(run_dir) / "status", text)


def _running_elsewhere(run_dir: Path) -> bool:
    """True when the status names a live process on this host (a run in progress, not a killed one)."""
    fields = dict(f.split("=", 1) for f in (Path(run_dir) / "status").read_text().split()[1:] if "=" in f)
    if fields.get("host") != socket.gethostname() or not fields.get("pid", "").isdigit():
        return False
    try:
        os.kill(int(fields["pid"]), 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return int(fields["pid"]) != os.getpid()


def prepare_run_dir(run_dir: Path, force: bool = False) -> None:
    """Make ``run_dir`` ready for a fresh run.

    A finished run is kept unless ``force``; a live run is never touched; a killed run (status still
    ``running``, its process gone) or a failed one is cleared and restarted.
    """
    run_dir = Path(run_dir)
    status = read_status(run_dir)
    if status == "done" and not force:
        raise HarnessError(f"{run_dir} already holds a finished run; pass --force to train it again")
    if status == "running" and _running_elsewhere(run_dir):
        raise HarnessError(f"{run_dir} is being trained by another live process; wait for it or stop it")
    run_dir.mkdir(parents=True, exist_ok=True)
    for name in ARTIFACTS:
        path = run_dir / name
        if path.is_dir():
            shutil.rmtree(path)
        elif path.exists():
            path.unlink()
    for path in run_dir.glob(TENSORBOARD_GLOB):
        path.unlink()
