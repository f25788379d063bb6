"""The SB3 rows on the harness's lean path learn what SB3's and sb3-contrib's own classes learn.

Method sb3-dqn runs PaperDQN with SB3's targets, loss and schedule (harness.config.methods.SB3_DQN), method
qrdqn runs LeanQRDQN, and method sb3-ppo runs LeanPPO: each writes its networks' gradients out
instead of running autograd's engine over them. Method trpo runs LeanTRPO, sb3-contrib's update on
the lean rollout forward. Each row here trains once through the harness and once with the
algorithm's own class (SB3's DQN and PPO, sb3-contrib's QRDQN and TRPO, with torch's Adam and their
MlpPolicy), and must end with the same weights and the same episodes, bit for bit.
"""

from __future__ import annotations

import inspect

import numpy as np
import pytest
import torch as th
from sb3_contrib import QRDQN, TRPO
from sb3_contrib.common.utils import quantile_huber_loss
from stable_baselines3 import DQN, PPO
from stable_baselines3.common.logger import Logger
from stable_baselines3.common.policies import ActorCriticPolicy, BasePolicy

from custom_policies.dqn.dqn import PaperDQN
from custom_policies.ppo import LeanPPO
from custom_policies.qrdqn import LeanQRDQN
from custom_policies.qrdqn.losses import quantile_huber_loss_and_grad
from custom_policies.speed.flat import ALIGNMENT
from custom_policies.speed.flushing import FlushingDQN, FlushingQRDQN
from custom_policies.trpo import LeanTRPO
from harness.config.experiment import load_experiment
from harness.envs.make import make_vec_env
from harness.training.build import algo_kwargs, policy_kwargs
from tests.conftest import build

# Budgets shrunk so that a run makes a few hundred gradient steps; every other setting is the row's.
SHORT = ("algo.learning_starts=200", "algo.train_freq=32", "algo.gradient_steps=16")
STEPS = 1500


# The algorithm's own class for each method (the DQNs with denormals flushed, as the harness's rows),
# and the class whose signature lists its arguments.
OWN_CLASSES = {
    "sb3-dqn": (FlushingDQN, DQN),
    "qrdqn": (FlushingQRDQN, QRDQN),
    "sb3-ppo": (PPO, PPO),
    "trpo": (TRPO, TRPO),
}


def assert_learned_the_same(ours, theirs, start: dict[str, th.Tensor]) -> None:
    """The same weights bit for bit, moved from ``start``, and the same episodes."""
    mine, own = ours.policy.state_dict(), theirs.policy.state_dict()
    assert mine.keys() == own.keys()
    assert all(th.equal(mine[name], own[name]) for name in mine)
    assert any(not th.equal(mine[name], start[name]) for name in mine)  # it did learn
    episodes = [info["r"] for info in ours.ep_info_buffer]
    assert len(episodes) > 10 and episodes == [info["r"] for info in theirs.ep_info_buffer]


def own_class_model(experiment: str, *overrides: str):
    """The experiment as its algorithm's own class would run it: SB3's DQN or PPO, sb3-contrib's
    QRDQN or TRPO, their MlpPolicy, torch's Adam."""
    config = load_experiment(experiment, overrides)
    own, base = OWN_CLASSES[config.method]
    accepted = set(inspect.signature(base.__init__).parameters) | {"flush_denormal"}
    algo = {key: value for key, value in algo_kwargs(config).items() if key in accepted}
    policy = {key: value for key, value in policy_kwargs(config).items() if key not in ("init", "dueling")}
    policy["optimizer_class"] = th.optim.Adam
    model = own("MlpPolicy", make_vec_env(config, 0), seed=0, device="cpu", policy_kwargs=policy, **algo)
    model.set_logger(Logger(folder=None, output_formats=[]))
    return model


@pytest.mark.slow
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
    assert_learned_the_same(ours, theirs, start)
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


@pytest.mark.parametrize("n_quantiles", [10, 25, 200])
def test_the_quantile_huber_loss_and_its_gradient_are_sb3_contribs_and_autograds_bit_for_bit(n_quantiles):
    """LeanQRDQN's loss and gradient without autograd: the same bits as sb3-contrib's
    quantile_huber_loss and its backward, with pairwise differences of exactly 0 and exactly 1 (where
    the Huber loss changes branch) and both branches well represented."""
    generator = th.Generator().manual_seed(n_quantiles)
    for scale in (0.3, 3.0):
        current = th.randn(64, n_quantiles, generator=generator) * scale
        target = th.randn(64, n_quantiles, generator=generator) * 2
        target[:, :2], target[:, 2] = current[:, :2], current[:, 2] + 1.0
        leaf = current.clone().requires_grad_()
        loss = quantile_huber_loss(leaf, target, sum_over_quantiles=True)
        loss.backward()
        ours, grad = quantile_huber_loss_and_grad(current, target)
        assert leaf.grad is not None and grad.shape == leaf.grad.shape
        assert th.equal(ours, loss.detach()) and th.equal(grad, leaf.grad)


class Recording(Logger):
    """SB3's logger, writing nothing, keeping every ``train/`` value recorded, in order."""

    def __init__(self) -> None:
        super().__init__(folder=None, output_formats=[])
        self.train: list[tuple[str, float]] = []

    def record(self, key: str, value: object, exclude: object = None) -> None:
        if key.startswith("train/"):
            self.train.append((key, float(value)))  # type: ignore[arg-type]
        super().record(key, value, exclude)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("experiment", "overrides", "steps"),
    [
        ("ppo-sb3", (), 1600),  # full batch, 80 epochs
        ("ppo-sb3", ("algo.target_kl=0.002",), 1600),  # the KL stop ends updates early
        ("ppo-sb3", ("algo.n_steps=200", "algo.batch_size=50", "algo.n_epochs=10"), 2000),  # mini-batches
        ("ppo-zoo", (), 2048),  # 8 envs, 20 epochs, gradient clipping at 0.5, linear clip range
        ("ppo-sb3", ("algo.ent_coef=0.01",), 1200),  # an entropy bonus: SB3's own train
        ("trpo-zoo", ("algo.n_steps=128", "algo.batch_size=128", "algo.n_critic_updates=5"), 1024),
    ],
)
def test_on_policy_rows_learn_their_own_classes_weights_episodes_and_logs_bit_for_bit(
    experiment, overrides, steps
):
    ours = build(experiment, *overrides)  # each model built, then trained: SB3 seeds the global RNGs
    assert type(ours) is (LeanTRPO if experiment.startswith("trpo") else LeanPPO)
    written_out = isinstance(ours, LeanPPO) and ours.lean_update() is not None
    assert written_out == (isinstance(ours, LeanPPO) and "algo.ent_coef=0.01" not in overrides)
    start = {name: value.clone() for name, value in ours.policy.state_dict().items()}
    ours.set_logger(Recording())
    ours.learn(steps)
    theirs = own_class_model(experiment, *overrides)
    assert type(theirs.policy) is ActorCriticPolicy and type(theirs.policy.optimizer) is th.optim.Adam
    theirs.set_logger(Recording())
    theirs.learn(steps)
    assert ours._n_updates == theirs._n_updates > 0
    if "algo.target_kl=0.002" in overrides:
        assert ours._n_updates < steps // ours.n_steps * ours.n_epochs  # the KL stop cut updates short
    assert_learned_the_same(ours, theirs, start)
    recorded, expected = ours.logger.train, theirs.logger.train  # type: ignore[attr-defined]
    assert len(recorded) > 10 and recorded == expected
    if isinstance(ours, LeanPPO):  # (TRPO replaces the actor's tensors: FlatAdam runs torch's step)
        # one flat buffer (FlatAdam), each slice aligned as a tensor of its own would be
        assert len({p.untyped_storage().data_ptr() for p in ours.policy.parameters()}) == 1
        assert all(p.data_ptr() % ALIGNMENT == 0 for p in ours.policy.parameters())
