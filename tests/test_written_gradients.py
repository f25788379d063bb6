"""The written-out gradients (the DQN family's dense step, a CNN's dense head, dense_backward, PaperPPO's
actor and critic) and the module-free actor-critic forward: autograd's and SB3's bits."""

from __future__ import annotations

import functools

import numpy as np
import pytest
import torch as th
from stable_baselines3.common.policies import ActorCriticPolicy

from custom_policies.ppo.policies import LeanActorCritic
from tests.conftest import build


@pytest.mark.parametrize(
    ("experiment", "overrides"),
    [
        ("dqn-initial", ()),  # online target, keras_mse, RMSprop
        ("ddqn-initial", ()),  # double
        ("dqn-v2", ()),  # five hidden layers, Adam
        ("ddqn-initial", ("algo.loss=mse",)),
        ("ddqn-initial", ("algo.loss=huber", "algo.target_mode=double")),
        ("dqn-initial", ("method=dqn-target", "algo.target_update_interval=500")),  # SB3's max over Q'
        # SB3's DQN loss with a clip that binds (dqn-zoo clips at 10): Huber, a target network
        ("dqn-initial", ("method=dqn-target", "algo.loss=huber", "algo.max_grad_norm=0.05")),
        # SB3's target rule: max over a target network
    ],
)
def test_written_out_backward_is_autogradss_bit_for_bit(experiment, overrides):
    """The dense path's parameters after 300 gradient steps equal autograd's exactly."""
    params, used = [], []
    for dense in (True, False):
        model = build(experiment, "policy.net_arch=[64, 32]", "algo.learning_starts=200", *overrides)
        if not dense:
            model._dense = None  # decided: autograd
        model.learn(500)
        used.append(model._dense is not None)
        params.append(th.nn.utils.parameters_to_vector(model.policy.parameters()).detach())
    assert used == [True, False]
    assert th.equal(params[0], params[1])


@pytest.mark.slow
@pytest.mark.parametrize(
    ("experiment", "overrides"),
    [
        ("cnn-dqn", ("env.downsample=8",)),  # the paper's CNN on 30x75 frames, online target, bf16 convs
        ("cnn-dqn", ("env.downsample=8", "algo.precision=fp32", "algo.channels_last=false")),
        ("cnn-dqn-stack", ("algo.max_grad_norm=null",)),  # NatureCNN, double, a target network, Huber
        ("cnn-dqn-stack", ()),  # the same with its gradient-norm clip at 10
    ],
)
def test_written_out_head_after_a_cnn_is_autograds_bit_for_bit(experiment, overrides):
    """A CNN's dense head written out (the CNN's backward by autograd): parameters after 40 gradient
    steps equal autograd's for the whole network exactly, and so do the episodes."""
    params, used, scores = [], [], []
    for dense in (True, False):
        model = build(
            experiment, "policy.net_arch=[32]", "algo.learning_starts=60", "algo.buffer_size=200", *overrides
        )
        if not dense:
            model._dense = None  # decided: autograd
        model.learn(100)
        used.append(model._dense is not None)
        params.append(th.cat([p.detach().reshape(-1) for p in model.q_net.parameters()]))  # channels_last
        scores.append([info["r"] for info in model.ep_info_buffer])
    assert used == [True, False]
    assert th.equal(params[0], params[1])
    assert scores[0] == scores[1] and len(scores[0]) > 1


def test_dense_backward_writes_autogradss_bits_into_gradient_views_at_any_offset():
    """MKL's product rounds otherwise into an output not aligned as a fresh tensor: gradient views of
    one flat buffer that start after a 1- or 2-element bias still get autograd's bits."""
    from custom_policies.speed.dense import dense_backward

    generator = th.Generator().manual_seed(0)
    layers = [th.nn.Linear(4, 64), th.nn.Linear(64, 64), th.nn.Linear(64, 1)]
    obs = th.randn(400, 4, generator=generator)
    grad = th.randn(400, 1, generator=generator)
    out, inputs = obs, []
    for index, layer in enumerate(layers):
        inputs.append(out)
        out = th.addmm(layer.bias, out, layer.weight.t())
        out = th.tanh(out) if index < len(layers) - 1 else out
    out.backward(grad)
    autograds = [t.grad.clone() for layer in layers for t in (layer.weight, layer.bias)]
    tensors = [t for layer in layers for t in (layer.weight, layer.bias)]
    for offset in (0, 1, 2, 3):
        buffer = th.zeros(offset + sum(t.numel() for t in tensors))
        start = offset
        for tensor in tensors:
            tensor.grad = buffer[start : start + tensor.numel()].view_as(tensor)
            start += tensor.numel()
        with th.no_grad():
            dense_backward(layers, grad, [t.detach() for t in inputs], "tanh")
        assert all(th.equal(t.grad, g) for t, g in zip(tensors, autograds, strict=True)), offset
        assert tensors[0].grad.untyped_storage().data_ptr() == buffer.untyped_storage().data_ptr()


@pytest.mark.parametrize(
    "overrides", [(), ("policy.activation=relu",), ("policy.net_arch={pi: [8], vf: [32, 16, 8]}",)]
)
def test_ppo_critics_written_out_gradients_are_autogradss_bit_for_bit(overrides):
    """LeanActorCritic.value_loss_and_grad: the loss and every critic gradient equal autograd's
    through SB3's predict_values, for tanh and ReLU critics of any depth."""
    policy = build("ppo", *overrides).policy
    lean = policy.lean()
    assert isinstance(lean, LeanActorCritic) and lean.critic_activation in ("tanh", "relu")
    rng = np.random.default_rng(2)
    obs = th.as_tensor(rng.normal(size=(400, 4)).astype(np.float32))
    returns = th.as_tensor(rng.normal(scale=30.0, size=400).astype(np.float32))
    critic = policy.critic_parameters()
    expected = th.nn.functional.mse_loss(policy.predict_values(obs).flatten(), returns)
    expected.backward()
    autograds = [p.grad.clone() for p in critic]
    for p in critic:
        p.grad.fill_(7.0)  # overwritten, not accumulated
    loss = lean.value_loss_and_grad(obs, returns)
    assert th.equal(loss, expected.detach())
    assert all(th.equal(p.grad, g) for p, g in zip(critic, autograds, strict=True))
    # SB3's PPO: vf_coef * F.mse_loss(returns, values), the arguments the other way round
    for p in critic:
        p.grad = None
    sb3s = th.nn.functional.mse_loss(returns, policy.predict_values(obs).flatten())
    (0.3 * sb3s).backward()
    unscaled, autograds = autograds, [p.grad.clone() for p in critic]
    assert not any(th.equal(g, u) for g, u in zip(autograds, unscaled, strict=True))
    assert th.equal(lean.value_loss_and_grad(obs, returns, scale=0.3), sb3s.detach())
    assert all(th.equal(p.grad, g) for p, g in zip(critic, autograds, strict=True))


@pytest.mark.parametrize(
    "overrides", [(), ("policy.activation=relu",), ("policy.net_arch={pi: [32, 16, 8], vf: [8]}",)]
)
@pytest.mark.parametrize("old", ["the same policy", "drifted"])
def test_ppo_actors_written_out_gradients_are_autogradss_bit_for_bit(overrides, old):
    """LeanActorCritic.clip_loss_and_grad: PPO's clipped loss and every actor gradient equal
    autograd's through PaperPPO._actor_loss; ratios at 1 (every term a tie of the min), inside
    and outside the clip range."""
    model = build("ppo", *overrides)
    lean = model.policy.lean()
    assert isinstance(lean, LeanActorCritic) and lean.actor_activation in ("tanh", "relu")
    rng = np.random.default_rng(4)
    obs = th.as_tensor(rng.normal(size=(400, 4)).astype(np.float32))
    actions = th.as_tensor(rng.integers(0, 2, size=400))
    advantages = th.as_tensor(rng.normal(size=400).astype(np.float32))
    with th.no_grad():
        old_log_prob = lean.log_prob(obs, actions)
    if old == "drifted":
        old_log_prob = old_log_prob + th.as_tensor(rng.normal(scale=0.3, size=400).astype(np.float32))
    actor = model.policy.actor_parameters()
    expected = model._actor_loss(lean.log_prob(obs, actions), advantages, old_log_prob, 0.2)
    expected.backward()
    autograds = [p.grad.clone() for p in actor]
    for p in actor:
        p.grad.fill_(7.0)  # overwritten, not accumulated
    loss = lean.clip_loss_and_grad(lean.actor_pass(obs, actions), old_log_prob, advantages, 0.2)
    assert th.equal(loss, expected.detach())
    assert all(th.equal(p.grad, g) for p, g in zip(actor, autograds, strict=True))
    if old == "drifted":
        ratio = th.exp(lean.actor_pass(obs, actions).log_prob - old_log_prob)
        assert ((ratio < 0.8) | (ratio > 1.2)).any() and ((ratio > 0.8) & (ratio < 1.2)).any()


@pytest.mark.parametrize("experiment", ["ppo", "ppo-tuned"])
def test_lean_actor_critic_forward_is_sb3s_bit_for_bit(experiment):
    """Actions (the same multinomial draws), values and log-probabilities equal SB3's forward."""
    policy = build(experiment).policy
    observations = th.as_tensor(np.random.default_rng(1).normal(size=(64, 4)).astype(np.float32))
    for deterministic in (False, True):
        results = []
        for forward in (policy.forward, functools.partial(ActorCriticPolicy.forward, policy)):
            th.manual_seed(3)
            with th.no_grad():
                results.append(forward(observations, deterministic=deterministic))
        for ours, sb3s in zip(*results, strict=True):
            assert ours.shape == sb3s.shape and ours.dtype == sb3s.dtype and th.equal(ours, sb3s)
    assert isinstance(policy._lean, LeanActorCritic)
    assert len(set(results[0][0].tolist())) == 2  # both actions occur
    assert LeanActorCritic.of(build("cnn-ppo").policy) is None  # images: SB3's own path
