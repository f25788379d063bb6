"""The quick reproduce run that several test modules compare against (a session fixture)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

COMMAND = ["--quick", "--only", "dqn-initial", "ppo", "--seeds", "2", "--jobs", "1"]


def default_sigint() -> None:
    """SIGINT back to its default in the child, even when the tests run under a shell that ignores it
    (a background job without job control), so that the Ctrl-C test sees what a terminal user sees."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def reproduce(base: Path, *extra: str, **popen) -> subprocess.Popen:
    env = {**os.environ, "SDL_VIDEODRIVER": "dummy"}
    args = [
        sys.executable,
        "-m",
        "harness.reproduce",
        *COMMAND,
        "--runs-dir",
        str(base / "runs"),
        "--results-dir",
        str(base / "results"),
        *extra,
    ]
    popen.setdefault("preexec_fn", default_sigint)
    return subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, **popen)


def finish(process: subprocess.Popen) -> tuple[int, str, str]:
    out, err = process.communicate(timeout=600)
    return process.returncode, out, err


def comparable(results: Path) -> pd.DataFrame:
    return pd.read_csv(results / "summary.csv").drop(columns=["wall_s"])


@pytest.fixture(scope="session")
def uninterrupted(tmp_path_factory) -> Path:
    base = tmp_path_factory.mktemp("uninterrupted")
    code, out, err = finish(reproduce(base))
    assert code == 0, err
    assert "estimated" in out
    return base
