"""Optuna studies: search spaces, resume, pruning, NaN trials, PostgreSQL workers, a killed worker."""

from __future__ import annotations

import os
import signal
import statistics
import subprocess
import sys
import threading
import time
from pathlib import Path

import optuna
import pytest
import torch as th
import yaml
from optuna.storages import JournalStorage, RetryHeartbeatStaleTrialCallback
from optuna.storages.journal import JournalFileBackend
from optuna.trial import TrialState

from harness.config.experiment import STATE_TEST_BATCH, load_experiment
from harness.core.errors import HarnessError
from harness.core.yamlio import read_mapping
from harness.envs.make import make_vec_env
from harness.training.build import build_model
from harness.tuning.objective import TrialGuard, objective_value, run_trial, value_bound
from harness.tuning.outputs import FINISHED
from harness.tuning.study import STUDIES_DIR, build_config, first_choices, load_study
from harness.tuning.tune import TuneSettings, enqueued_params, run_study
from tests.quick_run import default_sigint

ROOT = Path(__file__).resolve().parent.parent

DATA = Path(__file__).parent / "data"
TINY, NAN = str(DATA / "tiny-study.yaml"), str(DATA / "nan-study.yaml")
LONG = str(DATA / "tiny-study-long.yaml")  # 5,000-step trials


def tune(*args: str, cwd: Path, wait: bool = True, **popen):
    validation = () if "--validate" in args else ("--no-validate",)  # on by default; most tests skip it
    command = [sys.executable, "-m", "harness.tune", *args, "--no-progress", *validation]
    env = {**os.environ, "SDL_VIDEODRIVER": "dummy", "PYTHONPATH": str(Path(__file__).parent.parent)}
    if not wait:
        return subprocess.Popen(
            command, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **popen
        )
    return subprocess.run(command, cwd=cwd, env=env, capture_output=True, text=True, timeout=600)


def journal_study(cwd: Path, name: str) -> optuna.Study:
    storage = JournalStorage(JournalFileBackend(str(cwd / "runs" / "studies" / name / "journal.log")))
    return optuna.load_study(study_name=name, storage=storage)


def states(study: optuna.Study) -> list[TrialState]:
    return [t.state for t in study.get_trials(deepcopy=False)]


def test_every_study_file_parses_and_ddqn_starts_from_the_paper():
    names = {p.stem for p in STUDIES_DIR.glob("*.yaml")}
    assert names == {"dqn", "ddqn", "dueling-ddqn", "ppo", "qrdqn", "pixel-ppo"}  # one file a method
    for name in names:
        study = load_study(name)
        assert study.n_evals >= 5  # enough evaluations for the pruner to act
        for experiment in study.enqueue:  # each known good configuration is a point of the space
            assert enqueued_params(study, experiment)
    ddqn = load_study("ddqn").space
    assert ddqn["algo.tau"]["choices"] == [0.9, 0.99, 1.0]
    assert set(ddqn["optimizer"]["choices"]) == {"rmsprop", "adam", "adam_amsgrad"}
    assert ddqn["optimizer"]["choices"]["adam_amsgrad"]["policy.optimizer_kwargs"]["amsgrad"] is True
    ppo_study = load_study("ppo")
    ppo = ppo_study.space
    assert {
        "algo.learning_rate",
        "algo.vf_learning_rate",
        "rollout",
        "algo.gamma",
        "algo.gae_lambda",
        "algo.clip_range",
        "algo.n_epochs",
        "algo.vf_n_epochs",
        "algo.target_kl",
    } <= set(ppo)
    # the paper's rollout (one env, 400 steps) stays a choice; trial.test reaches every trial's config
    assert ppo["rollout"]["choices"]["1x400"] == {"env.n_envs": 1, "algo.n_steps": 400}
    params = first_choices(ppo) | {"rollout": "8x50"}
    trial_config = build_config(ppo_study, params)
    assert (trial_config.env.n_envs, trial_config.algo["n_steps"], trial_config.test_batch) == (8, 50, 10)
    assert load_experiment("ppo").test_batch == STATE_TEST_BATCH  # the base row itself is left as it is


@pytest.mark.parametrize(
    ("space", "message"),
    [
        (
            "algo.learning_rate: {type: float, low: 1.0, high: 0.1}",
            "space.algo.learning_rate: needs numeric low < high",
        ),
        ("algo.gamma: {type: normal, low: 0.9, high: 0.99}", "space.algo.gamma: needs type"),
        ("algo.no_such_key: {type: int, low: 1, high: 2}", "unknown key algo.no_such_key"),
        ("optimizer: {type: categorical, choices: [adam, sgd]}", "space.optimizer: a bundle"),
        ("algo.batch_size: {type: categorical, choices: []}", "space.algo.batch_size: needs choices"),
    ],
)
def test_malformed_study_fails_naming_the_key(tmp_path, space, message):
    path = tmp_path / "bad.yaml"
    path.write_text(
        "method: ddqn\nbase: ddqn-initial\ntrial: {budget: {timesteps: 1000}, eval_every: 100, "
        f"eval_episodes: 2}}\nspace:\n  {space}\n"
    )
    with pytest.raises(HarnessError, match=message):
        load_study(str(path))


@pytest.mark.parametrize(
    ("trial_line", "message"),
    [
        ("test: 5", "trial.test must be a mapping"),
        ("test: {batch: 0}", "batch"),
        ("test: {frames: 2}", "frames"),
        ("objective: best", "trial.objective must be one of schedule, final"),
        ("final_episodes: 0", "final_episodes"),
        ("wall_limit: -3", "trial.wall_limit must be a positive number"),
    ],
)
def test_a_bad_trial_section_fails_naming_the_key(tmp_path, trial_line, message):
    path = tmp_path / "bad.yaml"
    path.write_text(
        "method: ddqn\nbase: ddqn-initial\ntrial: {budget: {timesteps: 1000}, eval_every: 100, "
        f"eval_episodes: 2, {trial_line}}}\n"
        "space:\n  algo.gamma: {type: float, low: 0.9, high: 0.99}\n"
    )
    with pytest.raises(HarnessError, match=message):
        load_study(str(path))


@pytest.mark.slow
def test_resume_adds_exactly_the_missing_trials(tmp_path):
    first = tune(TINY, "--trials", "3", cwd=tmp_path)
    assert first.returncode == 0, first.stderr
    assert (
        len(journal_study(tmp_path, "tiny-study").get_trials(states=(TrialState.COMPLETE, TrialState.PRUNED)))
        == 3
    )
    second = tune(TINY, "--trials", "5", cwd=tmp_path)
    assert second.returncode == 0, second.stderr
    assert "3 of 5 trials finished" in second.stdout
    study = journal_study(tmp_path, "tiny-study")
    assert len(study.trials) == 5 and all(
        s in (TrialState.COMPLETE, TrialState.PRUNED) for s in states(study)
    )
    out = tmp_path / "runs" / "studies" / "tiny-study"
    assert len((out / "trials.csv").read_text().strip().splitlines()) == 6
    assert (out / "history.png").stat().st_size > 5000 and (out / "importance.png").stat().st_size > 5000
    assert list((out / "tensorboard").rglob("events.out.tfevents.*"))
    best = load_experiment(str(out / "best.yaml"))  # a ready experiment for harness.train
    assert best.provenance is not None and best.provenance["study"] == "tiny-study"
    assert best.group == "tuned" and best.algo["target_mode"] == "double"
    assert best.provenance["trial"] == study.best_trial.number
    assert best.provenance["value"] == pytest.approx(study.best_value, abs=1e-3)


def test_pruning_fires_on_a_clearly_worse_trial(tmp_path):
    study_def = load_study(TINY)
    study = optuna.create_study(
        direction="maximize", pruner=optuna.pruners.MedianPruner(n_startup_trials=2, n_warmup_steps=0)
    )
    for _ in range(2):  # two earlier trials that scored 400 at every evaluation
        study.add_trial(
            optuna.trial.create_trial(value=400.0, intermediate_values={k: 400.0 for k in range(1, 5)})
        )
    # Learning never starts within the budget: the greedy untrained network scores about 10.
    study.enqueue_trial(
        {
            "algo.learning_rate": 1e-3,
            "algo.learning_starts": 300,
            "policy.net_arch": "16",
            "optimizer": "adam",
        }
    )
    study.optimize(lambda trial: run_trial(study_def, trial, tmp_path, [0]), n_trials=1)
    trial = study.trials[-1]
    assert trial.state == TrialState.PRUNED
    assert trial.user_attrs["reason"] == "pruned by the median rule at evaluation 1"
    assert max(trial.intermediate_values.values()) < 50


@pytest.mark.slow
def test_nan_trials_are_pruned_with_the_reason_and_the_study_goes_on(tmp_path):
    result = tune(NAN, "--trials", "2", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    trials = journal_study(tmp_path, "nan-study").trials
    assert [t.state for t in trials] == [TrialState.PRUNED, TrialState.PRUNED]
    assert all(t.user_attrs["reason"].startswith("non-finite network parameters") for t in trials)


def test_a_diverged_q_network_is_pruned_with_the_reason_before_it_burns_its_budget():
    """Finite but exploding Q-values (the NaN check passes them) stop the trial: the bound is ten
    times the largest return, max(1, |terminal_reward|) / (1 - gamma)."""
    study_def = load_study(TINY)
    config = build_config(study_def, first_choices(study_def.space))
    assert config.env.terminal_reward == -100 and value_bound(config, 0.95) == pytest.approx(20_000.0)
    model = build_model(config, make_vec_env(config, seed=0), seed=0)
    study = optuna.create_study(direction="maximize", pruner=optuna.pruners.NopPruner())
    healthy = TrialGuard(study.ask(), [], 0, study_def, config)
    result = {"timesteps": 300.0, "wall_s": 1.0, "mean": 9.0}
    assert healthy(result, model) and healthy.reason is None
    last = [module for module in model.policy.q_net.modules() if isinstance(module, th.nn.Linear)][-1]
    with th.no_grad():
        last.bias.fill_(1e6)  # |Q| = 1e6 everywhere, beyond the bound of 2e4
    diverged = TrialGuard(study.ask(), [], 0, study_def, config)
    assert not diverged(result, model)
    assert diverged.reason is not None and diverged.reason.startswith(
        "value estimates diverged (|value| 1e+06"
    )
    assert TrialGuard(study.ask(), [], 0, study_def)(result, model)  # no config: no bound


@pytest.mark.slow
def test_two_workers_share_one_postgres_study(tmp_path, postgres_url):
    args = (TINY, "--storage", postgres_url, "--study-name", "shared", "--trials", "6")
    workers = [tune(*args, cwd=tmp_path, wait=False) for _ in range(2)]
    for worker in workers:
        _, err = worker.communicate(timeout=600)
        assert worker.returncode == 0, err
    study = optuna.load_study(study_name="shared", storage=postgres_url)
    finished = study.get_trials(states=(TrialState.COMPLETE, TrialState.PRUNED))
    assert 6 <= len(finished) <= 7  # each worker stops once the shared count is reached
    assert len({t.user_attrs["worker"] for t in finished}) == 2


@pytest.mark.slow
def test_killed_worker_trial_is_failed_and_retried(tmp_path, postgres_url):
    name = "killed"
    worker_args = (
        LONG,  # a trial outlasts the kill below (a tiny-study trial can finish before it)
        "--storage",
        postgres_url,
        "--study-name",
        name,
        "--trials",
        "3",
        "--heartbeat",
        "1",
        "--grace",
        "2",
    )
    victim = tune(*worker_args, cwd=tmp_path, wait=False)
    deadline = time.time() + 120
    while True:
        assert victim.poll() is None and time.time() < deadline, victim.communicate()
        try:
            trials = optuna.load_study(study_name=name, storage=postgres_url).get_trials(
                states=(TrialState.RUNNING,)
            )
        except KeyError:  # the study does not exist yet
            trials = []
        # Sampled params mean the objective runs, so its heartbeat thread has started and beaten once.
        running = [t for t in trials if t.params]
        if running:
            break
        time.sleep(0.2)
    time.sleep(1.0)  # at least one heartbeat (interval 1 s) is on record
    os.kill(victim.pid, signal.SIGKILL)
    victim.communicate()
    time.sleep(3)  # past the grace period
    survivor = tune(*worker_args, cwd=tmp_path)
    assert survivor.returncode == 0, survivor.stderr
    study = optuna.load_study(study_name=name, storage=postgres_url)
    killed = study.trials[running[0].number]
    assert killed.state == TrialState.FAIL
    retried = [
        t for t in study.trials if RetryHeartbeatStaleTrialCallback.retried_trial_number(t) == killed.number
    ]
    assert retried and retried[0].params == killed.params
    assert len(study.get_trials(states=(TrialState.COMPLETE, TrialState.PRUNED))) >= 3


@pytest.mark.slow
def test_a_dead_workers_trial_is_failed_at_the_end_and_a_beating_one_is_left_alone(tmp_path, postgres_url):
    """Optuna fails stale trials only when a trial starts; settle_running does it when a study ends."""
    from harness.tuning.storage import open_storage, settle_running

    storage = open_storage(postgres_url, tmp_path, heartbeat=1, grace=1)
    study = optuna.create_study(study_name="settle", storage=storage)
    dead, alive = study.ask({"x": optuna.distributions.FloatDistribution(0, 1)}), study.ask()
    storage.record_heartbeat(dead._trial_id)  # one beat, then its worker is gone
    stop = threading.Event()

    def beat() -> None:
        while not stop.is_set():
            storage.record_heartbeat(alive._trial_id)
            time.sleep(0.3)

    beater = threading.Thread(target=beat)
    beater.start()
    try:
        assert settle_running(study, storage) == 1
    finally:
        stop.set()
        beater.join()
    trials = study.get_trials()
    assert trials[dead.number].state == TrialState.FAIL
    assert trials[alive.number].state == TrialState.RUNNING
    (retry,) = [t for t in trials if RetryHeartbeatStaleTrialCallback.retried_trial_number(t) == dead.number]
    assert retry.state == TrialState.WAITING and retry.params == trials[dead.number].params
    journal = open_storage(None, tmp_path, heartbeat=1, grace=1)
    assert settle_running(optuna.create_study(storage=journal), journal) == 0  # no heartbeats: nothing to do


@pytest.mark.parametrize(
    "args",
    [
        ("ddqn", "--storage", "postgresql+psycopg2://nobody@127.0.0.1:1/none"),
        ("no-such-method",),
        ("ddqn", "--trials", "0"),
    ],
)
def test_bad_storage_or_method_is_one_line_and_exit_2(tmp_path, args):
    result = tune(*args, cwd=tmp_path)
    assert result.returncode == 2, result.stderr
    assert result.stderr.count("\n") == 1, result.stderr
    assert "Traceback" not in result.stderr


@pytest.mark.slow
def test_two_local_jobs_share_the_journal_file(tmp_path):
    result = tune(TINY, "--trials", "4", "--jobs", "2", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "locked" not in result.stderr
    finished = journal_study(tmp_path, "tiny-study").get_trials(
        states=(TrialState.COMPLETE, TrialState.PRUNED)
    )
    assert 4 <= len(finished) <= 5
    assert len({t.user_attrs["worker"] for t in finished}) == 2
    # the workers are forked (journal storage, no torch op in the parent): the parent's line once
    assert result.stdout.count("study tiny-study:") == 1, result.stdout


def evaluations(*means: float) -> list[dict[str, float]]:
    return [{"timesteps": 1000.0 * (i + 1), "wall_s": float(i), "mean": m} for i, m in enumerate(means)]


def test_objective_value_is_the_mean_over_the_schedule_with_the_last_result_carried():
    assert objective_value(evaluations(100, 200, 300), 5) == 240.0  # (100 + 200 + 300 + 300 + 300) / 5
    assert objective_value(evaluations(10, 500), 4) == 377.5  # stopped after 2: (10 + 3 * 500) / 4
    assert objective_value(evaluations(*[500] * 12), 10) == 500.0  # a final extra evaluation is ignored
    assert objective_value(evaluations(400, 0, 0, 0), 4) == 100.0  # early luck does not carry a trial
    assert objective_value([], 10) == 0.0


def test_run_study_as_a_library_call(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    outcome = run_study(TuneSettings(TINY, trials=2, progress=False, validate=0))
    assert outcome.finished == 2 and outcome.failures == []
    assert outcome.counts["complete"] + outcome.counts["pruned"] == 2
    study = journal_study(tmp_path, "tiny-study")
    assert outcome.best is not None and outcome.best["value"] == pytest.approx(study.best_value)
    assert (tmp_path / "runs" / "studies" / "tiny-study" / "best.yaml").is_file()
    expected = {}  # the median start-to-end seconds of each finished state's trials
    for state in FINISHED:
        spans = [
            (t.datetime_complete - t.datetime_start).total_seconds()
            for t in study.get_trials(states=(state,))
        ]
        if spans:
            expected[state.name.lower()] = statistics.median(spans)
    assert outcome.cost_s == pytest.approx(expected) and all(cost > 0 for cost in expected.values())
    with pytest.raises(HarnessError, match="--trials, --jobs and --seeds-per-trial"):
        TuneSettings(TINY, trials=0)
    journal = tmp_path / "docs" / "studies" / "kept" / "journal.log"  # a folder that does not exist yet
    assert (
        run_study(TuneSettings(TINY, trials=1, storage=str(journal), progress=False, validate=0)).finished
        == 1
    )
    assert journal.is_file()


@pytest.mark.slow
def test_the_storage_password_never_reaches_output_or_files(tmp_path, postgres_url):
    """The README's plain postgresql:// form, with a password (the test server trusts loopback)."""
    password = "Pw-that-must-never-show-9731"
    url = postgres_url.replace("postgresql+psycopg2://harness@", f"postgresql://harness:{password}@")
    result = tune(TINY, "--storage", url, "--study-name", "secret", "--trials", "2", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "postgresql://harness:***@" in result.stdout
    assert password not in result.stdout + result.stderr
    files = [p for p in tmp_path.rglob("*") if p.is_file()]
    assert files and not [p for p in files if password.encode() in p.read_bytes()]


def test_enqueue_tries_a_rows_params_first_and_refuses_what_the_space_lacks(tmp_path, monkeypatch):
    from harness.tuning.study import load_study, overrides_for, space_params

    ddqn = load_study("ddqn")
    params = enqueued_params(ddqn, "ddqn-tuned")  # the committed row's provenance.params
    assert params["policy.net_arch"] == "64-64" and params["train_freq"] == "1x1"  # labels again
    provenance = read_mapping(ROOT / "harness" / "experiments" / "ddqn-tuned.yaml")["provenance"]["params"]
    assert overrides_for(ddqn, params) == provenance  # the inverse of overrides_for
    with pytest.raises(HarnessError, match="no choice of space.policy.net_arch"):
        space_params(ddqn, {**provenance, "policy.net_arch": [7, 7]}, "test")
    with pytest.raises(HarnessError, match=r"outside space.algo.gamma \[0.95, 0.999\]"):
        space_params(ddqn, {**provenance, "algo.gamma": 0.5}, "test")
    monkeypatch.chdir(tmp_path)
    best = tmp_path / "best.yaml"
    raw = read_mapping(ROOT / "harness" / "experiments" / "ddqn-initial.yaml")
    chosen = {"algo.learning_rate": 1.5e-3, "algo.learning_starts": 150, "policy.net_arch": [16]}
    chosen |= {"policy.optimizer": "adam", "policy.optimizer_kwargs": {"eps": 1.0e-7}}
    best.write_text(yaml.safe_dump({**raw, "provenance": {"params": chosen}}))
    with pytest.raises(HarnessError, match=r"ddqn-initial .*learning_starts=999 is outside space"):
        run_study(
            TuneSettings(TINY, trials=1, progress=False, enqueue=("ddqn-initial",), validate=0)
        )  # its own values
    assert not (tmp_path / "runs").exists()  # refused before the storage was created
    run_study(TuneSettings(TINY, trials=1, progress=False, enqueue=(str(best),), validate=0))
    assert enqueued_params(load_study("qrdqn"), "qrdqn-zoo") == {  # a row without provenance: its values
        "algo.learning_rate": 2.3e-3,
        "algo.gamma": 0.99,
        "algo.batch_size": 64,
        "algo.target_update_interval": 10,
        "algo.exploration_fraction": 0.16,
        "algo.exploration_final_eps": 0.04,
        "policy.n_quantiles": 10,
        "train_freq": "256x128",
    }
    first = journal_study(tmp_path, "tiny-study").trials[0]
    assert first.params == {
        "algo.learning_rate": 1.5e-3,
        "algo.learning_starts": 150,
        "policy.net_arch": "16",
        "optimizer": "adam",
    }


def wait_for_finished_trials(process: subprocess.Popen, cwd: Path, count: int) -> None:
    """Until the tiny study's journal under ``cwd`` holds ``count`` finished trials."""
    journal = cwd / "runs" / "studies" / "tiny-study" / "journal.log"
    deadline = time.time() + 300
    while not (
        journal.is_file() and len(journal_study(cwd, "tiny-study").get_trials(states=FINISHED)) >= count
    ):
        assert process.poll() is None and time.time() < deadline, process.communicate()
        time.sleep(0.2)


_STOP_IN_A_WINDOW = """
import os, signal, sys
import optuna
from optuna.storages import JournalStorage
from optuna.storages.journal import JournalFileBackend
from optuna.storages.journal._storage import JournalOperation
from harness.core.cli import HeldStops

window, held = sys.argv[1], sys.argv[2] == "held"
signal.signal(signal.SIGINT, signal.default_int_handler)  # a background job (nohup ... &) starts ignoring it

def stop():
    os.kill(os.getpid(), signal.SIGINT)
    sum(range(10**5))  # Python's handler runs here, at a bytecode boundary

class StopIn(JournalFileBackend):
    # SIGINT just after ask wrote the trial RUNNING, or just before tell writes its final state
    def append_logs(self, logs):
        ops = [log["op_code"] for log in logs]
        if window == "tell" and JournalOperation.SET_TRIAL_STATE_VALUES in ops:
            stop()
        super().append_logs(logs)
        if window == "ask" and JournalOperation.CREATE_TRIAL in ops:
            stop()

def objective(trial):
    return trial.suggest_float("x", 0.0, 1.0)

study = optuna.create_study(storage=JournalStorage(StopIn(sys.argv[3])))
try:
    if held:
        with HeldStops() as stops:
            def released(trial):
                with stops.released():
                    return objective(trial)
            study.optimize(released, n_trials=1)
    else:
        study.optimize(objective, n_trials=1)
except BaseException as error:  # in tell, unheld, Optuna's finally meets an unset variable
    print(type(error).__name__)
print(" ".join(t.state.name for t in study.get_trials()))
"""


@pytest.mark.parametrize("window", ["ask", "tell"])
def test_a_stop_in_optunas_ask_or_tell_leaves_no_trial_running_when_held(tmp_path, window):
    """Optuna creates a trial RUNNING in ``ask`` and writes its state in ``tell``, both outside the try
    around the objective. A Ctrl-C there leaves the trial RUNNING for good (the unheld control shows
    it); under ``HeldStops`` the stop waits for the objective (``ask``: that trial is written FAIL) or
    for the end of the loop (``tell``: the trial's own state stands), and is raised all the same."""

    def run(held: str) -> list[str]:
        done = subprocess.run(
            [sys.executable, "-c", _STOP_IN_A_WINDOW, window, held, str(tmp_path / f"{held}.log")],
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert done.returncode == 0, done.stderr
        return done.stdout.split()

    # the race, made certain: in tell Optuna's own finally then fails on a variable never set
    assert run("unheld") == ["KeyboardInterrupt" if window == "ask" else "UnboundLocalError", "RUNNING"]
    assert run("held") == ["KeyboardInterrupt", "FAIL" if window == "ask" else "COMPLETE"]


def _ignore_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # as a shell's background job (nohup ... &) starts


@pytest.mark.slow
@pytest.mark.parametrize("how", ["ctrl-c", "sigterm"])
def test_an_interrupted_study_is_one_message_and_its_exit_status_then_resumes(tmp_path, how):
    """Ctrl-C reaches the whole process group, as a terminal sends it; a scheduler's SIGTERM reaches
    the study process alone, which started with SIGINT ignored (a background job). Either way: no
    traceback, no trial left running, 130 or 143, and the same command goes on from the finished
    trials."""
    process = tune(
        TINY,
        "--trials",
        "40",
        "--jobs",
        "2",
        cwd=tmp_path,
        wait=False,
        start_new_session=True,
        # a shell's background job (make test &) starts with SIGINT ignored: the Ctrl-C case restores it
        preexec_fn=default_sigint if how == "ctrl-c" else _ignore_sigint,
    )
    wait_for_finished_trials(process, tmp_path, 2)
    if how == "ctrl-c":
        os.killpg(process.pid, signal.SIGINT)
    else:
        process.send_signal(signal.SIGTERM)
    _, err = process.communicate(timeout=120)
    assert process.returncode == (130 if how == "ctrl-c" else 143), err
    assert "Traceback" not in err and "re-run the same command to go on" in err
    study = journal_study(tmp_path, "tiny-study")
    assert not study.get_trials(states=(TrialState.RUNNING,))
    finished = len(study.get_trials(states=FINISHED))
    resumed = tune(TINY, "--trials", str(finished + 1), cwd=tmp_path)
    assert resumed.returncode == 0, resumed.stderr
    assert f"{finished} of {finished + 1} trials finished" in resumed.stdout


def test_validation_is_on_by_default_and_the_sampler_seed_comes_from_the_study_name():
    from harness.tune import parser

    assert parser().parse_args(["ddqn"]).validate == 5
    assert parser().parse_args(["ddqn", "--no-validate"]).validate == 0
    assert parser().parse_args(["ddqn", "--validate", "3"]).validate == 3
    assert TuneSettings("ddqn").validate == 5
    seeds = {TuneSettings(name).seed for name in ("ddqn", "dqn", "dueling-ddqn", "ppo", "qrdqn")}
    assert len(seeds) == 5  # two studies do not draw the same start-up trials
    assert TuneSettings("ddqn").seed == TuneSettings("ddqn").seed  # and a study's seed is stable
    assert TuneSettings("ddqn", sampler_seed=17).seed == 17


def test_the_study_bar_counts_env_steps_of_finished_and_running_trials(tmp_path):
    """Its ETA is tqdm's rate over env steps: a finished trial counts whole, a running one its
    finished seeds and its current seed's episodes.csv, so the bar moves from the first episode on."""
    from harness.tuning.progress import StudyProgress

    study = optuna.create_study(direction="maximize")
    study.add_trial(optuna.trial.create_trial(value=1.0))  # finished: seeds x steps
    running = study.ask()
    running.set_user_attr("seeds", [7, 8])
    running.set_user_attr("seed_values", [3.0])  # seed 7 trained, seed 8 training
    folder = tmp_path / f"trial-{running.number}" / "seed-8"
    folder.mkdir(parents=True)
    (folder / "episodes.csv").write_text("episode,timesteps,score,wall_s\n1,40,40,0.1\n2,90,50,0.2\n")
    bar = StudyProgress(study, tmp_path, trials=4, seeds=2, steps=100, enabled=False)
    assert bar.bar.total == 800 and bar.work_done() == 200 + 100 + 90
    with bar.ticking(every=0.01):
        (folder / "episodes.csv").write_text("episode,timesteps,score,wall_s\n1,40,40,0.1\n2,150,110,0.3\n")
    assert bar.bar.n == 200 + 100 + 100  # a seed's steps are capped at its budget
