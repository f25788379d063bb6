"""Bad input across every CLI: exit 2, one line on stderr, no traceback, no password, nothing touched.

Each case runs the command's ``main`` in this process through ``run_cli``, exactly what
``python -m harness.X`` runs (the few real subprocess runs are in test_runs.py). Warnings print to
stderr as they would in a terminal, so a stray warning line fails the one-line rule too.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib
import io
import shutil
import warnings
from pathlib import Path

import pandas as pd
import pytest

from harness.config.experiment import load_experiment
from harness.core.cli import run_cli
from harness.training.evaluate import evaluate
from harness.training.train import train
from tests.test_safe_load import Payload, pickled, rewrite_data

PASSWORD = "S3cretPW-never-shown"
MODULES = {
    "train": "harness.train",
    "evaluate": "harness.evaluate",
    "tune": "harness.tune",
    "reproduce": "harness.reproduce",
    "report": "harness.report",
    "experiments": "harness.experiments.__main__",
}
BAD_STUDY = (
    "method: ddqn\nbase: ddqn-initial\ntrial: {budget: {timesteps: 100}, eval_every: 50, eval_episodes: 1}\n"
)

CASES = [
    # train: names, files and YAML
    ("train", ["no-such-experiment"], "unknown experiment 'no-such-experiment'"),
    ("train", ["missing/exp.yaml"], "experiment file not found"),
    ("train", ["{bad_yaml}"], "malformed YAML at line 3"),
    ("train", ["{list_yaml}"], "must be a YAML mapping"),
    ("train", ["{unknown_section}"], "each top-level key must be one of"),
    # train: every kind of key
    ("train", ["dqn-initial", "--set", "algo.no_such_key=1"], "unknown key algo.no_such_key"),
    ("train", ["dqn-initial", "--set", "algo.learning_rate=-1e-3"], "algo.learning_rate must be a positive"),
    ("train", ["dqn-initial", "--set", "algo.learning_rate=.inf"], "algo.learning_rate must be"),
    ("train", ["dqn-initial", "--set", "algo.learning_rate=.nan"], "algo.learning_rate must be"),
    ("train", ["dqn-initial", "--set", "algo.learning_rate=abc"], "algo.learning_rate must be"),
    ("train", ["dqn-initial", "--set", "algo.learning_rate=lin_x"], "algo.learning_rate must be"),
    ("train", ["dqn-initial", "--set", "algo.train_freq=abc"], "algo.train_freq must be"),
    (
        "train",
        ["pixel-ppo", "--set", "policy.extractor_kwargs={{keypoint: 3}}"],
        "not an argument of extractor",
    ),
    ("train", ["dqn-initial", "--set", "algo.train_freq=[4, 5]"], "algo.train_freq must be"),
    ("train", ["dqn-initial", "--set", "algo.batch_size=0"], "algo.batch_size must be a positive"),
    ("train", ["dqn-initial", "--set", "algo.batch_size=2.5"], "algo.batch_size must be an integer"),
    ("train", ["dqn-initial", "--set", "algo.gamma=1.5"], "algo.gamma must be a number in (0, 1]"),
    ("train", ["dqn-initial", "--set", "algo.buffer_size=-5"], "algo.buffer_size must be a positive"),
    ("train", ["dqn-initial", "--set", "algo.learning_starts=-1"], "algo.learning_starts must be"),
    ("train", ["dqn-initial", "--set", "algo.exploration_decay=0"], "algo.exploration_decay must be"),
    ("train", ["dqn-initial", "--set", "algo.replay_buffer_kwargs=5"], "algo.replay_buffer_kwargs must be"),
    ("train", ["dqn-initial", "--set", "algo.target_mode=double"], "decided by method dqn"),
    ("train", ["dqn-initial", "--set", "algo.loss=l1"], "algo.loss must be one of keras_mse, mse, huber"),
    ("train", ["cnn-dqn", "--set", "algo.precision=fp16"], "algo.precision must be one of fp32, bf16, auto"),
    (
        "train",
        ["dqn-initial", "--set", "algo.buffer_size=100000000000", "--run-dir", "{root}/new"],
        "needs 2980.2 GiB",
    ),
    ("train", ["ddqn-initial", "--set", "policy.dueling=true"], "decided by method ddqn"),
    ("train", ["dqn-initial", "--set", "policy.activation=sigmoid"], "policy.activation must be"),
    ("train", ["dqn-initial", "--set", "policy.optimizer=lbfgs"], "policy.optimizer must be"),
    ("train", ["dqn-initial", "--set", "policy.net_arch=[0]"], "policy.net_arch must be"),
    ("train", ["dqn-initial", "--set", "policy.net_arch=abc"], "policy.net_arch must be"),
    ("train", ["ppo", "--set", "policy.dueling=true"], "policy.dueling is not supported by method ppo"),
    ("train", ["ppo", "--set", "policy.ortho_init=true"], "conflicts with policy.init glorot_uniform"),
    ("train", ["dqn-initial", "--set", "env.id=Pong-v5"], "'Pong-v5' is not a registered gymnasium env"),
    (
        "train",
        ["dqn-initial", "--set", "env.id=Pendulum-v1"],
        "has a Box action space and a Box observation space; the harness supports a Discrete",
    ),
    ("train", ["dqn-v2-acrobot", "--set", "env.terminal_reward=-100"], "the paper's CartPole reward shaping"),
    (
        "train",
        ["cnn-dqn", "--set", "env.id=Acrobot-v1", "--set", "env.terminal_reward=null"],
        "env.observation pixels is CartPole's pixel pipeline",
    ),
    ("train", ["ppo-zoo-acrobot", "--set", "env.normalize=3"], "env.normalize must be true or false"),
    ("train", ["dqn-initial", "--set", "env.observation=sound"], "env.observation must be one of"),
    ("train", ["dqn-initial", "--set", "env.n_envs=0"], "env.n_envs must be an integer >= 1"),
    ("train", ["cnn-dqn", "--set", "env.renderer=opengl"], "env.renderer must be one of pygame, fast"),
    ("train", ["dqn-initial", "--set", "env.renderer=fast"], "it needs env.observation: pixels"),
    ("train", ["dqn-initial", "--set", "budget.episodes=0"], "budget.episodes must be"),
    ("train", ["dqn-initial", "--set", "budget.episodes=null"], "exactly one of budget.episodes"),
    ("train", ["dqn-initial", "--set", "budget.timesteps=100"], "exactly one of budget.episodes"),
    ("train", ["dqn-initial", "--set", "budget.eval_stop={{every: 300}}"], "budget.eval_stop must be"),
    ("train", ["dqn-initial", "--set", "test.episodes=-1"], "test.episodes must be a positive"),
    ("train", ["dqn-initial", "--set", "nonsense"], "expected section.key=value"),
    ("train", ["dqn-initial", "--set", "method=nope"], "unknown method 'nope'"),
    ("train", ["dqn-initial", "--set", "group=best"], "group must be one of"),
    # train: options and the run folder
    ("train", ["dqn-initial", "--seed", "-1"], "--seed must be in 0.."),
    ("train", ["dqn-initial", "--seed", "2000000"], "--seed must be in 0.."),
    ("train", ["dqn-initial", "--seed", "one"], "invalid int value"),
    ("train", ["dqn-initial", "--device", "bogus"], "--device must be cpu, cuda"),
    ("train", ["dqn-initial", "--threads", "0"], "--threads must be at least 1"),
    ("train", ["dqn-initial", "--no-such-flag"], "unrecognized arguments"),
    ("train", ["dqn-initial", "--run-dir", "{a_file}"], "is a file, not a folder"),
    ("train", ["dqn-initial", "--run-dir", "{user_dir}"], "holds files the harness did not write"),
    ("train", ["dqn-initial", "--run-dir", "{user_dir}", "--force"], "was not written by the harness"),
    ("train", ["dqn-initial", "--run-dir", "{finished}"], "already holds a finished run"),
    # evaluate
    ("evaluate", ["{missing}"], "is not a run folder"),
    ("evaluate", ["{user_dir}"], "holds no finished run"),
    ("evaluate", ["{a_file}"], "is not a run folder"),
    ("evaluate", ["{finished}", "--episodes", "0"], "--episodes must be positive"),
    ("evaluate", ["{finished}", "--episodes", "-3"], "--episodes must be positive"),
    ("evaluate", ["{finished}", "--device", "bogus"], "--device must be cpu, cuda"),
    ("evaluate", ["{finished}", "--renderer", "opengl"], "--renderer must be one of pygame, fast"),
    ("evaluate", ["{finished}", "--renderer", "pygame"], "is a state run; renderers draw pixel runs"),
    ("evaluate", ["{corrupt}"], "is not a readable SB3 model file"),
    ("evaluate", ["{payload}"], "refusing to unpickle it"),
    # tune
    ("tune", ["no-such-method"], "unknown study 'no-such-method'"),
    ("tune", ["missing/study.yaml"], "study file not found"),
    ("tune", ["{bad_study}"], "missing required key 'space'"),
    ("tune", ["ddqn", "--trials", "0"], "--trials, --jobs and --seeds-per-trial"),
    ("tune", ["ddqn", "--jobs", "0"], "--trials, --jobs and --seeds-per-trial"),
    ("tune", ["ddqn", "--seeds-per-trial", "0"], "--trials, --jobs and --seeds-per-trial"),
    ("tune", ["ddqn", "--pruner", "hyperband"], "invalid choice"),
    ("tune", ["ddqn", "--storage", f"postgresql+psycopg2://me:{PASSWORD}@127.0.0.1:1/none"], "cannot open"),
    ("tune", ["ddqn", "--storage", f"postgresql://me:{PASSWORD}@127.0.0.1:1/none"], "cannot open"),
    ("tune", ["ddqn", "--storage", "not a url at all"], "is not a URL SQLAlchemy can parse"),
    # reproduce
    ("reproduce", ["--only", "no-such-exp"], "--only: unknown experiment 'no-such-exp'"),
    ("reproduce", ["--seeds", "0"], "--seeds and --jobs must be at least 1"),
    ("reproduce", ["--jobs", "0"], "--seeds and --jobs must be at least 1"),
    ("reproduce", ["--pixel-seeds", "-1"], "--pixel-seeds at least 0"),
    ("reproduce", ["--task", "pong"], "argument --task: invalid choice: 'pong'"),
    ("reproduce", ["--device", "bogus"], "--device must be cpu, cuda"),
    ("reproduce", ["--runs-dir", "{a_file}"], "--runs-dir"),
    ("reproduce", ["--results-dir", "{a_file}", "--only", "ppo"], "--results-dir"),
    # report
    ("report", ["{missing}"], "does not exist"),
    ("report", ["{user_dir}"], "holds no finished, tested runs"),
    ("report", ["{damaged_runs}"], "holds no readable finished run; 2 damaged"),
    ("report", ["{runs}", "--out", "{a_file}"], "is a file; give --out a folder"),
    # experiments
    ("experiments", ["--bogus"], "unrecognized arguments"),
]


def digest(root: Path) -> dict[str, str]:
    """sha256 of every file under ``root`` (folders by name), to show nothing changed."""
    return {
        str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest() if p.is_file() else "dir"
        for p in sorted(root.rglob("*"))
    }


def make_world(root: Path) -> dict[str, Path]:
    """Real files: a finished run, its corrupted and payload copies, damaged runs, a user's folder."""
    paths = {name: root / name for name in ("runs", "user_dir", "missing", "damaged_runs")}
    config = load_experiment("dqn-initial", ["policy.net_arch=[16]", "budget.episodes=3", "test.episodes=2"])
    finished = train(config, 0, paths["runs"] / "dqn-initial" / "seed-0", progress_bar=False)
    evaluate(finished)
    paths["finished"] = finished
    for name in ("corrupt", "payload"):
        shutil.copytree(finished, root / name)
        paths[name] = root / name
    zip_path = paths["corrupt"] / "model.zip"
    zip_path.write_bytes(zip_path.read_bytes()[:300])
    marker = root / "payload-ran"
    rewrite_data(paths["payload"] / "model.zip", lambda data: data.update(evil=pickled(Payload(marker))))
    for seed, damage in enumerate(
        (b"", b"episode,timesteps,score,reward,loss,accuracy,q_value,epsilon,wall_s\n1,2")
    ):
        damaged = paths["damaged_runs"] / "dqn-initial" / f"seed-{seed}"
        shutil.copytree(finished, damaged)
        (damaged / "episodes.csv").write_bytes(damage)
    paths["user_dir"].mkdir()
    (paths["user_dir"] / "config.yaml").write_text("mine: true\n")
    (paths["user_dir"] / "videos").mkdir()
    (paths["user_dir"] / "videos" / "clip.mp4").write_bytes(b"my video")
    paths["a_file"] = root / "a_file.txt"
    paths["a_file"].write_text("a file, not a folder\n")
    files = {"bad_yaml": "method: dqn\nalgo: [unclosed\n", "list_yaml": "- 1\n- 2\n", "bad_study": BAD_STUDY}
    files["unknown_section"] = (root / "runs" / "dqn-initial" / "seed-0" / "config.yaml").read_text()
    for name, text in files.items():
        paths[name] = root / f"{name}.yaml"
        paths[name].write_text(text)
    paths["root"], paths["marker"] = root, marker
    return paths


@pytest.fixture(scope="module")
def world(tmp_path_factory) -> dict[str, Path]:
    return make_world(tmp_path_factory.mktemp("bad-input"))


def formatted(argv: list[str], world: dict[str, Path]) -> list[str]:
    return [arg.format(**{k: str(v) for k, v in world.items()}) for arg in argv]


def run(command: str, argv: list[str]) -> tuple[int, str, str]:
    """``python -m harness.COMMAND argv`` in this process, stdout and stderr as a terminal sees them."""
    module = importlib.import_module(MODULES[command])
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), warnings.catch_warnings():
        warnings.simplefilter("default")
        warnings.showwarning = warnings._showwarning_orig  # print to stderr, as a CLI does
        try:
            code = run_cli(f"python -m {MODULES[command]}", module.main, argv)
        except SystemExit as exit_:  # argparse's usage errors
            code = exit_.code if isinstance(exit_.code, int) else 1
    return code, out.getvalue(), err.getvalue()


@pytest.mark.parametrize(
    ("command", "argv", "expected"), CASES, ids=[f"{c[0]}-{i}" for i, c in enumerate(CASES)]
)
def test_bad_input_is_one_line_exit_2_and_touches_nothing(world, monkeypatch, command, argv, expected):
    monkeypatch.chdir(world["root"])
    argv = formatted(argv, world)
    before = digest(world["root"])
    code, out, err = run(command, argv)
    assert code == 2, (out, err)
    assert err.count("\n") == 1 and err.endswith("\n"), err
    assert expected in err, err
    assert "Traceback" not in err + out
    assert PASSWORD not in err + out
    assert digest(world["root"]) == before
    assert not world["marker"].exists()


def test_there_are_at_least_fifty_cases_over_every_command():
    assert len(CASES) >= 50
    assert {command for command, _, _ in CASES} == set(MODULES)


def test_a_damaged_run_is_named_and_left_out_of_the_report(world, tmp_path):
    runs = tmp_path / "runs"
    shutil.copytree(world["runs"], runs)
    shutil.copytree(world["damaged_runs"] / "dqn-initial" / "seed-1", runs / "dqn-initial" / "seed-1")
    code, out, err = run("report", [str(runs), "--out", str(tmp_path / "results")])
    assert code == 0 and "dqn-initial" in out, err
    assert err.splitlines() == [
        f"warning: {runs / 'dqn-initial' / 'seed-1'} is damaged "
        "(episodes.csv is empty or has a cut or empty row); left out"
    ]
    summary = pd.read_csv(tmp_path / "results" / "summary.csv")
    assert summary["seeds"].tolist() == [1] and summary["mean"].notna().all()
    versions = (tmp_path / "results" / "versions.txt").read_text()
    assert versions.startswith("python ") and "stable_baselines3 2." in versions
    cpu = [line for line in versions.splitlines() if line.startswith("cpu ")]
    assert len(cpu) == 1 and cpu[0] != "cpu unknown"  # episodes depend on the processor


if __name__ == "__main__":  # python -m tests.test_bad_input: the table of cases, as a markdown table
    import os
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        paths = make_world(Path(tmp))
        os.chdir(tmp)
        print("| command | exit | stderr |\n| --- | --- | --- |")
        for command, argv, _ in CASES:
            code, _, err = run(command, formatted(argv, paths))
            shown = " ".join(argv).replace("|", "\\|")
            line = err.strip().replace(tmp, "...").replace("|", "\\|")
            print(f"| {command} {shown} | {code} | {line} |")
