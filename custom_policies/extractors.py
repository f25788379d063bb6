"""Features extractors for pixel observations: the paper's CNN (SB3's NatureCNN serves the others)."""

from __future__ import annotations

import torch as th
from gymnasium import spaces
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

from custom_policies.speed.background import background_trunk
from custom_policies.speed.keypoint_window import windowed_soft_argmax


def output_shape(module: nn.Module, input_shape: tuple[int, ...]) -> tuple[int, ...]:
    """The shape of ``module``'s output for one input of ``input_shape`` (no batch axis)."""
    with th.no_grad():
        return tuple(module(th.zeros(1, *input_shape)).shape[1:])


class PaperCNN(BaseFeaturesExtractor):
    """The paper's convolutional trunk: conv 64 3x3, maxpool 2, conv 128 3x3, maxpool 2, flatten.

    On a 1x120x300 frame that flattens to 128 x 28 x 73 = 261,632 features; the Q-network's
    ``net_arch`` [512, 64] and its 2 outputs complete the paper's 134,063,554-parameter network.
    Each ReLU runs after its max-pool rather than before: max and ReLU commute (both are monotone),
    so outputs and gradients are the same, and the ReLU touches a quarter of the activations.

    :param observation_space: channel-first ``(C, H, W)`` frames.
    :param background: speed only: the value of every empty pixel (1.0 for the binarised frames,
        white -> 1). Set, the trunk is computed at the cells near a drawn pixel only, with the
        background's value elsewhere (:func:`custom_policies.speed.background.background_trunk`): the same
        function of the weights, values and gradients equal to fp32 rounding, at about 5% of the cells on
        CartPole's frames. None: the dense ``nn.Sequential``.
    """

    mode_free = True  # its forward never reads self.training (custom_policies.speed.lean)
    # Its batches' activations are hundreds of MB: glibc's freed heap blocks serve them faster than
    # fresh mmaps (custom_policies.speed.memory.keep_freed_memory; harness.train asks this attribute).
    heap_batches = True

    def __init__(self, observation_space: spaces.Box, background: float | None = None) -> None:
        channels = observation_space.shape[0]
        cnn = nn.Sequential(
            nn.Conv2d(channels, 64, kernel_size=3, stride=1),
            nn.MaxPool2d(2, 2),
            nn.ReLU(),
            nn.Conv2d(64, 128, kernel_size=3, stride=1),
            nn.MaxPool2d(2, 2),
            nn.ReLU(),
            nn.Flatten(),
        )
        (features_dim,) = output_shape(cnn, observation_space.shape)
        super().__init__(observation_space, features_dim)
        self.cnn = cnn
        self.background = background

    def forward(self, observations: th.Tensor) -> th.Tensor:
        if self.background is not None:
            conv1, conv2 = self.cnn[0], self.cnn[3]
            return background_trunk(observations, conv1, conv2, self.background)  # type: ignore[arg-type]
        return self.cnn(observations)


class SmallCNN(BaseFeaturesExtractor):
    """A plain strided CNN sized for a 2-core CPU and small binarised CartPole frames.

    conv 16 3x3 stride 2, conv 32 3x3 stride 2, flatten, dense ``features_dim``, each followed by a
    ReLU. On 4 stacked 30x75 frames (``env.downsample: 8``) it has ~0.9M parameters and ~1.7M
    multiply-adds a frame stack, about a seventh of NatureCNN's on 60x150 frames.

    :param observation_space: channel-first ``(C, H, W)`` frames (stacked frames on the channel axis).
    :param features_dim: width of the dense layer, the features the policy heads read.
    """

    mode_free = True  # its forward never reads self.training (custom_policies.speed.lean)

    def __init__(self, observation_space: spaces.Box, features_dim: int = 256) -> None:
        channels = observation_space.shape[0]
        cnn = nn.Sequential(
            nn.Conv2d(channels, 16, kernel_size=3, stride=2),
            nn.ReLU(),
            nn.Conv2d(16, 32, kernel_size=3, stride=2),
            nn.ReLU(),
            nn.Flatten(),
        )
        (flat,) = output_shape(cnn, observation_space.shape)
        super().__init__(observation_space, features_dim)
        self.cnn = cnn
        self.linear = nn.Sequential(nn.Linear(flat, features_dim), nn.ReLU())

    def forward(self, observations: th.Tensor) -> th.Tensor:
        return self.linear(self.cnn(observations))


class KeypointCNN(BaseFeaturesExtractor):
    """A small CNN over the stacked frames, then a spatial soft-argmax: where each feature map peaks.

    Each feature is the expected (x, y) position in [-1, 1] under a softmax over one feature map
    (the "spatial softmax" of Levine et al. 2016's visuomotor policies and of robomimic's image
    encoders). CartPole's state is positions (the cart's, the pole's) and their rates of change: a
    map that finds the cart in the newest frame gives its position as a feature, and a rate is the
    difference of two such features, which the policy's first linear layer can form.

    conv 16 over the stacked frames (3x3 stride 2, or ``stride`` x ``stride`` patches for a stride
    above 3), ReLU, conv ``keypoints`` 3x3 padded, then the soft-argmax with a learned temperature
    per map: ``softmax(maps * exp(log_temperature)) @ grid`` (:meth:`textbook_forward`).

    :param observation_space: channel-first ``(C, H, W)`` binarised frames, C stacked frames.
    :param keypoints: feature maps, each giving one (x, y) keypoint: ``2 * keypoints`` features.
    :param stride: the first convolution's stride; 4 on 60x150 frames gives the maps of stride 2
        on 30x75 frames, from every pixel of the finer frame.
    :param per_frame: run the CNN on each stacked frame alone (one shared CNN, the frames as a
        batch) and give each frame's keypoints: ``2 * keypoints * C`` features. A keypoint then
        marks one frame's cart or pole, so a velocity is exactly the difference of two features.
        False mixes the frames in the first convolution.
    :param channels: the first convolution's feature maps.
    :param map_stride: the second convolution's stride. 2 gives keypoint maps a quarter the size
        (7 x 19 on 30 x 75 frames): pixel-ppo's update took 0.40 of stride 1's (bench/bench_heap.py),
        and the soft-argmax still gives positions between cells; it learned less a step.
    :param precision: ``fp32``, or ``bf16``: the two convolutions run under bf16 autocast (the
        CPU's AMX units), the soft-argmax in fp32. In pixel-ppo's training it saved little wall
        time.
    :param crop_rows: ``(start, stop)``: the rows of the frames the CNN reads, or None for all. On
        CartPole's 30 x 75 frames (downsample 8) only rows 2-19 are ever drawn (the pole's tip stays
        below row 2, the cart's bottom edge is row 19; tests/test_pixel_agent.py), so ``(2, 21)`` loses
        nothing and the first convolution's 3x3/2 windows then fall where they fell on rows 2-20 of
        the whole frame: 9 x 37 maps instead of 14 x 37, 0.64 of the cells.
    :param textbook: compute the features as the formula reads (:meth:`textbook_forward`): the maps
        scaled by the temperature, in torch's default layout, fp32. False (the default) gives the
        same function faster, values and gradients equal to fp32 rounding (tested): the scale is
        applied to the second convolution's weights and bias (32 x 16 x 9 numbers) instead of its
        output (a million numbers in a batch of 256), which saves a pass over the maps forward and
        two backward; and the convolutions run on frames in torch's channels_last layout, where
        oneDNN's kernels need no reorder, the soft-argmax reading the maps in that layout. The
        weights keep their layout, so SB3's initialisation draws the same values. bench_keypoints
        times both.
    :param window: speed only: compute the maps only where the frames have something drawn, every
        other cell as a constant frame's (:func:`custom_policies.speed.keypoint_window.windowed_soft_argmax`):
        the same function, values and gradients equal to fp32 rounding (tested). It applies to the
        default trunk (frames mixed, map_stride 1, all rows, fp32); the others run dense.
    """

    mode_free = True  # its forward never reads self.training (custom_policies.speed.lean)
    # smaller batches (a rollout's 16 frames) run dense: the window's bookkeeping is a fixed cost a
    # call, and the function is the same either way
    window_min_batch = 64

    def __init__(
        self,
        observation_space: spaces.Box,
        keypoints: int = 32,
        stride: int = 2,
        per_frame: bool = False,
        channels: int = 16,
        precision: str = "fp32",
        map_stride: int = 1,
        textbook: bool = False,
        crop_rows: tuple[int, int] | None = None,
        window: bool = True,
    ) -> None:
        if precision not in ("fp32", "bf16"):
            raise ValueError(f"KeypointCNN precision must be fp32 or bf16, got {precision!r}")
        frames, rows, cols = observation_space.shape
        self.rows = slice(None) if crop_rows is None else slice(*crop_rows)
        rows = len(range(rows)[self.rows])
        if rows < 3:
            raise ValueError(
                f"KeypointCNN crop_rows {crop_rows} keeps {rows} of {observation_space.shape[1]} rows"
            )
        super().__init__(observation_space, keypoints * 2 * (frames if per_frame else 1))
        self.per_frame = per_frame
        self.bf16 = precision == "bf16"
        self.textbook = textbook
        self.window = window and not per_frame and map_stride == 1 and crop_rows is None and not self.bf16
        self.cnn = nn.Sequential(
            nn.Conv2d(1 if per_frame else frames, channels, kernel_size=max(3, stride), stride=stride),
            nn.ReLU(),
            nn.Conv2d(channels, keypoints, kernel_size=3, padding=1, stride=map_stride),
        )
        _, rows, cols = output_shape(self.cnn, (1 if per_frame else frames, rows, cols))
        self.map_cols = cols  # the grid's first map_cols cells are its top row (the window's xs)
        self.log_temperature = nn.Parameter(th.zeros(keypoints))
        xs, ys = th.linspace(-1.0, 1.0, cols), th.linspace(-1.0, 1.0, rows)
        grid = th.stack((xs.repeat(rows), ys.repeat_interleave(cols)), 1)
        self.grid: th.Tensor
        self.register_buffer("grid", grid, persistent=False)  # (rows * cols, 2): each cell's (x, y)

    def forward(self, observations: th.Tensor) -> th.Tensor:
        if self.textbook:
            return self.textbook_forward(observations)
        batch = observations.shape[0]
        if self.window and batch >= self.window_min_batch:
            return self._windowed(observations).reshape(batch, -1)
        observations = self._cnn_input(observations).contiguous(memory_format=th.channels_last)
        with th.autocast(observations.device.type, dtype=th.bfloat16, enabled=self.bf16):
            logits = self._scaled_maps(observations)
        return self.soft_argmax(logits.to(self.grid.dtype)).reshape(batch, -1)  # bf16 maps: to fp32

    def _cnn_input(self, observations: th.Tensor) -> th.Tensor:
        """The rows the CNN reads (``crop_rows``); with ``per_frame``, (B, C, H, W) -> (B * C, 1, H, W):
        each frame through the same CNN."""
        observations = observations[:, :, self.rows]
        if self.per_frame:
            observations = observations.reshape(-1, 1, *observations.shape[2:])
        return observations

    def _scaled_conv2(self) -> tuple[th.Tensor, th.Tensor | None]:
        """Conv 2's weight and bias times ``exp(log_temperature)`` per map: the temperature folded in."""
        conv2 = self.cnn[2]
        assert isinstance(conv2, nn.Conv2d)
        scale = self.log_temperature.exp()
        return conv2.weight * scale[:, None, None, None], None if conv2.bias is None else conv2.bias * scale

    def _scaled_maps(self, observations: th.Tensor) -> th.Tensor:
        """``cnn(observations) * exp(log_temperature)`` per map, the scale applied to conv 2's weights."""
        conv1, relu, conv2 = self.cnn
        assert isinstance(conv2, nn.Conv2d)
        weight, bias = self._scaled_conv2()
        return th.conv2d(relu(conv1(observations)), weight, bias, conv2.stride, conv2.padding)

    def _windowed(self, observations: th.Tensor) -> th.Tensor:
        """(B, K, 2) features from the maps' live window (``window``)."""
        conv1 = self.cnn[0]
        assert isinstance(conv1, nn.Conv2d)
        cols = self.map_cols
        weight, bias = self._scaled_conv2()
        return windowed_soft_argmax(
            observations, conv1, weight, bias, self.grid[:cols, 0], self.grid[::cols, 1]
        )

    def soft_argmax(self, logits: th.Tensor) -> th.Tensor:
        """(B, K, H, W) logits, in either layout -> (B, K, 2): each map's expected (x, y) on the grid.

        The softmax runs over the cells of a (B, H * W, K) view, which channels_last maps give without
        a copy.
        """
        batch, maps = logits.shape[:2]
        probabilities = th.softmax(logits.permute(0, 2, 3, 1).reshape(batch, -1, maps), dim=1)
        return (self.grid.T @ probabilities).transpose(1, 2)

    def textbook_forward(self, observations: th.Tensor) -> th.Tensor:
        """The features as the formula reads, fp32 in torch's default layout: the reference that
        :meth:`forward` equals to fp32 rounding (tested), and bench_keypoints' baseline."""
        batch = observations.shape[0]
        logits = self.cnn(self._cnn_input(observations)) * self.log_temperature.exp()[:, None, None]
        return (th.softmax(logits.flatten(2), dim=-1) @ self.grid).reshape(batch, -1)
