"""The pixel agent (pixel-ppo): its keypoint CNN, and its test on both renderers' frames."""

from __future__ import annotations

import json
import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")

import numpy as np
import pytest
import torch as th
from gymnasium import spaces

from custom_policies import KeypointCNN, SmallCNN
from harness.config.experiment import load_experiment
from harness.core.errors import HarnessError
from harness.envs.pixels import PixelObservation
from harness.reporting.report import report
from harness.training.evaluate import evaluate
from harness.training.train import train


def test_keypoints_are_the_soft_argmax_of_each_feature_map():
    """With a sharp temperature, each feature is the (x, y) in [-1, 1] of its map's peak."""
    space = spaces.Box(0, 1, (2, 30, 75), np.uint8)
    cnn = KeypointCNN(space, keypoints=3)
    _, _, rows, cols = cnn.cnn(th.zeros(1, *space.shape)).shape
    assert (rows, cols) == (14, 37) and cnn.features_dim == 6
    peaks = [(0, 0), (13, 36), (7, 18)]  # (row, col) of each map's single hot cell
    maps = th.zeros(1, 3, rows, cols)
    for k, (row, col) in enumerate(peaks):
        maps[0, k, row, col] = 1.0
    points = cnn.soft_argmax(maps * 50.0)[0]  # the soft-argmax alone, on maps we know
    expected = th.tensor([[-1.0, -1.0], [1.0, 1.0], [0.0, -1.0 + 2.0 * 7 / 13]])  # column 18 of 37 is x = 0
    assert th.allclose(points, expected, atol=1e-3), points
    assert th.equal(cnn.soft_argmax(maps.contiguous(memory_format=th.channels_last) * 50.0)[0], points)
    assert th.allclose(cnn.soft_argmax(maps * 0.0), th.zeros(1, 3, 2), atol=1e-6)  # flat: the centre


def _cartpole_stacks() -> th.Tensor:
    """Real pixel-ppo observations: 10 random-action steps of its 16 fast-renderer envs (so stacks
    with VecFrameStack's zero frames after each reset), and the cart still at each end of the track
    and at the centre, the pole at either limit, 4 times the same frame: (166, 4, 30, 75)."""
    from harness.envs.fast_render import Geometry, renderer
    from harness.envs.make import make_vec_env

    venv = make_vec_env(load_experiment("pixel-ppo"), 0)
    venv.reset()
    rng = np.random.default_rng(0)
    stacks = [venv.step(rng.integers(0, 2, size=16))[0] for _ in range(10)]
    venv.close()
    states = np.array([[x, 0.0, theta, 0.0] for x in (-2.39, 0.0, 2.39) for theta in (-0.2, 0.2)])
    frames = renderer(8, 160, Geometry())(states)
    stacks.append(np.repeat(frames, 4, axis=1))
    return th.tensor(np.concatenate(stacks), dtype=th.float64)


def _assert_forward_is_the_textbook_formula(kwargs: dict, frames: th.Tensor) -> None:
    """In float64 forward's features and every parameter's gradient agree with textbook_forward's to
    1e-9, and in fp32 forward is within 10x of the textbook side's own distance from float64, or 1e-5
    of the largest value: gradients sum a batch's worth of terms in another order (on 166 real stacks
    the dense forward's fp32 gradient of conv 2's bias, which is 0, came out 17x the textbook's)."""
    space = spaces.Box(0, 1, tuple(frames.shape[1:]), np.uint8)
    weights = th.randn(
        len(frames), KeypointCNN(space, **kwargs).features_dim, generator=th.Generator().manual_seed(2)
    )
    sides = {}
    for dtype in (th.float32, th.float64):
        th.manual_seed(0)
        cnn = KeypointCNN(space, **kwargs)
        with th.no_grad():
            cnn.log_temperature.copy_(th.linspace(1.0, 3.0, len(cnn.log_temperature)))
        cnn.to(dtype)
        for name, forward in (("ours", cnn.forward), ("textbook", cnn.textbook_forward)):
            cnn.zero_grad()
            features = forward(frames.to(dtype))
            (features * weights.to(dtype)).sum().backward()
            sides[name, dtype] = [features.detach(), *(p.grad.clone() for p in cnn.parameters())]
    truths = sides["textbook", th.float64]
    largest_gradient = max(float(g.abs().max()) for g in truths[1:])
    for index, truth in enumerate(truths):
        # conv 2's bias gets no gradient (the softmax ignores a constant added to a map): gradients
        # are measured against the largest one
        scale = float(truth.abs().max()) if index == 0 else largest_gradient
        ours, ours32, theirs32 = (
            sides[key][index]
            for key in [("ours", th.float64), ("ours", th.float32), ("textbook", th.float32)]
        )
        assert float((ours - truth).abs().max()) <= 1e-9 * scale
        rounding = float((theirs32.double() - truth).abs().max())
        assert float((ours32.double() - truth).abs().max()) <= 10 * rounding + 1e-5 * scale


@pytest.mark.parametrize(
    "kwargs",
    [
        {},
        {"window": False},
        {"stride": 4},
        {"map_stride": 2},
        {"per_frame": True, "keypoints": 4},
        {"crop_rows": (2, 21)},
    ],
)
def test_keypoint_forward_equals_the_textbook_formula_in_values_and_gradients(kwargs):
    """forward (temperature folded into conv 2's weights, channels_last frames, and by default the
    live window) computes the same function as textbook_forward (the maps scaled, default layout), on
    frames with pixels everywhere (a window as big as the map): 80 frames, so the window applies."""
    frames = (th.rand(80, 4, 30, 75, generator=th.Generator().manual_seed(1)) > 0.1).double()
    _assert_forward_is_the_textbook_formula(kwargs, frames)


def test_the_live_window_is_the_textbook_formula_on_cartpole_stacks():
    """On real stacks (zero frames after resets, the cart at either end of the track) the windowed
    forward is the textbook formula too (with conv 1 at stride 2, and at stride 4 with 4x4 patches),
    and so is the dense forward (``window=False``)."""
    frames = _cartpole_stacks()
    for kwargs in ({}, {"window": False}, {"stride": 4}):
        _assert_forward_is_the_textbook_formula(kwargs, frames)


def test_the_live_window_holds_every_cell_a_drawn_pixel_reaches_and_is_a_fraction_of_the_map():
    """Every map cell whose logits differ from those of its stack's constant frame (each frame
    filled with its top-left pixel) lies in live_window's window, and on real stacks that window is
    under a quarter of the 14 x 37 map. The window is on by default, and off for the trunks it does
    not cover."""
    from custom_policies.speed.keypoint_window import live_window

    frames = _cartpole_stacks().float()
    space = spaces.Box(0, 1, (4, 30, 75), np.uint8)
    th.manual_seed(0)
    cnn = KeypointCNN(space)
    with th.no_grad():
        maps = cnn._scaled_maps(frames)
        constant = cnn._scaled_maps(frames[:, :, :1, :1].expand_as(frames))
    window = live_window(frames, 3, 2, 14, 37)
    changed = (maps != constant).any(1)  # (B, 14, 37)
    in_rows = (th.arange(14) >= window.top) & (th.arange(14) < window.bottom)
    in_cols = (th.arange(37)[None] >= window.left[:, None]) & (
        th.arange(37)[None] < window.left[:, None] + window.span
    )
    assert changed.flatten(1).any(1).all()
    assert not (changed & ~(in_rows[None, :, None] & in_cols[:, None, :])).any()
    cells = (window.bottom - window.top) * window.span
    assert cells <= 0.25 * 14 * 37, (window.top, window.bottom, window.span)
    assert (frames[:, :3] == 0).all(3).all(2).any()  # some stacks hold VecFrameStack's zero frames
    assert cnn.window and not KeypointCNN(space, window=False).window
    assert not KeypointCNN(space, map_stride=2).window and cnn.window_min_batch == 64


def test_keypoint_maps_of_stride_2_are_a_quarter_the_size_and_keep_positions_between_cells():
    """map_stride 2: 7 x 19 maps on 30 x 75 frames, a grid to match, and the soft-argmax of two hot
    neighbouring cells is the point halfway between them."""
    space = spaces.Box(0, 1, (4, 30, 75), np.uint8)
    cnn = KeypointCNN(space, keypoints=2, map_stride=2)
    _, _, rows, cols = cnn.cnn(th.zeros(1, *space.shape)).shape
    assert (rows, cols) == (7, 19) and cnn.grid.shape == (7 * 19, 2) and cnn.features_dim == 4
    maps = th.zeros(1, 2, rows, cols)
    maps[0, 0, 3, 9] = 1.0  # the centre cell
    maps[0, 1, 6, 0] = maps[0, 1, 6, 1] = 1.0  # two cells of the bottom row
    points = cnn.soft_argmax(maps * 50.0)[0]
    assert th.allclose(points, th.tensor([[0.0, 0.0], [-1.0 + 1.0 / 18, 1.0]]), atol=1e-3), points


def test_rows_outside_2_to_19_are_never_drawn_and_a_cropped_trunk_ignores_them():
    """On 30 x 75 frames (downsample 8) of 20,000 states across the non-terminal box and past it, only
    rows 2-19 ever hold a drawn pixel (the fast renderer's frames are pygame's, tests/test_fast_render.py).
    KeypointCNN(crop_rows=(2, 21)) reads rows 2-20 only: 9 x 37 maps, features unchanged by anything
    in the other rows; a crop of under 3 rows is refused."""
    from harness.envs.fast_render import Geometry, renderer

    rng = np.random.default_rng(0)
    states = rng.uniform([-2.5, -3.0, -0.25, -3.0], [2.5, 3.0, 0.25, 3.0], size=(20_000, 4))
    drawn = renderer(8, 160, Geometry())(states)[:, 0] == 0
    assert list(np.flatnonzero(drawn.any(axis=(0, 2)))) == list(range(2, 20))
    space = spaces.Box(0, 1, (4, 30, 75), np.uint8)
    th.manual_seed(0)
    cnn = KeypointCNN(space, crop_rows=(2, 21))
    _, _, rows, cols = cnn.cnn(th.zeros(1, 4, 19, 75)).shape
    assert (rows, cols) == (9, 37) and cnn.grid.shape == (9 * 37, 2)
    frames = (th.rand(3, 4, 30, 75, generator=th.Generator().manual_seed(0)) > 0.1).float()
    changed = frames.clone()
    changed[:, :, :2], changed[:, :, 21:] = 0.0, 0.0
    with th.no_grad():
        assert th.equal(cnn(frames), cnn(changed)) and th.equal(
            cnn.textbook_forward(frames), cnn.textbook_forward(changed)
        )
        changed[:, :, 20] = 0.0
        assert not th.equal(cnn(frames), cnn(changed))
    with pytest.raises(ValueError, match="keeps 2 of 30 rows"):
        KeypointCNN(space, crop_rows=(28, 40))


def test_only_the_paper_cnn_keeps_freed_heap_blocks():
    """keep_freed_memory serves the paper CNN's batches of hundreds of MB; pixel-ppo's small trunk
    took 1.24x as long an update with it (bench_heap), and state rows have no frames."""
    from harness.training.train import heap_batches

    assert heap_batches(load_experiment("cnn-dqn"))
    assert not heap_batches(load_experiment("pixel-ppo")) and not heap_batches(load_experiment("ppo"))


@pytest.mark.parametrize("extractor", [KeypointCNN, SmallCNN])
def test_pixel_extractors_learn_through_every_parameter(extractor):
    space = spaces.Box(0, 1, (4, 30, 75), np.uint8)
    th.manual_seed(0)
    cnn = extractor(space)
    frames = (th.rand(5, 4, 30, 75) > 0.9).float()
    out = cnn(frames)
    assert out.shape == (5, cnn.features_dim) and th.isfinite(out).all()
    assert not th.allclose(out[0], out[1])  # different frames, different features
    out.square().sum().backward()
    assert all(p.grad is not None and p.grad.abs().sum() > 0 for p in cnn.parameters())


def test_pixel_agent_tests_the_same_on_the_pygame_renderers_frames(tmp_path, monkeypatch):
    """A pixel-ppo run trains on the fast renderer; --renderer pygame replays its test on pygame's
    frames (PixelObservation draws every one of them) into test-pygame.json and leaves test.json
    alone. The frames are equal, so the scores are; the report shows both files' means per seed."""
    config = load_experiment("pixel-ppo", ["budget.timesteps=256", "test.episodes=4", "algo.n_steps=16"])
    assert config.env.renderer == "fast"
    run_dir = train(config, 0, tmp_path / "runs" / "pixel-ppo" / "seed-0", progress_bar=False)
    own = evaluate(run_dir)
    before = (run_dir / "test.json").read_bytes()
    drawn = []
    observation = PixelObservation.observation
    monkeypatch.setattr(
        PixelObservation, "observation", lambda self, o: drawn.append(1) or observation(self, o)
    )
    pygame = evaluate(run_dir, renderer="pygame")
    monkeypatch.undo()
    assert len(drawn) >= sum(own["scores"])  # a pygame frame for every step of every episode
    assert (run_dir / "test.json").read_bytes() == before
    written = json.loads((run_dir / "test-pygame.json").read_text())
    assert written["renderer"] == "pygame" and own["renderer"] == "fast"
    assert written["scores"] == pygame["scores"] == own["scores"] and len(set(own["scores"])) > 1
    assert evaluate(run_dir, renderer="fast")["scores"] == own["scores"]  # its own: test.json again
    assert not (run_dir / "test-fast.json").exists()
    with pytest.raises(HarnessError, match="--video films the run's own test"):
        evaluate(run_dir, video=True, renderer="pygame")
    assert not (run_dir / "videos").exists()
    (run_dir / "test-pygame.json").write_text(json.dumps({**written, "mean": 123.45, "std": 6.78}))
    report(tmp_path / "runs", tmp_path / "results", warn=False)
    results = (tmp_path / "results" / "RESULTS.md").read_text()
    assert "## Pixel runs on both renderers" in results
    assert f"| pixel-ppo | 0 | {own['mean']:.1f} ± {own['std']:.1f} | 123.5 ± 6.8 |" in results
    train(config, 0, run_dir, force=True, progress_bar=False)  # a retrain clears the old model's tests
    assert not (run_dir / "test-pygame.json").exists() and not (run_dir / "test.json").exists()
