"""The paper's DQN family: targets, MSE loss, accuracy, dueling head, epsilon, target updates."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch as th
from stable_baselines3.common.callbacks import BaseCallback

from custom_policies import DuelingQNetwork, PaperDQN
from custom_policies.dqn import keras_accuracy
from tests.conftest import build


def fill_buffer(model: PaperDQN, steps: int = 400) -> None:
    """Collect real transitions without any gradient step (learning starts after the budget)."""
    model.learning_starts = 10**9
    model.learn(steps)


def hand_targets(model: PaperDQN, data, mode: str) -> th.Tensor:
    with th.no_grad():
        online_next = model.q_net(data.next_observations)
        target_next = model.q_net_target(data.next_observations)
        if mode == "online":
            next_values = online_next.max(dim=1).values
        elif mode == "target":
            next_values = target_next.max(dim=1).values
        else:
            best = online_next.argmax(dim=1)
            next_values = target_next[th.arange(len(best)), best]
        return data.rewards.flatten() + (1 - data.dones.flatten()) * model.gamma * next_values


def loss_and_accuracy_by_hand(model: PaperDQN, seed: int, mode: str) -> tuple[float, float]:
    np.random.seed(seed)
    data = model.replay_buffer.sample(model.batch_size)
    targets = hand_targets(model, data, mode)
    with th.no_grad():
        q_values = model.q_net(data.observations)
    actions = data.actions.flatten().long()
    target_vector = q_values.clone()
    target_vector[th.arange(len(actions)), actions] = targets
    loss = float(((target_vector - q_values) ** 2).mean())  # Keras's MSE over the target vector
    accuracy = float((target_vector.argmax(dim=1) == q_values.argmax(dim=1)).float().mean())
    return loss, accuracy


def perturb_target(model: PaperDQN) -> None:
    """Make the target network disagree with the online one, as it does between updates."""
    th.manual_seed(123)
    with th.no_grad():
        for param in model.q_net_target.parameters():
            param.add_(th.randn_like(param) * 0.5)


@pytest.mark.parametrize(
    ("method", "mode"), [("dqn", "online"), ("dqn-target", "target"), ("ddqn", "double")]
)
def test_logged_loss_and_accuracy_equal_hand_computation(small_dqn, method, mode):
    model = small_dqn("ddqn-initial", f"method={method}")
    assert model.target_mode == mode  # the method decides the target mode
    fill_buffer(model)
    perturb_target(model)
    expected_loss, expected_accuracy = loss_and_accuracy_by_hand(model, seed=7, mode=mode)
    np.random.seed(7)
    model.train(gradient_steps=1, batch_size=model.batch_size)
    logged = model.logger.name_to_value
    assert logged["train/loss"] == pytest.approx(expected_loss, rel=1e-5)
    assert logged["train/accuracy"] == pytest.approx(expected_accuracy)
    assert model.drain_step_metrics() == pytest.approx({"loss": expected_loss, "accuracy": expected_accuracy})
    assert model.drain_step_metrics() == {}  # drained: the next episode starts afresh


def test_keras_accuracy_on_a_hand_made_batch():
    """Row 0: target vector [5, 2] -> argmax 0, prediction [1, 2] -> 1: miss. Row 1: [3, -1] vs [3, 0]:
    both 0: hit. Row 2: action 1's target 0.5 < 4 leaves argmax 0 as predicted: hit. Row 3: the
    target lifts action 1 above action 0: miss. So 2 of 4."""
    q_values = th.tensor([[1.0, 2.0], [3.0, 0.0], [4.0, 1.0], [2.0, 1.0]])
    actions = th.tensor([[0], [1], [1], [1]])
    targets = th.tensor([[5.0], [-1.0], [0.5], [9.0]])
    assert float(keras_accuracy(q_values, actions, targets)) == 0.5


def test_double_differs_from_vanilla_where_networks_disagree(small_dqn):
    model = small_dqn("ddqn-initial")
    fill_buffer(model)
    perturb_target(model)
    np.random.seed(3)
    data = model.replay_buffer.sample(model.batch_size)
    with th.no_grad():
        disagree = model.q_net(data.next_observations).argmax(1) != model.q_net_target(
            data.next_observations
        ).argmax(1)
    double, vanilla = hand_targets(model, data, "double"), hand_targets(model, data, "target")
    live = data.dones.flatten() == 0
    assert bool((disagree & live).any()), "the constructed batch must contain disagreements"
    assert th.allclose(double[~disagree], vanilla[~disagree])
    assert bool((double[disagree & live] < vanilla[disagree & live]).all())


def test_loss_is_kerass_target_vector_mse_not_huber(small_dqn):
    """The paper's loss is Keras's MSE over the 2-wide target vector: half the squared TD error."""
    model = small_dqn("dqn-initial")
    fill_buffer(model)
    expected, _ = loss_and_accuracy_by_hand(model, seed=11, mode="online")
    np.random.seed(11)
    data = model.replay_buffer.sample(model.batch_size)
    with th.no_grad():
        chosen = model.q_net(data.observations).gather(1, data.actions.long()).flatten()
    targets = hand_targets(model, data, "online")
    squared = float(((chosen - targets) ** 2).mean())
    huber = float(th.nn.functional.smooth_l1_loss(chosen, targets))
    np.random.seed(11)
    model.train(gradient_steps=1, batch_size=model.batch_size)
    logged = model.logger.name_to_value["train/loss"]
    assert logged == pytest.approx(expected, rel=1e-5)
    assert logged == pytest.approx(squared / 2, rel=1e-5)  # the untaken action's entry adds 0 of 2
    assert abs(logged - huber) > 0.1 * expected


def test_no_gradient_clipping(small_dqn):
    """With max_grad_norm null a large gradient reaches the optimizer unclipped."""
    model = small_dqn(
        "dqn-initial", "policy.optimizer=sgd", "policy.optimizer_kwargs={}", "algo.learning_rate=1e-3"
    )
    fill_buffer(model)
    before = [p.detach().clone() for p in model.q_net.parameters()]
    np.random.seed(5)
    data = model.replay_buffer.sample(model.batch_size)
    q = model.q_net(data.observations).gather(1, data.actions.long())
    targets = hand_targets(model, data, "online").reshape(-1, 1)
    (th.nn.functional.mse_loss(q, targets) / 2).backward()  # keras_mse: half the squared TD error
    grads = [p.grad.detach().clone() for p in model.q_net.parameters()]
    model.policy.optimizer.zero_grad()
    np.random.seed(5)
    model.train(gradient_steps=1, batch_size=model.batch_size)
    norm = math.sqrt(sum(float((g**2).sum()) for g in grads))
    assert norm > 10  # SB3 would clip this to 10
    for old, new, grad in zip(before, model.q_net.parameters(), grads, strict=True):
        assert th.allclose(new.detach(), old - 1e-3 * grad, atol=1e-6)


def test_dueling_q_is_v_plus_a_minus_mean_a():
    model = build("dueling-initial")
    q_net = model.q_net
    assert isinstance(q_net, DuelingQNetwork)
    obs = th.tensor([[0.1, -0.2, 0.03, 0.4], [-1.0, 0.5, -0.1, 0.0]])
    with th.no_grad():
        hidden = q_net.trunk(obs)
        value = hidden @ q_net.value_head.weight.T + q_net.value_head.bias
        advantage = hidden @ q_net.advantage_head.weight.T + q_net.advantage_head.bias
        expected = value + advantage - advantage.mean(dim=1, keepdim=True)
        assert th.allclose(q_net(obs), expected, atol=1e-6)
        assert q_net.value_head.out_features == 1 and q_net.advantage_head.out_features == 2
    assert [m.out_features for m in q_net.trunk if isinstance(m, th.nn.Linear)] == [512, 256, 64]


class ActionRecorder(BaseCallback):
    """Records the actions, epsilon and gradient-step count at every env step."""

    def __init__(self) -> None:
        super().__init__()
        self.rows: list[tuple[int, int, float, int]] = []

    def _on_step(self) -> bool:
        self.rows.append(
            (
                self.num_timesteps,
                int(self.locals["actions"][0]),
                self.model.exploration_rate,
                self.model._n_updates,
            )
        )
        return True


def test_epsilon_decays_per_gradient_step_and_no_greedy_action_before_learning(small_dqn):
    model = small_dqn("ddqn-initial", "algo.learning_starts=299")
    with th.no_grad():  # a greedy policy would always push left
        last = [m for m in model.q_net.modules() if isinstance(m, th.nn.Linear)][-1]
        last.bias.copy_(th.tensor([1e3, -1e3]))
    recorder = ActionRecorder()
    model.learn(1500, callback=recorder)
    warmup = [action for step, action, _, _ in recorder.rows if step <= 300]
    assert 0.35 < np.mean(warmup) < 0.65  # uniform random, not the greedy 0
    assert all(eps == 1.0 for step, _, eps, _ in recorder.rows if step <= 300)
    k = model._n_updates
    assert k == 1500 - 299
    assert model.exploration_rate == pytest.approx(max(0.01, 0.999**k))
    for _, _, eps, updates in recorder.rows:
        assert eps == pytest.approx(max(0.01, 0.999**updates))


class TargetTracker(BaseCallback):
    """Snapshots of the target and online parameters and the done flags at every env step."""

    def __init__(self) -> None:
        super().__init__()
        self.snapshots: list[tuple[th.Tensor, th.Tensor, bool]] = []

    def _on_step(self) -> bool:
        flat = th.nn.utils.parameters_to_vector
        self.snapshots.append(
            (
                flat(self.model.q_net_target.parameters()).detach().clone(),
                flat(self.model.q_net.parameters()).detach().clone(),
                bool(self.locals["dones"][0]),
            )
        )
        return True


def test_target_changes_once_per_episode_by_tau_rule(small_dqn):
    tau = 0.5
    model = small_dqn("ddqn-initial", "algo.learning_starts=50", f"algo.tau={tau}")
    tracker = TargetTracker()
    model.learn(600, callback=tracker)
    updates = 0
    for (target, online, done), (next_target, _, _) in zip(
        tracker.snapshots, tracker.snapshots[1:], strict=False
    ):
        if done:
            updates += 1
            assert th.allclose(next_target, (1 - tau) * target + tau * online, atol=1e-6)
        else:
            assert th.equal(next_target, target)
    episodes = sum(done for _, _, done in tracker.snapshots[:-1])
    assert updates == episodes >= 10


def test_online_mode_keeps_no_target_copy_and_loads_older_files(small_dqn, tmp_path):
    model = small_dqn("dqn-initial")
    assert model.q_net_target is model.q_net  # no second network in memory or in model.zip
    online = {k: v.clone() for k, v in model.get_parameters()["policy"].items() if k.startswith("q_net.")}
    # A file written before the alias held a separate, stale target copy: it must not win.
    params = model.get_parameters()
    stale = {k: v + 1 if k.startswith("q_net_target.") else v for k, v in params["policy"].items()}
    model.set_parameters({**params, "policy": stale})
    assert all(th.equal(model.get_parameters()["policy"][k], v) for k, v in online.items())
    model.save(tmp_path / "model.zip")
    loaded = PaperDQN.load(tmp_path / "model.zip")
    assert loaded.q_net_target is loaded.q_net
    assert all(th.equal(loaded.get_parameters()["policy"][k], v) for k, v in online.items())
