"""The paper CNN's trunk computed where the frame has something in it: the same function, at 5% of the cells.

A binarised CartPole frame is mostly white. A convolution over a white patch gives the same value
at every such position, and so do the max-pool and ReLU after it: on frames of visited states, 5.2%
of the second pool's cells see a non-white pixel (``bench/bench_pixels.py --only cells``). So the
trunk is computed as a constant background plus the cells near something drawn:

- each layer's background value is the layer applied to an all-background input (a 1-row matrix
  product), a function of the weights that autograd differentiates like any other;
- a pool cell is *dirty* when its receptive field holds a pixel other than ``background`` (a chain of
  max-pools over the mask, no gradient); each dirty cell of the first pool is conv 64 on its 4 x 4
  input window, each dirty cell of the second is conv 128 on its 4 x 4 window of the first pool's
  output, read through an index map whose entry 0 is the background row;
- the output is the background value everywhere with the dirty cells written in.

As a function of the weights this *is* the dense trunk on that frame (every clean position's value
is exactly the background expression), so values and autograd's gradients equal the dense
``nn.Sequential``'s up to fp32 rounding (summation order): tests/test_background.py. The trunk's
weights are PaperCNN's own modules; only the arithmetic is rearranged, as ``channels_last`` is.

Gain over the dense trunk: 3.64 on the paper CNN's gradient step (the table in
:mod:`custom_policies.speed`); off: ``policy.extractor_kwargs.background: null``.
"""

from __future__ import annotations

import torch as th
import torch.nn.functional as F
from torch import nn


def _dirty_pool(mask: th.Tensor) -> th.Tensor:
    """The dirty mask of a conv 3x3 + max-pool 2 layer's output cells from its input's: (B, 1, H, W)
    float, 1 where the receptive field holds a pixel other than the background."""
    return F.max_pool2d(F.max_pool2d(mask, 3, 1), 2, 2)


def dirty_cells(frames: th.Tensor, background: float) -> tuple[th.Tensor, th.Tensor]:
    """(N, 3) indices (frame, row, column) of the first and of the second pool's cells whose
    receptive field holds a pixel other than ``background``, in (B, C, H, W) ``frames``."""
    pooled = _dirty_pool((frames != background).any(dim=1, keepdim=True).float())
    return pooled[:, 0].nonzero(), _dirty_pool(pooled)[:, 0].nonzero()


def _conv(rows: th.Tensor, conv: nn.Conv2d) -> th.Tensor:
    """conv 3x3 on (N, C * 9) patches in channel, row, column order (the weight's): (N, out)."""
    assert conv.bias is not None, "the paper's convolutions have biases"
    return th.addmm(conv.bias, rows, conv.weight.reshape(conv.out_channels, -1).t())


def _conv_pool_relu(windows: th.Tensor, conv: nn.Conv2d) -> th.Tensor:
    """conv 3x3 (stride 1, unpadded) + max-pool 2 + ReLU on (N, 4, 4, C) input windows: (N, out)."""
    patches = windows.unfold(1, 3, 1).unfold(2, 3, 1)  # (N, 2, 2, C, 3, 3)
    out = _conv(patches.reshape(-1, conv.weight[0].numel()), conv)
    return th.relu(out.view(windows.shape[0], 4, conv.out_channels).max(dim=1).values)


def _background(value: th.Tensor, conv: nn.Conv2d) -> th.Tensor:
    """conv 3x3 + max-pool + ReLU of an input whose every channel vector is ``value``: (out,)."""
    return th.relu(_conv(value.reshape(1, -1, 1).expand(1, -1, 9).reshape(1, -1), conv))[0]


def _windows(cells: th.Tensor) -> tuple[th.Tensor, th.Tensor, th.Tensor]:
    """Index tensors (frame, rows, columns) of each (frame, row, column) cell's 4 x 4 input window."""
    offsets = th.arange(4, device=cells.device)
    rows = (2 * cells[:, 1, None] + offsets)[:, :, None]
    columns = (2 * cells[:, 2, None] + offsets)[:, None, :]
    return cells[:, 0, None, None], rows, columns


def background_trunk(
    observations: th.Tensor, conv1: nn.Conv2d, conv2: nn.Conv2d, background: float
) -> th.Tensor:
    """PaperCNN's features (conv1, max-pool 2, ReLU, conv2, max-pool 2, ReLU, flatten) of (B, C, H, W)
    frames whose empty pixels equal ``background``, computed at the dirty cells only (module doc)."""
    frames = observations.float()
    batch = frames.shape[0]
    first, second = dirty_cells(frames, background)
    height, width = (frames.shape[2] - 2) // 2, (frames.shape[3] - 2) // 2  # pool 1's output

    pixels = frames.permute(0, 2, 3, 1)  # (B, H, W, C): a window's channel vectors are contiguous
    values = _conv_pool_relu(pixels[_windows(first)], conv1)
    white = _background(frames.new_full((frames.shape[1],), background), conv1)
    table = th.cat((white[None], values))  # row 0: the background's pool 1 output
    index = th.zeros(batch, height, width, dtype=th.long, device=frames.device)
    index[first[:, 0], first[:, 1], first[:, 2]] = th.arange(1, len(first) + 1, device=frames.device)
    features = _conv_pool_relu(table[index[_windows(second)]], conv2)

    out_height, out_width = (height - 2) // 2, (width - 2) // 2
    blank = _background(white, conv2)
    out = blank.view(1, -1, 1, 1).expand(batch, -1, out_height, out_width).contiguous()
    out[second[:, 0], :, second[:, 1], second[:, 2]] = features
    return out.flatten(1)
