"""Pixel observations, the paper's CNN, its precision setting and the fast RMSprop, on real frames."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch as th
import torch.nn.functional as F

from custom_policies.speed.precision import resolve_precision
from custom_policies.speed.rmsprop import ChunkedRMSprop
from harness.config.experiment import load_experiment
from harness.core.errors import HarnessError
from harness.envs.make import make_env, make_vec_env
from harness.envs.pixels import PixelObservation
from harness.runfolder.status import read_status
from harness.training.train import train
from tests.conftest import build

# (x, x_dot, theta, theta_dot): centred, pole near +-12 degrees, cart near +-2.4, and both at once.
STATES = [
    (0.0, 0.0, 0.0, 0.0),
    (0.0, 0.0, 0.205, 0.0),
    (0.0, 0.0, -0.205, 0.0),
    (2.35, 0.0, 0.0, 0.0),
    (-2.35, 0.0, 0.0, 0.0),
    (2.39, 0.5, -0.2, 1.0),
    (-2.39, -0.5, 0.2, -1.0),
]


def reference(frame: np.ndarray) -> np.ndarray:
    """SPEC.md's four steps, written plainly: crop, every 2nd pixel, all channels white -> 1."""
    return np.all(frame[160:][::2, ::2] == 255, axis=-1).astype(np.uint8)[np.newaxis]


@pytest.fixture
def pixel_env():
    env = PixelObservation(gym.make("CartPole-v1", render_mode="rgb_array"))
    env.reset(seed=0)
    yield env
    env.close()


@pytest.mark.parametrize("state", STATES)
def test_observation_equals_the_numpy_reference_from_render(pixel_env, state):
    pixel_env.unwrapped.state = np.array(state)
    obs = pixel_env.observation(None)
    frame = pixel_env.render()
    assert obs.shape == (1, 120, 300) and obs.dtype == np.uint8
    assert set(np.unique(obs)) == {0, 1}  # background white, cart and pole black
    np.testing.assert_array_equal(obs, reference(frame))
    assert pixel_env.observation_space.contains(obs)


def test_dropped_rows_are_white_for_every_non_terminal_state(pixel_env):
    for x in np.linspace(-2.4, 2.4, 9):
        for theta in np.linspace(-0.2094, 0.2094, 9):  # |theta| < 12 degrees
            pixel_env.unwrapped.state = np.array([x, 0.0, theta, 0.0])
            assert (pixel_env.render()[:160] == 255).all(), (x, theta)


def test_pixel_env_keeps_dynamics_termination_and_shaping():
    config = load_experiment("cnn-dqn")
    pixels, state = make_env(config), make_env(load_experiment("dqn-initial"))
    pixels.reset(seed=5)
    state.reset(seed=5)
    done = False
    while not done:
        _, pixel_reward, terminated, truncated, _ = pixels.step(1)
        _, state_reward, state_terminated, state_truncated, _ = state.step(1)
        np.testing.assert_array_equal(pixels.unwrapped.state, state.unwrapped.state)
        assert (pixel_reward, terminated, truncated) == (state_reward, state_terminated, state_truncated)
        done = terminated or truncated
    assert terminated and pixel_reward == -100


def test_frame_stack_is_oldest_to_newest():
    stacked = make_vec_env(load_experiment("cnn-dqn", ["env.frame_stack=3"]), seed=1)
    single = make_vec_env(load_experiment("cnn-dqn"), seed=1)
    frames = [single.reset()[0, 0]]
    obs = stacked.reset()
    assert obs.shape == (1, 3, 120, 300) and stacked.observation_space.dtype == np.uint8
    np.testing.assert_array_equal(obs[0, 2], frames[0])
    assert not obs[0, :2].any()  # SB3 fills the stack with zeros at reset
    for action in (0, 0, 1):
        frames.append(single.step(np.array([action]))[0][0, 0])
        obs = stacked.step(np.array([action]))[0]
    np.testing.assert_array_equal(obs[0], np.stack(frames[-3:]))
    assert not np.array_equal(frames[-1], frames[-2])  # the cart moved: the order is visible


@pytest.fixture(scope="module")
def paper_cnn():
    model = build("cnn-dqn", "algo.precision=fp32")
    yield model
    model.env.close()


def frames_batch(model, size: int = 8) -> tuple[th.Tensor, th.Tensor]:
    """Real consecutive frames from a few random steps: observations and next observations."""
    env = model.env
    obs, rows = env.reset(), []
    for _ in range(size + 1):
        rows.append(obs[0])
        obs = env.step(np.array([env.action_space.sample()]))[0]
    batch = th.as_tensor(np.stack(rows)).float()
    return batch[:-1], batch[1:]


@pytest.mark.slow
def test_paper_cnn_has_the_papers_parameter_count_and_output(paper_cnn):
    assert sum(p.numel() for p in paper_cnn.q_net.parameters()) == 134_063_554
    assert paper_cnn.q_net.features_extractor.features_dim == 261_632
    obs, _ = frames_batch(paper_cnn, 4)
    with th.no_grad():
        assert paper_cnn.q_net(obs).shape == (4, 2)


def test_bf16_agrees_with_fp32_on_one_batch(paper_cnn):
    """Q-values within 2% (relative to their scale) and the TD loss within 5%, on the same weights."""
    obs, next_obs = frames_batch(paper_cnn)
    rewards = th.ones(len(obs), 1)
    actions = th.tensor([[0], [1]] * (len(obs) // 2))
    results = {}
    for dtype in (None, th.bfloat16):
        paper_cnn.q_net.features_dtype = dtype
        with th.no_grad():
            q_values, next_values = paper_cnn._q_values_and_targets(obs, next_obs)
        loss = F.mse_loss(q_values.gather(1, actions), rewards + 0.95 * next_values.reshape(-1, 1))
        results[dtype] = (q_values, loss)
    paper_cnn.q_net.features_dtype = None
    (q32, loss32), (q16, loss16) = results[None], results[th.bfloat16]
    assert q16.dtype == th.float32  # the dense layers and the loss stay fp32
    scale = q32.abs().max()
    assert (q16 - q32).abs().max() <= 0.02 * scale
    assert abs(loss16 - loss32) <= 0.05 * loss32
    assert not th.equal(q16, q32)  # bf16 really ran


def test_precision_setting_resolves_per_device():
    cpu = th.device("cpu")
    assert resolve_precision("fp32", cpu) is None
    assert resolve_precision("bf16", cpu) is th.bfloat16
    # auto means bf16 exactly where the CPU has AMX tiles or AVX512-BF16: read from the kernel, not torch
    flags = set(Path("/proc/cpuinfo").read_text().split()) if Path("/proc/cpuinfo").is_file() else set()
    if flags:
        expected = th.bfloat16 if flags & {"amx_tile", "avx512_bf16"} else None
        assert resolve_precision("auto", cpu) is expected
    with pytest.raises(ValueError, match="precision must be one of"):
        resolve_precision("fp16", cpu)


@pytest.mark.parametrize("threads", [1, 2])
def test_chunked_rmsprop_is_torchs_rmsprop_bit_for_bit(threads):
    before = th.get_num_threads()
    th.set_num_threads(threads)
    try:
        _check_chunked_rmsprop()
    finally:
        th.set_num_threads(before)


def _check_chunked_rmsprop():
    th.manual_seed(0)
    shapes = [(100, 250), (7,), (16, 3, 3, 3)]
    ours = [th.nn.Parameter(th.randn(*s)) for s in shapes]
    ours[2].data = ours[2].data.contiguous(memory_format=th.channels_last)  # a non-contiguous weight
    torchs = [th.nn.Parameter(p.detach().clone()) for p in ours]
    kwargs = {"lr": 2.5e-4, "alpha": 0.95, "eps": 0.01}
    chunked, reference_opt = ChunkedRMSprop(ours, **kwargs), th.optim.RMSprop(torchs, **kwargs)
    chunked.chunk_elements = 1000  # the 25,000-element tensor is updated in 25 chunks
    for _ in range(5):
        grads = [th.randn(*s) for s in shapes]
        for params, opt in ((ours, chunked), (torchs, reference_opt)):
            for p, g in zip(params, grads, strict=True):
                p.grad = g.clone()
            opt.step()
    for a, b in zip(ours, torchs, strict=True):
        assert th.equal(a, b)
    reference_opt.load_state_dict(chunked.state_dict())  # the state is torch's, so model.zip loads anywhere


def test_pixel_config_is_validated():
    with pytest.raises(HarnessError, match="env.observation must be one of"):
        load_experiment("cnn-dqn", ["env.observation=rgb"])
    with pytest.raises(HarnessError, match="env.downsample must be"):
        load_experiment("cnn-dqn", ["env.downsample=0"])
    with pytest.raises(HarnessError, match="policy.extractor must be"):
        load_experiment("cnn-dqn", ["policy.extractor=resnet"])
    with pytest.raises(HarnessError, match="test.batch must be a positive integer"):
        load_experiment("cnn-dqn", ["test.batch=0"])


@pytest.mark.slow
def test_cnn_dqn_trains_and_writes_the_full_run_folder(tmp_path):
    """A few hundred env steps of the faithful cnn-dqn with a handful of gradient steps, then the test.

    test.batch plays the test episodes side by side (one forward a step over their frames, each env
    reset with its own seed, a finished episode's place taken by the next): the scores are those of
    the one-at-a-time test, in seed order, and the first seed's episode is filmed."""
    import dataclasses

    from harness.envs.episodes import held_out_seeds, run_episodes
    from harness.training.evaluate import evaluate
    from harness.training.safe_load import load_model

    overrides = ["budget.episodes=11", "algo.learning_starts=220", "test.episodes=3", "test.batch=2"]
    config = load_experiment("cnn-dqn", overrides)  # seed 0: 229 steps
    run_dir = train(config, 0, tmp_path / "run", progress_bar=False)
    result = evaluate(run_dir, video=True)
    alone = run_episodes(
        load_model(config, run_dir / "model.zip"),
        dataclasses.replace(config, test_batch=1),
        held_out_seeds(3),
    )
    assert result["scores"] == alone and len(set(alone)) > 1, alone
    assert "batch: 2" in (run_dir / "config.yaml").read_text()  # the value that took effect
    assert read_status(run_dir) == "done"
    names = {p.name for p in run_dir.iterdir()}
    assert {"config.yaml", "episodes.csv", "model.zip", "test.json", "status", "videos"} <= names
    assert any(name.startswith("events.out.tfevents") for name in names)
    assert list((run_dir / "videos").glob("*.mp4"))
    test = json.loads((run_dir / "test.json").read_text())
    assert test["episodes"] == 3 and len(test["scores"]) == 3 and test["mean"] == result["mean"]
    rows = (run_dir / "episodes.csv").read_text().splitlines()
    assert rows[-1].split(",")[4] and not rows[-2].split(",")[4]  # the last episode's gradient steps


def test_paper_cnn_pools_before_relu_with_identical_outputs_and_gradients():
    from gymnasium import spaces

    from custom_policies import PaperCNN

    th.manual_seed(0)
    cnn = PaperCNN(spaces.Box(0, 1, (1, 24, 40), np.uint8))
    conv1, conv2 = cnn.cnn[0], cnn.cnn[3]
    as_written = th.nn.Sequential(  # the paper's order: conv, ReLU, max-pool
        conv1, th.nn.ReLU(), th.nn.MaxPool2d(2), conv2, th.nn.ReLU(), th.nn.MaxPool2d(2), th.nn.Flatten()
    )
    frames = (th.rand(3, 1, 24, 40) > 0.5).float()
    grads = []
    for net in (cnn, as_written):
        conv1.zero_grad(), conv2.zero_grad()
        out = net(frames)
        (out * th.arange(out.shape[1])).sum().backward()
        grads.append((out.detach(), conv1.weight.grad.clone(), conv2.weight.grad.clone()))
    for ours, paper in zip(*grads, strict=True):
        assert th.equal(ours, paper)


def test_keypoint_cnn_per_frame_gives_each_frame_its_own_keypoints():
    """per_frame: one CNN over each stacked frame alone, 2 * keypoints features per frame; changing
    the newest frame changes only the newest frame's features."""
    from gymnasium import spaces

    from custom_policies.extractors import KeypointCNN

    space = spaces.Box(0, 1, (4, 30, 75), np.float32)
    mixed = KeypointCNN(space, keypoints=8, channels=8)
    split = KeypointCNN(space, keypoints=8, channels=8, per_frame=True)
    assert mixed.features_dim == 16 and split.features_dim == 64
    frames = (th.rand(3, 4, 30, 75, generator=th.Generator().manual_seed(0)) > 0.9).float()
    changed = frames.clone()
    changed[:, 3] = 1 - changed[:, 3]
    with th.no_grad():
        before, after = split(frames), split(changed)
    assert before.shape == (3, 64)
    assert th.equal(before[:, :48], after[:, :48]) and not th.equal(before[:, 48:], after[:, 48:])
    assert before.abs().max() <= 1  # expected positions in [-1, 1]


def test_keypoint_cnn_in_bf16_keeps_sb3s_initial_weights_and_the_features_close():
    """precision bf16: SB3's orthogonal init draws the same weights (the layout is untouched), the
    features stay within bf16's rounding of fp32's, and a bad value is refused by name."""
    from gymnasium import spaces

    from custom_policies.extractors import KeypointCNN

    space = spaces.Box(0, 1, (4, 30, 75), np.float32)
    models = {}
    for precision in ("fp32", "bf16"):
        models[precision] = build(
            "pixel-ppo", "env.n_envs=2", f"policy.extractor_kwargs={{precision: {precision}}}"
        )
    fp32, bf16 = (models[p].policy.state_dict() for p in ("fp32", "bf16"))
    assert fp32.keys() == bf16.keys() and all(th.equal(fp32[k], bf16[k]) for k in fp32)
    frames = (th.rand(8, *space.shape, generator=th.Generator().manual_seed(0)) > 0.9).float()
    trunks = {p: models[p].policy.features_extractor for p in models}
    assert trunks["bf16"].bf16 and not trunks["fp32"].bf16
    with th.no_grad():
        exact, rounded = trunks["fp32"](frames), trunks["bf16"](frames)
    assert rounded.dtype == th.float32 and 0 < float((exact - rounded).abs().max()) < 0.05
    with pytest.raises(ValueError, match="precision must be fp32 or bf16"):
        KeypointCNN(space, precision="fp16")
