"""The paper CNN's trunk computed at the cells near a drawn pixel (custom_policies.speed.background): the
dense trunk's values and gradients to fp32 rounding, on real frames and on the cases at its edges."""

from __future__ import annotations

import numpy as np
import pytest
import torch as th
from gymnasium import spaces

from custom_policies.extractors import PaperCNN
from tests.conftest import build


def trunks(shape: tuple[int, int, int]) -> tuple[PaperCNN, PaperCNN]:
    """The dense trunk and the background one with the same weights, biases made non-zero (the
    paper's init zeroes them, which would hide a wrong background value)."""
    th.manual_seed(0)
    dense = PaperCNN(spaces.Box(0, 1, shape, np.uint8))
    with th.no_grad():
        for parameter in dense.parameters():
            parameter.add_(0.05 * th.randn_like(parameter))
    sparse = PaperCNN(spaces.Box(0, 1, shape, np.uint8), background=1.0)
    sparse.load_state_dict(dense.state_dict())
    return dense, sparse


def pygame_frames(count: int) -> th.Tensor:
    """Consecutive binarised 120 x 300 frames of pygame's renderer from random play (cnn-dqn's env)."""
    model = build("cnn-dqn", "algo.buffer_size=10")
    env, rows = model.env, []
    obs = env.reset()
    for _ in range(count):
        rows.append(obs[0])
        obs = env.step(np.array([env.action_space.sample()]))[0]
    env.close()
    return th.as_tensor(np.stack(rows)).float()


def assert_same_function(dense: PaperCNN, sparse: PaperCNN, frames: th.Tensor) -> None:
    """Equal features, and equal gradients of a random linear function of them, to fp32 rounding."""
    weights = th.randn(len(frames), dense.features_dim, generator=th.Generator().manual_seed(1))
    results = []
    for trunk in (dense, sparse):
        trunk.zero_grad()
        features = trunk(frames)
        (features * weights).sum().backward()
        results.append((features.detach(), [p.grad.clone() for p in trunk.parameters()]))
    (features, grads), (sparse_features, sparse_grads) = results
    assert features.shape == sparse_features.shape
    th.testing.assert_close(sparse_features, features, rtol=1e-5, atol=1e-5 * features.abs().max().item())
    for grad, sparse_grad in zip(grads, sparse_grads, strict=True):
        th.testing.assert_close(sparse_grad, grad, rtol=1e-4, atol=1e-4 * grad.abs().max().item())
        assert grad.abs().max() > 0


@pytest.mark.slow
def test_background_trunk_is_the_dense_trunk_on_pygame_frames():
    frames = pygame_frames(6)
    assert 0.95 < frames.mean() < 1.0  # mostly white, with the cart, pole and track drawn
    assert_same_function(*trunks((1, 120, 300)), frames)


@pytest.mark.parametrize("case", ["all background", "one drawn pixel", "no background", "stacked frames"])
def test_background_trunk_at_its_edges(case):
    """Frames with no drawn pixel (no dirty cell at all), one with a single one, random ones with
    hardly any background (every cell dirty), and 2 stacked frames drawn near the borders, odd-sized."""
    generator = th.Generator().manual_seed(2)
    if case == "all background":
        shape, frames = (1, 30, 75), th.ones(2, 1, 30, 75)
    elif case == "one drawn pixel":
        shape, frames = (1, 30, 75), th.ones(2, 1, 30, 75)
        frames[1, 0, 3, 5] = 0.0
    elif case == "no background":
        shape = (1, 30, 75)
        frames = (th.rand(3, *shape, generator=generator) < 0.5).float()
    else:
        shape = (2, 33, 41)
        frames = th.ones(3, *shape)
        frames[0, 1, :4, :] = 0.0
        frames[1, 0, :, -3:] = 0.0
        frames[2, :, 17, 20] = 0.3  # any value other than the background counts as drawn
    assert_same_function(*trunks(shape), frames)


@pytest.mark.slow
def test_cnn_dqn_learns_the_dense_trunks_weights_to_fp32_rounding():
    """cnn-dqn (its YAML sets the background) against the dense trunk: 40 gradient steps on the same
    batches give the same parameters to fp32 rounding and the same episodes."""
    params, scores = [], []
    for background in ("1.0", "null"):
        model = build(
            "cnn-dqn",
            "env.downsample=8",
            "policy.net_arch=[32]",
            "algo.learning_starts=60",
            "algo.buffer_size=200",
            "algo.precision=fp32",
            f"policy.extractor_kwargs.background={background}",
        )
        assert model.q_net.features_extractor.background == (1.0 if background == "1.0" else None)
        model.learn(100)
        params.append(th.cat([p.detach().reshape(-1) for p in model.q_net.parameters()]))
        scores.append([info["r"] for info in model.ep_info_buffer])
    th.testing.assert_close(params[0], params[1], rtol=1e-4, atol=1e-5)
    assert not th.equal(params[0], params[1])  # the two really computed differently
    assert scores[0] == scores[1] and len(scores[0]) > 1
