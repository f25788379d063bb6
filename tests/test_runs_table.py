"""``python -m harness.runs``: done, trained, failed, running, killed and damaged runs, filters, --compare."""

from __future__ import annotations

import json
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from harness.core.errors import HarnessError
from harness.runfolder.table import compare, table
from harness.runs import main

HEADER = "episode,timesteps,score,reward,loss,accuracy,q_value,epsilon,wall_s\n"


def make_run(runs: Path, experiment: str, seed: int, status: str, mean: float | None = None, rows: int = 3):
    run_dir = runs / experiment / f"seed-{seed}"
    run_dir.mkdir(parents=True)
    (run_dir / "status").write_text(status)
    lines = [f"{i},{i * 30},30,30.0,,,,,{i * 0.5}\n" for i in range(1, rows + 1)]
    (run_dir / "episodes.csv").write_text(HEADER + "".join(lines))
    if mean is not None:
        (run_dir / "test.json").write_text(json.dumps({"mean": mean, "scores": [mean], "episodes": 1}))
    return run_dir


@pytest.fixture
def runs(tmp_path) -> Path:
    runs = tmp_path / "runs"
    for seed, mean in enumerate((100.0, 200.0, 300.0)):
        make_run(runs, "a", seed, "done\n", mean)
    for seed, mean in enumerate((150.0, 260.0, 390.0, 500.0)):
        make_run(runs, "b", seed, "done\n", mean)
    make_run(runs, "c", 0, "failed: ValueError: lr went NaN\n")
    make_run(runs, "c", 1, "done\n")  # trained, not tested
    live = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
    make_run(runs, "c", 2, f"running\npid={live.pid} host={socket.gethostname()}\n", rows=2)
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    make_run(runs, "c", 3, f"running\npid={dead.pid} host={socket.gethostname()}\n", rows=1)
    damaged = make_run(runs, "c", 4, "done\n")
    (damaged / "test.json").write_text("{not json")
    yield runs
    live.kill()
    live.wait()


def test_every_status_is_told_apart_with_progress_and_scores(runs):
    rows = table(runs).set_index(["experiment", "seed"])
    assert rows.loc[("c", 0), "status"] == "failed"
    assert rows.loc[("c", 1), "status"] == "trained"
    assert rows.loc[("c", 2), "status"] == "running"
    assert rows.loc[("c", 3), "status"] == "killed"
    assert rows.loc[("c", 4), "status"] == "damaged"
    assert rows.loc[("a", 2), "status"] == "done" and rows.loc[("a", 2), "test_mean"] == 300.0
    assert rows.loc[("c", 2), "episodes"] == 2 and rows.loc[("c", 2), "timesteps"] == 60
    assert rows.loc[("b", 0), "wall_s"] == 1.5
    assert list(table(runs, experiment="a")["seed"]) == [0, 1, 2]
    assert list(table(runs, status="killed")["seed"]) == [3]


def test_compare_pairs_the_shared_seeds(runs):
    side, summary = compare(runs, "a", "b")
    assert list(side.index) == [0, 1, 2, 3]  # b's seed 3 has no partner: shown, not paired
    assert summary["seeds"] == 3
    assert summary["difference"] == pytest.approx((50 + 60 + 90) / 3)
    assert summary["ci_low"] <= summary["difference"] <= summary["ci_high"]
    with pytest.raises(HarnessError, match="nothing-here has no tested runs"):
        compare(runs, "a", "nothing-here")


def test_cli_prints_the_table_and_reads_files_only(runs, capsys):
    assert main([str(runs), "--experiment", "c"]) == 0
    out = capsys.readouterr().out
    assert all(word in out for word in ("failed", "trained", "running", "killed", "damaged"))
    assert main([str(runs), "--compare", "a", "b"]) == 0
    assert "b - a over 3 shared seeds: 66.7" in capsys.readouterr().out
    script = (
        "import sys; from harness.runs import main; main([sys.argv[1]]);"
        "print(sorted({m.split('.')[0] for m in sys.modules} & {'torch', 'stable_baselines3', 'gymnasium'}))"
    )
    result = subprocess.run([sys.executable, "-c", script, str(runs)], capture_output=True, text=True)
    assert result.returncode == 0 and result.stdout.strip().endswith("[]"), result.stderr
