"""Reward shaping on the real CartPole, optimizer and init settings, config validation and overrides."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch as th

from harness.config.experiment import list_experiments, load_experiment
from harness.core.errors import HarnessError
from harness.envs.make import make_env
from tests.conftest import build


def run_until_done(env, upright: bool) -> list[tuple[float, bool, bool]]:
    """Step with action 0; ``upright`` resets the physical state each step so only the time limit ends it."""
    env.reset(seed=0)
    steps = []
    while True:
        if upright:
            env.unwrapped.state = np.zeros(4)
        _, reward, terminated, truncated, _ = env.step(0)
        steps.append((float(reward), terminated, truncated))
        if terminated or truncated:
            return steps


@pytest.mark.parametrize(("experiment", "terminal"), [("dqn-initial", -100.0), ("ppo", 0.0)])
def test_shaping_applies_on_termination_only(experiment, terminal):
    env = make_env(load_experiment(experiment))
    fell = run_until_done(env, upright=False)
    assert fell[-1] == (terminal, True, False)
    assert all(step == (1.0, False, False) for step in fell[:-1])
    held = run_until_done(env, upright=True)
    assert len(held) == 500
    assert held[-1] == (1.0, False, True)  # truncation at 500 is not termination
    assert all(reward == 1.0 for reward, _, _ in held)


def test_zoo_rows_train_on_the_unshaped_reward():
    env = make_env(load_experiment("dqn-zoo"))
    assert run_until_done(env, upright=False)[-1] == (1.0, True, False)


def test_rmsprop_settings_reach_torch():
    group = build("dqn-initial").policy.optimizer
    assert isinstance(group, th.optim.RMSprop)
    settings = group.param_groups[0]
    assert (settings["lr"], settings["alpha"], settings["eps"], settings["momentum"]) == (
        2.5e-4,
        0.95,
        0.01,
        0,
    )


@pytest.mark.parametrize(("experiment", "lr", "eps"), [("ddqn-v2", 1e-3, 1e-7), ("dqn-v2", 2.5e-4, 0.01)])
def test_adam_settings_reach_torch(experiment, lr, eps):
    optimizer = build(experiment).policy.optimizer
    assert isinstance(optimizer, th.optim.Adam)
    settings = optimizer.param_groups[0]
    assert (settings["lr"], settings["eps"], settings["betas"], settings["amsgrad"]) == (
        lr,
        eps,
        (0.9, 0.999),
        False,
    )


@pytest.mark.parametrize("experiment", ["dqn-initial", "dqn-v2", "dueling-initial"])
def test_he_uniform_bounds_and_zero_biases(experiment):
    layers = [m for m in build(experiment).q_net.modules() if isinstance(m, th.nn.Linear)]
    assert layers
    for layer in layers:
        bound = math.sqrt(6 / layer.in_features)
        weights = layer.weight.detach().abs()
        assert float(weights.max()) <= bound
        assert float(weights.max()) > 0.8 * bound or layer.weight.numel() < 10
        assert float(weights.mean()) == pytest.approx(bound / 2, rel=0.25)  # U(0, b) has mean b/2
        assert th.count_nonzero(layer.bias) == 0


def test_paper_networks_have_the_paper_shapes():
    shapes = {
        name: [m.out_features for m in build(name).q_net.modules() if isinstance(m, th.nn.Linear)]
        for name in ("dqn-initial", "dqn-v2")
    }
    assert shapes == {"dqn-initial": [512, 256, 64, 2], "dqn-v2": [512, 256, 128, 64, 32, 2]}


def test_every_experiment_loads():
    names = list_experiments()
    paper = {"dqn-initial", "ddqn-initial", "dueling-initial", "cnn-dqn", "dqn-v2", "ddqn-v2", "ppo"}
    assert paper | {"cnn-dqn-stack", "cnn-ppo"} <= set(names)
    for name in names:
        config = load_experiment(name)
        assert config.name == name and config.description


def test_override_reaches_the_same_keys():
    config = load_experiment("ddqn-v2", ["algo.learning_rate=1e-3", "algo.gamma=0.9", "policy.net_arch=[8]"])
    assert config.algo["learning_rate"] == 1e-3 and config.algo["gamma"] == 0.9
    assert config.policy["net_arch"] == [8]


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("algo.no_such_key=1", "unknown key algo.no_such_key"),
        ("algo.learning_rate=-0.1", "algo.learning_rate must be a positive number"),
        ("env.observation=sound", "env.observation must be one of"),
        ("budget.episodes=0", "budget.episodes must be"),
        ("policy.dueling=true", "policy.dueling is decided by method ddqn .*use method: dueling-ddqn"),
        ("algo.target_mode=online", "algo.target_mode is decided by method ddqn .*use method: dqn"),
        ("nonsense", "expected section.key=value"),
        ("env.id=Pong-v5", "'Pong-v5' is not a registered gymnasium environment"),
        ("env.id=Pendulum-v1", "Box action space and a Box observation space"),
        ("env.id=Acrobot-v1", "env.terminal_reward is the paper's CartPole reward shaping"),
        ("algo.learning_rate=.inf", "algo.learning_rate must be float | lin_<start>, got inf"),
    ],
)
def test_override_validation(override, message):
    with pytest.raises(HarnessError, match=message):
        load_experiment("ddqn-initial", [override])


def test_method_specific_keys_are_checked():
    with pytest.raises(HarnessError, match="policy.dueling is not supported by method ppo"):
        load_experiment("ppo", ["policy.dueling=true"])
    with pytest.raises(
        HarnessError, match="algo.target_mode is decided by method sb3-dqn .* use method: ddqn"
    ):
        load_experiment("dqn-zoo", ["algo.target_mode=double"])


@pytest.mark.parametrize("experiment", list_experiments())
def test_gymnasium_and_sb3_check_env_pass_with_defaults(experiment):
    """Both checkers, defaults included: gymnasium's re-creates the env from env.spec (the wrappers
    record their arguments) and renders in every mode the env declares."""
    from gymnasium.utils.env_checker import check_env as gymnasium_check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    config = load_experiment(experiment)
    gymnasium_check_env(make_env(config))
    sb3_check_env(make_env(config))
    rebuilt = make_env(config).spec.make()
    assert type(rebuilt) is type(make_env(config))  # the same wrapper stack, outermost first
