"""The zoo's SB3 rows on the harness's lean path learn what SB3's and sb3-contrib's own classes learn.

Method sb3-dqn runs PaperDQN with SB3's targets, loss and schedule (harness.methods.SB3_DQN), and
method qrdqn runs LeanQRDQN: both write the Q-network's gradient out instead of running autograd's
engine over it. Each row here trains once through the harness and once with the algorithm's own
class (SB3's DQN, sb3-contrib's QRDQN, with torch's Adam and MlpPolicy), and must end with the same
weights and the same episodes, bit for bit.
"""

from __future__ import annotations

import inspect

import numpy as np
import pytest
import torch as th
from sb3_contrib import QRDQN
from stable_baselines3 import DQN
from stable_baselines3.common.logger import Logger
from stable_baselines3.common.policies import BasePolicy

from custom_policies.dqn.dqn import PaperDQN
from custom_policies.flushing import FlushingDQN, FlushingQRDQN
from custom_policies.qrdqn import LeanQRDQN
from harness.build import algo_kwargs, policy_kwargs
from harness.config import load_experiment
from harness.envs import make_vec_env
from tests.conftest import build

# Budgets shrunk so that a run makes a few hundred gradient steps; every other setting is the row's.
SHORT = ("algo.learning_starts=200", "algo.train_freq=32", "algo.gradient_steps=16")
STEPS = 1500


def own_class_model(experiment: str, *overrides: str):
    """The experiment as its algorithm's own class would run it: SB3's DQN or sb3-contrib's QRDQN
    (with denormals flushed, as the harness's rows), their MlpPolicy, torch's Adam."""
    config = load_experiment(experiment, overrides)
    own, base = (FlushingDQN, DQN) if config.method == "sb3-dqn" else (FlushingQRDQN, QRDQN)
    accepted = set(inspect.signature(base.__init__).parameters) | {"flush_denormal"}
    algo = {key: value for key, value in algo_kwargs(config).items() if key in accepted}
    policy = {key: value for key, value in policy_kwargs(config).items() if key not in ("init", "dueling")}
    policy["optimizer_class"] = th.optim.Adam
    model = own("MlpPolicy", make_vec_env(config, 0), seed=0, device="cpu", policy_kwargs=policy, **algo)
    model.set_logger(Logger(folder=None, output_formats=[]))
    return model


@pytest.mark.parametrize(
    ("experiment", "lean_class"),
    [("dqn-zoo", PaperDQN), ("qrdqn-zoo", LeanQRDQN), ("qrdqn-tuned", LeanQRDQN)],
)
def test_sb3_rows_learn_their_own_classes_weights_and_episodes_bit_for_bit(experiment, lean_class):
    ours = build(experiment, *SHORT)  # each model built, then trained: SB3 seeds the global RNGs
    assert type(ours) is lean_class
    start = {name: value.clone() for name, value in ours.policy.state_dict().items()}
    ours.learn(STEPS)
    written_out = ours._dense_gradient() if isinstance(ours, PaperDQN) else ours._quantile_layers()
    assert written_out is not None  # the lean step ran, not autograd's fallback
    theirs = own_class_model(experiment, *SHORT)
    assert type(theirs.policy).__module__.startswith(("stable_baselines3", "sb3_contrib"))
    theirs.learn(STEPS)
    assert ours._n_updates == theirs._n_updates > 300
    mine, own = ours.policy.state_dict(), theirs.policy.state_dict()
    assert mine.keys() == own.keys()
    assert all(th.equal(mine[name], own[name]) for name in mine)
    assert any(not th.equal(mine[name], start[name]) for name in mine)  # it did learn
    episodes = [info["r"] for info in ours.ep_info_buffer]
    assert len(episodes) > 10 and episodes == [info["r"] for info in theirs.ep_info_buffer]
    observations = np.random.default_rng(0).normal(size=(64, 4)).astype(np.float32)
    short, _ = ours.policy.predict(observations)  # the lean policy's short path
    sb3s, _ = BasePolicy.predict(ours.policy, observations)  # SB3's own path, same weights
    assert short.shape == sb3s.shape == (64,) and np.array_equal(short, sb3s) and len(set(short)) == 2


def test_a_quantile_network_the_lean_step_does_not_cover_takes_sb3_contribs_train():
    ours = build("qrdqn-zoo", *SHORT, "policy.activation=tanh")
    ours.learn(400)
    assert ours._quantile_layers() is None and ours._n_updates > 0
    theirs = own_class_model("qrdqn-zoo", *SHORT, "policy.activation=tanh")
    theirs.learn(400)
    mine, own = ours.policy.state_dict(), theirs.policy.state_dict()
    assert all(th.equal(mine[name], own[name]) for name in mine)
