"""Run folders (``runs/EXPERIMENT/seed-N/``): atomic status, the finished rule, the never-overwrite guard."""

from __future__ import annotations

import os
import shutil
import socket
from pathlib import Path

from harness.core.errors import HarnessError

RUNS_DIR = Path("runs")
# What a training run writes; a restart removes exactly these and nothing else.
ARTIFACTS = (
    "config.yaml",
    "episodes.csv",
    "epochs.csv",
    "evaluations.csv",
    "model.zip",
    "test.json",
    "videos",
)
TENSORBOARD_GLOB = "events.out.tfevents.*"
TEST_ON_RENDERER_GLOB = "test-*.json"  # harness.evaluate --renderer: the test on another renderer's frames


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


def running_elsewhere(run_dir: Path) -> bool:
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


def _ours(run_dir: Path) -> list[Path]:
    """The files and folders a run writes, where they exist."""
    names = [run_dir / name for name in (*ARTIFACTS, "status")]
    return (
        [p for p in names if p.exists()]
        + sorted(run_dir.glob(TENSORBOARD_GLOB))
        + sorted(run_dir.glob(TEST_ON_RENDERER_GLOB))
    )


def check_run_dir(run_dir: Path, force: bool = False) -> None:
    """Refuse, before anything is written, a run folder the harness may not use.

    A file; a folder of someone else's files (no ``status``) unless it is empty, or ``force`` is
    given and none of its files has a name the run would write; a finished run unless ``force``; a
    run that a live process is training.
    """
    run_dir = Path(run_dir)
    if run_dir.exists() and not run_dir.is_dir():
        raise HarnessError(f"{run_dir} is a file, not a folder; give --run-dir a folder")
    status = read_status(run_dir)
    if status is None and run_dir.is_dir() and any(run_dir.iterdir()):
        if not force:
            raise HarnessError(
                f"{run_dir} holds files the harness did not write; use a new or empty folder "
                "(or --force to add a run beside them)"
            )
        if clash := _ours(run_dir):
            raise HarnessError(f"{clash[0]} was not written by the harness; move it away first")
    if status == "done" and not force:
        raise HarnessError(f"{run_dir} already holds a finished run; pass --force to train it again")
    if status == "running" and running_elsewhere(run_dir):
        raise HarnessError(f"{run_dir} is being trained by another live process; wait for it or stop it")


def prepare_run_dir(run_dir: Path, force: bool = False) -> None:
    """Make ``run_dir`` ready for a fresh run (after :func:`check_run_dir`'s refusals).

    A killed run (status still ``running``, its process gone), a failed one, or a finished one with
    ``force`` is cleared: only the files a run writes are removed, nothing else in the folder.
    """
    run_dir = Path(run_dir)
    check_run_dir(run_dir, force)
    ours = read_status(run_dir) is not None
    run_dir.mkdir(parents=True, exist_ok=True)
    for path in _ours(run_dir) if ours else []:
        if path.is_dir():
            shutil.rmtree(path)
        else:
            path.unlink()
