"""The resolved config: every default that takes effect is written, equals what SB3 builds from the
YAML alone, validation changes nothing it reads, and the report reads run folders without torch."""

from __future__ import annotations

import copy
import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import pytest
import torch as th

from custom_policies.speed.optimizers import flat_counterpart
from harness.config.experiment import (
    Experiment,
    dump_run_config,
    list_experiments,
    load_experiment,
    load_raw,
    read_run_config,
    resolve,
)
from harness.config.methods import METHODS, get_method
from harness.core.errors import HarnessError
from harness.core.yamlio import read_mapping
from harness.envs.make import make_vec_env
from harness.training.build import algo_kwargs, build_model, policy_kwargs
from harness.training.train import train

# cnn-dqn's 134M-parameter network is left out for time; its settings are the DQN family's.
BUILDABLE = [name for name in list_experiments() if name != "cnn-dqn"]


def yaml_only(config: Experiment) -> Experiment:
    """The experiment with only what its YAML says (and what its method fixes): the old way to build."""
    raw, _ = load_raw(config.name)
    method = get_method(config.method)
    fixed = {p.split(".")[1]: v for p, v in method.fixed.items() if p.startswith("algo.")}
    policy = dict(raw.get("policy") or {})
    if config.pixels:
        policy["normalize_images"] = False
    if method.fixed.get("policy.dueling"):
        policy["dueling"] = True
    return dataclasses.replace(config, policy=policy, algo={**fixed, **raw["algo"]})


def optimizer_settings(optimizer: th.optim.Optimizer) -> tuple[type, list[dict[str, object]]]:
    """The class (torch's Adam as the FlatAdam the harness runs it as: the same bits) and the groups."""
    groups = [{k: v for k, v in group.items() if k != "params"} for group in optimizer.param_groups]
    return flat_counterpart(type(optimizer)), groups


@pytest.mark.parametrize("experiment", BUILDABLE)
def test_resolved_defaults_build_the_same_model_as_the_yaml_alone(experiment):
    """Writing every default out must not change what SB3 builds: same weights, same optimizers."""
    config = load_experiment(experiment)
    method = get_method(config.method)
    resolved = build_model(config, make_vec_env(config, 0), seed=0)
    plain = yaml_only(config)
    sb3 = method.algo_class(
        method.policy,
        make_vec_env(plain, 0),
        seed=0,
        device="cpu",
        policy_kwargs=policy_kwargs(plain),
        **algo_kwargs(plain),
    )
    ours, theirs = resolved.policy.state_dict(), sb3.policy.state_dict()
    assert ours.keys() == theirs.keys()
    assert all(th.equal(ours[key], theirs[key]) for key in ours)
    assert optimizer_settings(resolved.policy.optimizer) == optimizer_settings(sb3.policy.optimizer)
    for name in ("critic_optimizer",):  # the paper's PPO has a second one
        if hasattr(sb3, name):
            assert optimizer_settings(getattr(resolved, name)) == optimizer_settings(getattr(sb3, name))
    for key in config.algo:
        value = getattr(sb3, key, None)
        if isinstance(value, (int, float, bool, str, tuple)) or value is None:
            assert getattr(resolved, key, None) == value, key
        elif callable(value):  # a schedule: compare it along training
            assert [getattr(resolved, key)(p) for p in (1.0, 0.5, 0.0)] == [value(p) for p in (1.0, 0.5, 0.0)]


def test_every_accepted_key_is_written_with_its_effective_value(tmp_path):
    config = load_experiment("dqn-initial", ["budget.episodes=3", "test.episodes=2"])
    run_dir = train(config, 0, tmp_path / "run", progress_bar=False)
    written = read_mapping(run_dir / "config.yaml")
    assert set(written["algo"]) == set(METHODS["dqn"].algo_defaults())
    assert written["algo"]["target_mode"] == "online"  # derived from the method
    assert written["algo"]["tau"] == 1.0 and written["algo"]["target_update_interval"] == 10000
    assert written["algo"]["loss"] == "keras_mse" and written["algo"]["max_grad_norm"] is None
    assert written["policy"]["dueling"] is False and written["policy"]["extractor"] == "flatten"
    assert written["env"]["n_envs"] == 1 and written["test"]["episodes"] == 2
    assert written["group"] == "paper" and written["seed"] == 0
    ppo = load_experiment("ppo")
    assert ppo.algo["batch_size"] is None  # the whole rollout
    assert ppo.policy["ortho_init"] is False  # glorot init replaces the orthogonal one
    qrdqn = load_experiment("qrdqn-zoo")
    assert qrdqn.policy["optimizer_kwargs"] == {"eps": 0.01 / 64}  # QR-DQN's own Adam eps rule


def test_validation_leaves_its_input_unchanged():
    raw, path = load_raw("cnn-dqn-stack")
    before = copy.deepcopy(raw)
    config = resolve(raw, str(path), "cnn-dqn-stack")
    assert raw == before
    assert config.env.downsample == 4 and config.algo["target_mode"] == "double"


def test_the_method_decides_the_target_mode():
    assert load_experiment("ddqn-v2", ["algo.target_mode=double"]).algo["target_mode"] == "double"
    with pytest.raises(HarnessError, match=r"decided by method dqn \('online'\).*use method: ddqn"):
        load_experiment("dqn-initial", ["algo.target_mode=double"])
    with pytest.raises(HarnessError, match="no method has that value"):
        load_experiment("dqn-initial", ["algo.target_mode=bogus"])


def test_a_run_config_reads_back_as_written(tmp_path):
    config = load_experiment("ddqn-tuned")
    path = tmp_path / "exp" / "seed-3" / "config.yaml"
    path.parent.mkdir(parents=True)
    path.write_text(dump_run_config(config, 3))
    assert read_run_config(path) == (config, 3)


def finished_run(runs: Path, experiment: str, seed: int, mean: float, method: str) -> None:
    run_dir = runs / experiment / f"seed-{seed}"
    run_dir.mkdir(parents=True)
    config = {"name": experiment, "method": method, "paper_score": 100.0, "algo": {"a_key_gone": 1}}
    (run_dir / "config.yaml").write_text(json.dumps(config))  # JSON is YAML
    (run_dir / "status").write_text("done\n")
    scores = [int(mean)] * 4
    (run_dir / "test.json").write_text(json.dumps({"mean": mean, "scores": scores, "episodes": 4}))
    rows = ["episode,timesteps,score,reward,loss,accuracy,q_value,epsilon,wall_s"]
    rows += [f"{i},{i * 20},{20 + i},{20.0 + i},0.5,0.5,1.0,0.1,{i * 0.1}" for i in range(1, 6)]
    (run_dir / "episodes.csv").write_text("\n".join(rows) + "\n")


def test_report_reads_run_folders_as_plain_data_without_torch(tmp_path):
    """Runs of a method that no longer exists, with keys no class accepts, still report."""
    for seed, mean in enumerate((120.0, 180.0)):
        finished_run(tmp_path / "runs", "old-exp", seed, mean, method="a-method-since-removed")
    script = (
        "import sys; from pathlib import Path; from harness.reporting.report import report;"
        f"summary = report(Path({str(tmp_path / 'runs')!r}), Path({str(tmp_path / 'out')!r}));"
        "heavy = sorted({m.split('.')[0] for m in sys.modules} & {'torch', 'stable_baselines3', "
        "'sb3_contrib', 'custom_policies', 'gymnasium'});"
        "print(heavy, summary['mean'].tolist())"
    )
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "[] [150.0]"
    assert "a-method-since-removed" in (tmp_path / "out" / "summary.csv").read_text()
