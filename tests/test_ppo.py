"""The paper's PPO: two optimizers, the KL early stop, reward-to-go and GAE targets, learning, zoo rows."""

from __future__ import annotations

import csv
import types

import numpy as np
import pytest
import torch as th
from gymnasium import spaces

from custom_policies import PaperPPO, RewardToGoRolloutBuffer
from harness.config.experiment import load_experiment
from harness.training.callbacks import EPISODE_COLUMNS, EPOCH_COLUMNS
from harness.training.evaluate import evaluate
from harness.training.safe_load import load_model
from harness.training.train import train
from tests.conftest import build


def flat(params) -> th.Tensor:
    return th.nn.utils.parameters_to_vector([p.detach().clone() for p in params])


def test_two_optimizers_hold_actor_and_critic_parameters():
    model = build("ppo")
    policy = model.policy
    actor, critic = model.policy.optimizer, model.critic_optimizer
    actor_ids = {id(p) for group in actor.param_groups for p in group["params"]}
    critic_ids = {id(p) for group in critic.param_groups for p in group["params"]}
    assert actor_ids == {id(p) for p in policy.actor_parameters()}
    assert critic_ids == {id(p) for p in policy.critic_parameters()}
    assert not actor_ids & critic_ids
    assert actor_ids | critic_ids == {id(p) for p in policy.parameters()}
    assert actor.param_groups[0]["lr"] == 3e-4 and critic.param_groups[0]["lr"] == 1e-3
    assert isinstance(actor, th.optim.Adam) and isinstance(critic, th.optim.Adam)
    assert [m.out_features for m in policy.mlp_extractor.policy_net if isinstance(m, th.nn.Linear)] == [
        64,
        64,
    ]
    assert [m.out_features for m in policy.mlp_extractor.value_net if isinstance(m, th.nn.Linear)] == [64, 64]
    assert all(isinstance(m, th.nn.Tanh) for m in policy.mlp_extractor.policy_net if not hasattr(m, "weight"))


def reference_train(model: PaperPPO) -> None:
    """The keras.io reference order, written out: every actor iteration (each with its own backward
    pass and a separate no-grad pass for the KL after the step), then every critic iteration."""
    model.policy.set_training_mode(True)
    data = next(model.rollout_buffer.get(batch_size=None))
    obs, old, actions = data.observations, data.old_log_prob, data.actions.long().flatten()
    advantages = (data.advantages - data.advantages.mean()) / (data.advantages.std(correction=0) + 1e-8)
    actor_iterations, approx_kl = 0, 0.0
    for _ in range(model.n_epochs):
        ratio = th.exp(model.policy.get_distribution(obs).log_prob(actions) - old)
        loss = -th.min(ratio * advantages, th.clamp(ratio, 0.8, 1.2) * advantages).mean()
        model.policy.optimizer.zero_grad()
        loss.backward()
        model.policy.optimizer.step()
        actor_iterations += 1
        with th.no_grad():
            approx_kl = (old - model.policy.get_distribution(obs).log_prob(actions)).mean().item()
        if approx_kl > 1.5 * model.target_kl:
            break
    for _ in range(model.vf_n_epochs):
        loss = th.nn.functional.mse_loss(model.policy.predict_values(obs).flatten(), data.returns)
        model.critic_optimizer.zero_grad()
        loss.backward()
        model.critic_optimizer.step()
    model.logger.record("train/actor_iterations", actor_iterations)
    model.logger.record("train/approx_kl", approx_kl)


@pytest.mark.parametrize("learning_rate", ["3e-4", "0.05"])  # 0.05: the KL stop fires
def test_update_equals_the_reference_order_bit_for_bit(learning_rate):
    """PaperPPO.train steps actor and critic together and reuses each post-step pass; the weights,
    the KL and the iteration count must be those of the reference order exactly."""
    overrides = ("algo.n_steps=200", f"algo.learning_rate={learning_rate}")
    ours = build("ppo", *overrides)  # each built (seeded) just before it learns: one global torch RNG
    ours.learn(400)
    reference = build("ppo", *overrides)
    reference.train = types.MethodType(reference_train, reference)  # the same model, the other update
    reference.learn(400)
    for params in ("actor_parameters", "critic_parameters"):
        assert th.equal(flat(getattr(ours.policy, params)()), flat(getattr(reference.policy, params)()))
    for key in ("train/actor_iterations", "train/approx_kl"):
        assert ours.logger.name_to_value[key] == reference.logger.name_to_value[key]
    if learning_rate == "0.05":
        assert ours.logger.name_to_value["train/actor_iterations"] < 80


def test_kl_early_stop_fires_and_critic_runs_all_iterations():
    model = build("ppo", "algo.n_steps=200", "algo.learning_rate=0.05")  # a step this large overshoots the KL
    model.learn(200)
    logged = model.logger.name_to_value
    assert logged["train/actor_iterations"] < 80
    assert logged["train/approx_kl"] > 1.5 * 0.01
    assert logged["train/critic_iterations"] == 80

    calm = build("ppo", "algo.n_steps=200", "algo.target_kl=null")
    calm.learn(200)
    assert calm.logger.name_to_value["train/actor_iterations"] == 80


def test_reward_to_go_and_gae_on_a_hand_made_rollout():
    """Steps 0-2: an episode that terminates (reward 0); steps 3-4: one cut by the rollout's end."""
    gamma, lam, last_value = 0.9, 0.8, 0.8
    buffer = RewardToGoRolloutBuffer(
        5, spaces.Box(-1, 1, (1,)), spaces.Discrete(2), gamma=gamma, gae_lambda=lam, n_envs=1
    )
    rewards, starts, values = [1.0, 1.0, 0.0, 1.0, 1.0], [1, 0, 0, 1, 0], [0.5, 0.4, 0.3, 0.6, 0.7]
    for reward, start, value in zip(rewards, starts, values, strict=True):
        buffer.add(
            np.zeros((1, 1)),
            np.zeros((1, 1)),
            np.array([reward]),
            np.array([start]),
            th.tensor([value]),
            th.tensor([0.0]),
        )
    buffer.compute_returns_and_advantage(th.tensor([last_value]), np.array([False]))

    r4 = 1 + gamma * last_value
    expected_returns = [1 + gamma * 1, 1, 0, 1 + gamma * r4, r4]
    assert buffer.returns.flatten() == pytest.approx(expected_returns)

    deltas = [
        1 + gamma * 0.4 - 0.5,
        1 + gamma * 0.3 - 0.4,
        0 - 0.3,
        1 + gamma * 0.7 - 0.6,
        1 + gamma * last_value - 0.7,
    ]
    a4 = deltas[4]
    a3 = deltas[3] + gamma * lam * a4
    a2 = deltas[2]
    a1 = deltas[1] + gamma * lam * a2
    a0 = deltas[0] + gamma * lam * a1
    assert buffer.advantages.flatten() == pytest.approx([a0, a1, a2, a3, a4])


def test_critic_optimizer_survives_save_and_load(tmp_path):
    model = build("ppo", "algo.n_steps=200")
    model.learn(200)
    model.save(tmp_path / "model.zip")
    loaded = load_model(load_experiment("ppo"), tmp_path / "model.zip")
    assert isinstance(loaded, PaperPPO)
    saved, restored = model.critic_optimizer.state_dict(), loaded.critic_optimizer.state_dict()
    assert saved["param_groups"][0]["lr"] == restored["param_groups"][0]["lr"] == 1e-3
    first = next(iter(saved["state"]))
    assert th.equal(saved["state"][first]["exp_avg"], restored["state"][first]["exp_avg"])


@pytest.mark.slow
def test_ppo_learns_on_a_reduced_budget(tmp_path):
    config = load_experiment("ppo", ["budget.timesteps=16000", "test.episodes=20"])
    run_dir = train(config, 0, tmp_path / "run", progress_bar=False)
    assert evaluate(run_dir)["mean"] > 100  # random play scores about 22
    with open(run_dir / "epochs.csv", newline="") as handle:
        epochs = list(csv.DictReader(handle))
    assert len(epochs) == 40 and list(epochs[0]) == list(EPOCH_COLUMNS)
    assert all(int(e["critic_iterations"]) == 80 and 1 <= int(e["actor_iterations"]) <= 80 for e in epochs)


@pytest.mark.parametrize(
    ("experiment", "steps"),
    [
        ("ppo-sb3", 800),
        ("ppo-zoo", 512),
        ("dqn-zoo", 1600),
        ("qrdqn-zoo", 1600),
        ("trpo-zoo", 1024),
    ],
)
def test_comparison_rows_train_through_the_same_commands(tmp_path, experiment, steps):
    config = load_experiment(experiment, [f"budget.timesteps={steps}", "test.episodes=3"])
    run_dir = train(config, 0, tmp_path / "run", progress_bar=False)
    assert {"config.yaml", "episodes.csv", "model.zip", "status"} <= {p.name for p in run_dir.iterdir()}
    assert evaluate(run_dir)["episodes"] == 3
    with open(run_dir / "episodes.csv", newline="") as handle:
        episodes = list(csv.DictReader(handle))
    assert episodes and list(episodes[0]) == list(EPISODE_COLUMNS)
    assert all(e["score"] and e["reward"] and e["q_value"] for e in episodes)
    if config.method in ("sb3-ppo", "trpo"):
        with open(run_dir / "epochs.csv", newline="") as handle:
            epochs = list(csv.DictReader(handle))
        assert epochs and all(e["value_loss"] for e in epochs)


@pytest.mark.parametrize("experiment", ["ppo", "ppo-sb3", "trpo-zoo"])
def test_nan_logits_stop_training_with_torchs_message(experiment):
    """The lean rollout draws without multinomial's per-step check; RefusesNanRollouts refuses the
    rollout instead, with the error a trial's guard already catches (harness.tuning.tune.CAUGHT)."""
    from harness.tuning.tune import CAUGHT

    model = build(experiment, "algo.n_steps=64", "algo.batch_size=64")
    with th.no_grad():
        model.policy.action_net.weight.fill_(float("nan"))
    with pytest.raises(RuntimeError, match="probability tensor contains either `inf`, `nan`") as raised:
        model.learn(64)
    assert isinstance(raised.value, CAUGHT)
