"""KeypointCNN's features computed where the frames have something drawn: the same function, at a
sixth of the cells.

A stack of binarised CartPole frames is one value per frame almost everywhere: white (1), or black
(0) for the frames SB3's VecFrameStack fills with zeros after a reset. Where a map cell's receptive
field sees only those values, its logit is the logit of a constant frame, whatever the stack shows
elsewhere. On pixel-ppo's 30 x 75 frames the cells that see a drawn pixel fit in rows 0-10 and 6-8
of the 37 columns of a 14 x 37 map (tests/test_pixel_agent.py). So:

- each frame's background value is its top-left pixel; a cell is *live* when its receptive field
  holds a pixel other than its frame's background;
- a window of live cells: map rows shared by the batch, and per sample a run of columns as wide as
  the widest sample's; conv 1 and conv 2 run on that window's input alone, conv 1's outputs off the
  map zeroed, as conv 2's zero padding gives;
- every other cell sees one conv 1 vector (conv 1 of the background values), so its logit depends
  only on which of conv 2's taps fall on the map: at most 3 x 3 classes (corner, edge, inside), each
  a small matrix product, counted by how many of its cells lie outside the window;
- the soft-argmax adds the window's cells to those classes' sums, taken against one shared maximum,
  so nothing over- or underflows that the dense softmax would not.

As a function of the weights this *is* the dense trunk and soft-argmax on any input (a stack with
pixels everywhere gets a window as big as the map), so features and autograd's gradients equal
:meth:`~custom_policies.extractors.KeypointCNN.textbook_forward`'s to fp32 rounding:
tests/test_pixel_agent.py. bench_keypoints times it.

Gain over the dense forward: 2.89 on pixel-ppo's update (the table in :mod:`custom_policies.speed`);
off: ``policy.extractor_kwargs.window: false``.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import torch as th
from torch import nn


def _span(drawn: th.Tensor, kernel: int, stride: int, cells: int) -> tuple[th.Tensor, th.Tensor]:
    """The first and last map cell along one axis whose receptive field holds a drawn pixel.

    :param drawn: (B, L) bool: which input rows (or columns) hold a pixel other than the background.
    :param kernel: conv 1's kernel along the axis (conv 2 is 3 wide, padded by 1).
    :param stride: conv 1's stride.
    :param cells: conv 1's (and the maps') length along the axis.
    :return: (B,) first and last cells; a sample with nothing drawn gets cell 0 to 0.
    """
    length = drawn.shape[1]
    anything = drawn.any(1)
    first = drawn.int().argmax(1)
    last = length - 1 - drawn.flip(1).int().argmax(1)
    # conv 1's cell i reads pixels [stride * i, stride * i + kernel); conv 2's cell j reads i in j-1..j+1
    low = th.div(first - kernel + stride, stride, rounding_mode="floor") - 1
    high = th.div(last, stride, rounding_mode="floor") + 1
    low, high = low.clamp(0, cells - 1), high.clamp(0, cells - 1)
    return th.where(anything, low, 0), th.where(anything, high, 0)


class Window(NamedTuple):
    """The map cells computed: rows ``top`` to ``bottom`` (exclusive) for the whole batch, and
    columns ``left`` to ``left + span`` (exclusive), ``left`` a (B,) tensor."""

    top: int
    bottom: int
    left: th.Tensor
    span: int


def live_window(observations: th.Tensor, kernel: int, stride: int, rows: int, cols: int) -> Window:
    """The smallest :class:`Window` holding every map cell whose receptive field holds a pixel other
    than its frame's background (the frame's top-left pixel).

    :param observations: (B, C, H, W) frames.
    :param kernel: conv 1's kernel (square, unpadded); conv 2 is 3x3, padded by 1.
    :param stride: conv 1's stride.
    :param rows: the maps' rows; ``cols``: their columns.
    """
    drawn = (observations != observations[:, :, :1, :1]).any(1)
    row_low, row_high = _span(drawn.any(2), kernel, stride, rows)
    col_low, col_high = _span(drawn.any(1), kernel, stride, cols)
    span = int((col_high - col_low).max()) + 1
    return Window(int(row_low.min()), int(row_high.max()) + 1, col_low.clamp(max=cols - span), span)


def _window_input(observations: th.Tensor, window: Window, kernel: int, stride: int) -> th.Tensor:
    """The input pixels of conv 1's cells ``top - 1`` to ``bottom`` and ``left - 1`` to ``left + span``
    (conv 2's 3x3 reads one cell beyond the window), channels_last. A cell off conv 1's map reads
    pixels clamped to the frame, and is zeroed after conv 1 (:func:`_on_map`): it is conv 2's padding."""
    top, bottom, left, span = window
    batch, channels, height, width = observations.shape
    device = left.device
    rows = (stride * (top - 1) + th.arange(stride * (bottom - top + 1) + kernel, device=device)).clamp(
        0, height - 1
    )
    cols = (stride * (left[:, None] - 1) + th.arange(stride * (span + 1) + kernel, device=device)).clamp(
        0, width - 1
    )
    index = (rows[None, :, None] * width + cols[:, None, :]).flatten(1)  # (B, pixels)
    pixels = observations.flatten(2).gather(2, index[:, None].expand(-1, channels, -1))
    pixels = pixels.view(batch, channels, len(rows), cols.shape[1])
    return pixels.contiguous(memory_format=th.channels_last)


def _on_map(window: Window, rows: int, cols: int, dtype: th.dtype) -> th.Tensor:
    """(B, 1, bottom - top + 2, span + 2): 1 where the window's conv 1 cells lie on the map."""
    device = window.left.device
    cell_rows = th.arange(window.top - 1, window.bottom + 1, device=device)
    cell_cols = window.left[:, None] - 1 + th.arange(window.span + 2, device=device)
    on_rows, on_cols = (cell_rows >= 0) & (cell_rows < rows), (cell_cols >= 0) & (cell_cols < cols)
    return (on_rows[None, None, :, None] & on_cols[:, None, None, :]).to(dtype)


@functools.lru_cache(maxsize=16)
def _tap_classes(cells: int) -> tuple[th.Tensor, th.Tensor]:
    """A padded 3-wide kernel's taps that fall on a map of ``cells`` along one axis: each cell's class
    (cells,) and each class's taps (classes, 3), 1.0 on the map (the first cell lacks tap 0, the last
    tap 2)."""
    taps = (th.arange(cells)[:, None] + th.arange(-1, 2)[None] >= 0) & (
        th.arange(cells)[:, None] + th.arange(-1, 2)[None] < cells
    )
    classes, which = th.unique(taps, dim=0, return_inverse=True)
    return which, classes.float()


def _class_sums(which: th.Tensor, coordinate: th.Tensor, classes: int) -> th.Tensor:
    """(..., cells) class ids -> (..., classes, 2): each class's cell count and coordinate sum."""
    one_hot = th.nn.functional.one_hot(which, classes).to(coordinate.dtype)  # (..., cells, classes)
    return th.stack((one_hot.sum(-2), (one_hot * coordinate[..., None]).sum(-2)), -1)


def _outside_cells(window: Window, xs: th.Tensor, ys: th.Tensor) -> tuple[th.Tensor, ...]:
    """The cells outside each sample's window, by (row class, column class): (B, R, C) counts, sums of
    x and sums of y. All cells minus the window's, both exact counts of grid values."""
    row_class, row_taps = _tap_classes(len(ys))
    col_class, col_taps = _tap_classes(len(xs))
    rows_all = _class_sums(row_class, ys, len(row_taps))  # (R, 2)
    cols_all = _class_sums(col_class, xs, len(col_taps))  # (C, 2)
    in_window = window.left[:, None] + th.arange(window.span, device=xs.device)
    rows_in = _class_sums(
        row_class[window.top : window.bottom], ys[window.top : window.bottom], len(row_taps)
    )
    cols_in = _class_sums(col_class[in_window], xs[in_window], len(col_taps))  # (B, C, 2)
    count = rows_all[:, None, 0] * cols_all[None, :, 0] - rows_in[None, :, None, 0] * cols_in[:, None, :, 0]
    x_sum = rows_all[:, None, 0] * cols_all[None, :, 1] - rows_in[None, :, None, 0] * cols_in[:, None, :, 1]
    y_sum = rows_all[:, None, 1] * cols_all[None, :, 0] - rows_in[None, :, None, 1] * cols_in[:, None, :, 0]
    return count, x_sum, y_sum


def windowed_soft_argmax(
    observations: th.Tensor,
    conv1: nn.Conv2d,
    conv2_weight: th.Tensor,
    conv2_bias: th.Tensor | None,
    xs: th.Tensor,
    ys: th.Tensor,
) -> th.Tensor:
    """KeypointCNN's soft-argmax of ``conv2(relu(conv1(observations)))``, computed on the live window.

    :param observations: (B, C, H, W) frames.
    :param conv1: the first convolution (unpadded, square kernel and stride).
    :param conv2_weight: the second convolution's weight (3x3, stride 1, padded by 1), the
        temperature already folded in.
    :param conv2_bias: its bias, likewise scaled.
    :param xs: the grid's x of each map column; ``ys``: its y of each map row.
    :return: (B, K, 2): each map's expected (x, y).
    """
    kernel, stride = conv1.kernel_size[0], conv1.stride[0]
    rows, cols = len(ys), len(xs)
    with th.no_grad():
        window = live_window(observations, kernel, stride, rows, cols)
        pixels = _window_input(observations, window, kernel, stride)
        on_map = _on_map(window, rows, cols, observations.dtype)
        count, x_sum, y_sum = _outside_cells(window, xs, ys)
    logits = th.conv2d(th.relu(conv1(pixels)) * on_map, conv2_weight, conv2_bias)  # (B, K, R, span)

    # a cell outside the window sees its frames' backgrounds only: conv 1 gives one vector there,
    # and conv 2 a logit that depends only on which of its taps fall on the map (the cell's class)
    hidden = observations[:, :, 0, 0] @ conv1.weight.sum((2, 3)).T  # (B, C1)
    hidden = th.relu(hidden if conv1.bias is None else hidden + conv1.bias)
    taps = th.einsum("bc,kcij->bkij", hidden, conv2_weight)
    row_taps, col_taps = _tap_classes(rows)[1].to(taps), _tap_classes(cols)[1].to(taps)
    constant = th.einsum("bkij,ri,cj->bkrc", taps, row_taps, col_taps)  # (B, K, row class, col class)
    if conv2_bias is not None:
        constant = constant + conv2_bias[None, :, None, None]
    present = (count > 0)[:, None]  # the classes that have cells outside the window

    # one maximum for both parts, over the window's logits and the classes outside it
    peak = th.maximum(
        logits.detach().amax((2, 3)), constant.detach().masked_fill(~present, -th.inf).amax((2, 3))
    )
    exp = th.exp(logits - peak[:, :, None, None])
    rest = th.exp((constant - peak[:, :, None, None]).masked_fill(~present, -th.inf))
    window_xs = xs[window.left[:, None] + th.arange(window.span, device=xs.device)]  # (B, span)
    total = exp.sum((2, 3)) + (rest * count[:, None]).sum((2, 3))
    x = (exp.sum(2) * window_xs[:, None]).sum(2) + (rest * x_sum[:, None]).sum((2, 3))
    y = exp.sum(3) @ ys[window.top : window.bottom] + (rest * y_sum[:, None]).sum((2, 3))
    return th.stack((x / total, y / total), 2)
