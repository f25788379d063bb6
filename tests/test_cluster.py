"""A real multi-node Ray cluster on 127.0.0.1: reproduce and tuning workers as Ray tasks, a node
killed mid-run, the journal refused on several nodes. Each test starts its own cluster and stops it."""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
import time
from pathlib import Path

import optuna
import pandas as pd
import pytest
import sqlalchemy
from optuna.storages import RetryHeartbeatStaleTrialCallback
from optuna.trial import TrialState

from harness.core.errors import HarnessError
from harness.execution.cluster import SCRATCH_ENV
from harness.execution.reproduce import ReproduceSettings, run
from harness.reproduce import main
from harness.runfolder.status import is_finished
from harness.tuning.outputs import FINISHED
from harness.tuning.tune import TuneSettings, run_study
from tests.quick_run import comparable

pytestmark = pytest.mark.slow  # each test starts a Ray cluster (about 4-12 s of set-up)

ray = pytest.importorskip("ray")  # the [cluster] extra, which make test installs
TINY = str(Path(__file__).parent / "data" / "tiny-study.yaml")
LONG = str(Path(__file__).parent / "data" / "tiny-study-long.yaml")  # trials outlast the kill below


@pytest.fixture
def cluster(tmp_path, monkeypatch):
    """A head node that runs nothing (the driver's) and two 1-CPU worker nodes, all on loopback."""
    from ray.cluster_utils import Cluster

    monkeypatch.setenv(SCRATCH_ENV, str(tmp_path / "scratch"))  # tasks train here, named by node
    (tmp_path / "scratch").mkdir()
    head = {"num_cpus": 0, "node_ip_address": "127.0.0.1", "include_dashboard": False}
    cluster = Cluster(initialize_head=True, head_node_args=head, enable_token_auth=False)
    try:
        workers = [cluster.add_node(num_cpus=1, node_ip_address="127.0.0.1") for _ in range(2)]
        yield cluster, workers
    finally:
        ray.shutdown()
        cluster.shutdown()


def quick_settings(base: Path, address: str) -> ReproduceSettings:
    return ReproduceSettings(
        seeds=2,
        quick=True,
        only=("dqn-initial", "ppo"),
        jobs=1,
        runs_dir=base / "runs",
        results_dir=base / "results",
        ray=address,
        progress=False,
    )


def assert_complete(runs: Path) -> None:
    folders = sorted(p for p in runs.glob("*/*") if p.is_dir())
    assert [f"{p.parent.name}/{p.name}" for p in folders] == [
        f"{e}/seed-{s}" for e in ("dqn-initial", "ppo") for s in (0, 1)
    ]  # no half-installed .incoming folders left beside them
    assert all(is_finished(p) and (p / "model.zip").is_file() for p in folders)
    assert list((runs / "ppo" / "seed-0" / "videos").glob("*.mp4"))


def test_reproduce_on_ray_gives_the_local_table(cluster, tmp_path, uninterrupted):
    head, _ = cluster
    outcome = run(quick_settings(tmp_path, head.address))
    assert outcome.failures == []
    assert_complete(tmp_path / "runs")
    pd.testing.assert_frame_equal(comparable(tmp_path / "results"), comparable(uninterrupted / "results"))


def test_a_node_killed_mid_run_is_retried_and_the_table_is_the_same(cluster, tmp_path, uninterrupted):
    head, workers = cluster
    outcomes: list = []
    driver = threading.Thread(target=lambda: outcomes.append(run(quick_settings(tmp_path, head.address))))
    driver.start()
    deadline = time.time() + 300
    while not (training := [p for p in (tmp_path / "scratch").glob("harness-*/*/seed-*/status")]):
        assert driver.is_alive() and time.time() < deadline
        time.sleep(0.05)
    node = training[0].parents[2].name.split("-")[1]  # harness-<node id prefix>-<random>
    victim = next(w for w in workers if w.node_id.startswith(node))
    head.remove_node(victim, allow_graceful=False)
    driver.join(timeout=600)
    assert outcomes and outcomes[0].failures == []
    assert_complete(tmp_path / "runs")
    pd.testing.assert_frame_equal(comparable(tmp_path / "results"), comparable(uninterrupted / "results"))


def test_tune_workers_on_ray_share_postgres_and_a_killed_nodes_trial_is_retried(
    cluster, tmp_path, monkeypatch, postgres_url
):
    head, workers = cluster
    monkeypatch.chdir(tmp_path)
    settings = TuneSettings(
        LONG, trials=4, jobs=2, storage=postgres_url, study_name="on-ray", heartbeat=1, grace=2,
        progress=False, ray=head.address, validate=0,
    )  # fmt: skip
    outcomes: list = []
    driver = threading.Thread(target=lambda: outcomes.append(run_study(settings)))
    driver.start()
    deadline = time.time() + 300
    running: list = []
    while not running:
        assert driver.is_alive() and time.time() < deadline
        time.sleep(0.2)
        try:
            trials = optuna.load_study(study_name="on-ray", storage=postgres_url).get_trials(
                states=(TrialState.RUNNING,)
            )
        except (KeyError, sqlalchemy.exc.IntegrityError):  # not created yet, or its tables are being made
            continue
        # a trial that has reported no evaluation yet: most of its 5,000 steps are still ahead
        running = [t for t in trials if t.params and "node" in t.user_attrs and not t.intermediate_values]
    time.sleep(1.5)  # a heartbeat is on record
    victim = next(w for w in workers if w.node_id == running[0].user_attrs["node"])
    head.remove_node(victim, allow_graceful=False)
    # A dead node takes its processes with it; a worker process outlives its raylet here for a while
    # (until it notices), long enough to finish a short trial, so it goes too.
    with contextlib.suppress(ProcessLookupError):
        os.kill(int(running[0].user_attrs["worker"].rsplit(":", 1)[1]), signal.SIGKILL)
    driver.join(timeout=600)
    assert outcomes and outcomes[0].finished >= 4
    study = optuna.load_study(study_name="on-ray", storage=postgres_url)
    killed = study.trials[running[0].number]
    assert killed.state == TrialState.FAIL
    retried = [
        t for t in study.trials if RetryHeartbeatStaleTrialCallback.retried_trial_number(t) == killed.number
    ]
    # retried by a worker that started another trial after the grace period, else queued for the next
    # run when the study reached its count first (settle_running, at the end of run_study)
    assert retried and retried[0].params == killed.params
    assert retried[0].state in (*FINISHED, TrialState.WAITING)
    assert not study.get_trials(states=(TrialState.RUNNING,))


def test_a_journal_file_is_refused_on_a_multi_node_cluster(cluster, tmp_path, monkeypatch):
    head, _ = cluster
    monkeypatch.chdir(tmp_path)
    with pytest.raises(HarnessError, match="journal file is only safe on one machine .* 3 nodes"):
        run_study(TuneSettings(TINY, trials=1, jobs=2, ray=head.address, progress=False, validate=0))
    assert not (tmp_path / "runs").exists()


def test_without_ray_the_cli_says_what_to_install(monkeypatch, capsys, tmp_path):
    monkeypatch.setitem(sys.modules, "ray", None)  # as if the extra were not installed
    from harness.core.cli import run_cli

    code = run_cli("python -m harness.reproduce", main, ["--ray", "auto", "--runs-dir", str(tmp_path / "r")])
    assert code == 2
    assert capsys.readouterr().err == (
        "python -m harness.reproduce: error: --ray needs Ray: pip install -e '.[cluster]' (Ray 2.61)\n"
    )
    assert not (tmp_path / "r").exists()


def test_an_installed_run_replaces_only_the_harness_files_of_a_restarted_folder(tmp_path):
    from harness.execution.cluster import _archive, install_run

    finished = tmp_path / "finished"
    finished.mkdir()
    (finished / "status").write_text("done\n")
    (finished / "config.yaml").write_text("method: dqn\n")
    target = tmp_path / "runs" / "dqn-initial" / "seed-0"
    target.mkdir(parents=True)
    (target / "status").write_text("failed: interrupted\n")  # a failed run of ours
    (target / "episodes.csv").write_text("stale\n")
    (target / "notes.txt").write_text("mine")
    install_run(_archive(finished), target)
    assert sorted(p.name for p in target.iterdir()) == ["config.yaml", "notes.txt", "status"]
    assert (target / "status").read_text() == "done\n" and (target / "notes.txt").read_text() == "mine"
    assert [p.name for p in target.parent.iterdir()] == ["seed-0"]  # no .incoming folder left
    fresh = tmp_path / "runs" / "dqn-initial" / "seed-1"
    install_run(_archive(finished), fresh)
    assert sorted(p.name for p in fresh.iterdir()) == ["config.yaml", "status"]
