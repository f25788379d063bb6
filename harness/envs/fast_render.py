"""CartPole's binarised pixel observation computed from the state, without pygame.

gymnasium's ``CartPoleEnv.render`` draws a 600 x 400 frame with pygame's gfxdraw (SDL_gfx), flips it
vertically, and :class:`~harness.envs.pixels.PixelObservation` keeps every ``downsample``-th pixel below
the crop, white -> 1. Every colour drawn is non-white, so the observation is 0 exactly on the pixels
some primitive touches. :class:`BinarisedRenderer` evaluates those primitives at the kept pixels
only, for many states at once (numpy), with SDL_gfx's integer rules:

* vertices truncated towards zero as gfxdraw reads them, the pole's after pygame-ce's
  ``Vector2.rotate_rad`` (angle modulo 2 pi, within 1e-6 of a quarter turn snapped);
* ``filled_polygon``: scanline crossings in 16.16 fixed point, half-open edges with the top row
  closed, each span rounded inwards and drawn as an ``hline`` (the cart's is its rectangle);
* ``aapolygon``: a Wu line per edge (``_aalineColor`` without its end point, after SDL_gfx's
  Cohen-Sutherland clip); a pixel counts where its weight gives a non-zero alpha (weight >= 2);
* the track ``hline``; the axle (``aacircle`` + ``filled_circle`` of radius 5 around the cart's
  centre, rows 102-112) lies inside the cart's rectangle, so it changes no observation pixel.

On 10,000 random and 2,000 visited states the frames equal PixelObservation's pixel for pixel
(bench/bench_pixels.py --only render); tests/test_fast_render.py holds them to >= 99.9% of pixels.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np

Array = np.ndarray[Any, Any]

POLE_WIDTH, CART_WIDTH, CART_HEIGHT = 10.0, 50.0, 30.0
CART_Y = 100  # gymnasium's carty: the cart's centre line and the track, in drawing rows (y up)
AXLE_OFFSET = CART_HEIGHT / 4.0
VECTOR_EPSILON = 1e-6  # pygame.math.Vector2's default epsilon
PREVIOUS = [3, 0, 1, 2]  # edge e runs from vertex e-1 to vertex e, as SDL_gfx closes a polygon
FAR = 1 << 40  # beyond every 16.16 fixed-point crossing
CHUNK = 128  # states per pass: larger batches run in chunks (their arrays stay in cache)
GROUP_EDGES = 16  # from this many states on, long and short edges are walked apart


@dataclass(frozen=True)
class Geometry:
    """The numbers ``CartPoleEnv.render`` draws with (CartPole-v1's by default).

    :param x_threshold: the env's ``x_threshold`` (the world is twice as wide)
    :param length: the env's ``length`` (half the pole's length)
    :param screen_width: frame width in pixels
    :param screen_height: frame height in pixels
    """

    x_threshold: float = 2.4
    length: float = 0.5
    screen_width: int = 600
    screen_height: int = 400

    @classmethod
    def of(cls, cartpole: Any) -> Geometry:
        """The geometry of an (unwrapped) ``CartPoleEnv``.

        :param cartpole: the env whose attributes are read
        """
        return cls(
            float(cartpole.x_threshold),
            float(cartpole.length),
            int(cartpole.screen_width),
            int(cartpole.screen_height),
        )


class BinarisedRenderer:
    """PixelObservation's observation of CartPole states, computed at the kept pixels only.

    :param downsample: keep every N-th row and column (PixelObservation's ``downsample``)
    :param crop_top: rows dropped at the top of the frame (PixelObservation's ``crop_top``)
    :param geometry: the env's drawing numbers
    """

    def __init__(self, downsample: int, crop_top: int, geometry: Geometry | None = None) -> None:
        self.geometry = geometry = geometry or Geometry()
        self.step, self.crop_top = int(downsample), int(crop_top)
        if self.step < 1:
            raise ValueError(f"downsample must be >= 1, got {downsample}")
        self.width, self.height = geometry.screen_width, geometry.screen_height
        self.rows = len(range(self.crop_top, self.height, self.step))
        self.cols = len(range(0, self.width, self.step))
        self.shape = (1, self.rows, self.cols)
        self.bottom = self.height - 1 - self.crop_top  # drawing row of observation row 0
        self.scale = self.width / (geometry.x_threshold * 2)
        top = self.scale * (2 * geometry.length) - POLE_WIDTH / 2
        half = POLE_WIDTH / 2
        self.pole_x, self.pole_y = np.array([-half, -half, half, half]), np.array([-half, top, top, -half])
        track = self.bottom - CART_Y
        self.track = (
            track // self.step if track % self.step == 0 and 0 <= track < self.rows * self.step else None
        )
        self.columns = np.arange(self.cols)

    def vertices(self, x: Array, theta: Array) -> tuple[Array, Array, Array]:
        """The cart's centre and the pole's four vertices as gfxdraw receives them.

        :param x: cart positions, shape (N,)
        :param theta: pole angles, shape (N,)
        :returns: cartx (N,) float, vx and vy (N, 4) int64 in drawing coordinates (y up, before the flip)
        """
        cartx = x * self.scale + self.width / 2.0
        angle = np.fmod(-theta, 2 * math.pi)
        angle += np.where(angle < 0, 2 * math.pi, 0.0)
        sin, cos = np.sin(angle)[:, None], np.cos(angle)[:, None]
        rx, ry = cos * self.pole_x - sin * self.pole_y, sin * self.pole_x + cos * self.pole_y
        snapped = np.fmod(angle + VECTOR_EPSILON, math.pi / 2) < 2 * VECTOR_EPSILON
        if snapped.any():  # pygame special-cases quarter turns
            quarter = (((angle + VECTOR_EPSILON) / (math.pi / 2)).astype(np.int64) % 4)[:, None]
            px, py = self.pole_x, self.pole_y
            rx = np.where(snapped[:, None], np.choose(quarter, [px, -py, -px, py]), rx)
            ry = np.where(snapped[:, None], np.choose(quarter, [py, px, -py, -px]), ry)
        vx = np.trunc(rx + cartx[:, None]).astype(np.int64)
        vy = np.trunc(ry + CART_Y + AXLE_OFFSET).astype(np.int64)
        return cartx, vx, vy

    def _clip(self, x1: Array, y1: Array, x2: Array, y2: Array) -> tuple[Array, ...]:
        """SDL_gfx's ``_clipLine`` (Cohen-Sutherland, float32 slope, Sint16 truncation) per edge:
        the clipped end points (the first may come from the second, as SDL_gfx swaps in place) and
        whether the edge is drawn."""
        right, bottom = self.width - 1, self.height - 1

        def code(x: Array, y: Array) -> Array:
            return (x < 0) * 1 + (x > right) * 2 + (y > bottom) * 4 + (y < 0) * 8

        draw, active = np.zeros(x1.shape, bool), np.ones(x1.shape, bool)
        for _ in range(8):
            c1, c2 = code(x1, y1), code(x2, y2)
            draw |= active & ((c1 | c2) == 0)
            active &= ((c1 | c2) != 0) & ((c1 & c2) == 0)
            if not active.any():
                break
            swap = active & (c1 == 0)
            x1, x2, y1, y2 = (
                np.where(swap, x2, x1),
                np.where(swap, x1, x2),
                np.where(swap, y2, y1),
                np.where(swap, y1, y2),
            )
            c1 = np.where(swap, c2, c1)
            slanted = x2 != x1
            m = (y2 - y1).astype(np.float32) / np.where(slanted, x2 - x1, 1).astype(np.float32)
            m = np.where(slanted, m, np.float32(1))
            sideways = active & ((c1 & 3) != 0)
            edge_x = np.where(c1 & 1, 0, right)
            y1 = np.where(sideways, y1 + np.trunc((edge_x - x1).astype(np.float32) * m).astype(np.int64), y1)
            x1 = np.where(sideways, edge_x, x1)
            vertical = active & ~sideways
            edge_y = np.where(c1 & 4, bottom, 0)
            with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                shift = np.trunc((edge_y - y1).astype(np.float32) / m)
            x1 = x1 + np.where(vertical & slanted, shift, 0).astype(np.int64)
            y1 = np.where(vertical, edge_y, y1)
        return x1, y1, x2, y2, draw

    def _edge_pixels(self, vx: Array, vy: Array, clip: bool) -> tuple[Array, Array]:
        """The pixels ``gfxdraw.aapolygon`` touches, at sampled steps along each edge's major axis.

        Wu's inner steps (``k`` = 1 .. major-1, Schiffler's 32-bit error accumulator; a diagonal's
        overflowed increment is 2**32 here, which steps the minor axis every time as SDL_gfx does)
        plus each edge's unweighted first pixel; an hline or vline (dx or dy 0) is the same walk
        with weight 0 plus both end points.

        :param clip: whether some vertex is off the screen (the edges are clipped first)
        :returns: pixel x and y, shape (N, P), drawing coordinates; off-grid pixels are filtered later
        """
        x1, y1, x2, y2 = vx[:, PREVIOUS], vy[:, PREVIOUS], vx, vy
        ends_x, ends_y = [vx], [vy]  # unclipped, every first pixel (and straight end) is a vertex
        draw = None
        if clip:
            x1, y1, x2, y2, draw = self._clip(x1, y1, x2, y2)
            straight = (x1 == x2) | (y1 == y2)
            ends_x = [np.where(draw, x1, -1), np.where(draw & straight, x2, -1)]
            ends_y = [y1, y2]
        low = y1 <= y2  # SDL_gfx walks up from the lower end
        xx0, yy0 = np.where(low, x1, x2), np.minimum(y1, y2)
        dx, dy = np.where(low, x2, x1) - xx0, np.maximum(y1, y2) - yy0
        adx, xdir = np.abs(dx), np.sign(dx)  # dx 0: a vline or a point, xdir unused
        y_major = dy > adx
        major, minor_len = np.maximum(dy, adx), np.minimum(dy, adx)
        adjust = ((minor_len << 16) // np.maximum(major, 1)) << 16
        # Only steps whose major coordinate is a sampled row (y-major) or column (x-major) can show.
        first = (np.where(y_major, self.bottom - yy0, -xx0 * xdir) - 1) % self.step + 1
        n, xs, ys = len(vx), ends_x, ends_y
        # Many states: the long and the short edges apart, each walked only as far as it reaches.
        edges = (xx0, yy0, xdir, y_major, major, adjust, first)
        for group in [None] if n < GROUP_EDGES else [[1, 3], [0, 2]]:
            if group is None:
                main_x, main_y, pair_x, pair_y = self._walk(edges, draw)
            else:
                part = tuple(a[:, group] for a in edges)
                main_x, main_y, pair_x, pair_y = self._walk(part, None if draw is None else draw[:, group])
            xs, ys = [*xs, main_x, pair_x], [*ys, main_y, pair_y]
        flat_x, flat_y = (np.concatenate([a.reshape(n, -1) for a in arrays], 1) for arrays in (xs, ys))
        return flat_x, flat_y

    def _walk(self, edges: tuple[Array, ...], draw: Array | None) -> tuple[Array, Array, Array, Array]:
        """Wu's pixel pairs at steps ``first``, ``first + step``, ... below ``major``, for (N, E) edges.

        :param edges: xx0, yy0, xdir, y_major, major, adjust, first, each (N, E)
        :param draw: whether each edge survived clipping, (N, E); None: all did
        :returns: main x, main y, paired x, paired y, shape (N, E, K); x = -1 where nothing is drawn
        """
        xx0, yy0, xdir, y_major, major, adjust, first = edges
        k = first[..., None] + self.step * np.arange(max(0, int(major.max()) - 1) // self.step + 1)
        acc = k * adjust[..., None]
        minor, weight = acc >> 32, (acc & 0xFFFFFFFF) >> 24
        inner = k < major[..., None]
        if draw is not None:
            inner &= draw[..., None]
        ym = y_major[..., None]
        main_x = xx0[..., None] + np.where(ym, minor, k) * xdir[..., None]
        main_y = yy0[..., None] + np.where(ym, k, minor)
        pair_x = np.where(inner & (weight >= 2), main_x + ym * xdir[..., None], -1)
        return np.where(inner & (weight <= 253), main_x, -1), main_y, pair_x, main_y + ~ym

    def _fill_spans(self, vx: Array, vy: Array, ys: Array) -> tuple[Array, Array]:
        """``filledPolygonColor``'s span of the pole on each drawing row of ``ys``.

        The pole stays convex (a 10-pixel-wide rectangle whose vertices move less than a pixel), so
        each row crosses two edges or none and SDL_gfx's sorted crossings pair as (min, max). An edge
        counts on rows [y1, y2), and on y2 too where y2 is the polygon's top row.

        :returns: lo and hi, shape (N, R), inclusive pixel columns (lo > hi: nothing drawn)
        """
        ax, ay = vx[:, PREVIOUS], vy[:, PREVIOUS]
        up = ay < vy
        x1, y1, y2 = np.where(up, ax, vx), np.minimum(ay, vy), np.maximum(ay, vy)
        width = np.where(up, vx, ax) - x1
        last = y2 + ((y2 == vy.max(1)[:, None]) & (y1 < y2))
        rise = ys - y1[..., None]  # (N, 4, R)
        cut = (rise >= 0) & (ys < last[..., None])
        fraction = 65536 * rise // np.maximum(y2 - y1, 1)[..., None]
        crossing = fraction * width[..., None] + (65536 * x1)[..., None]
        low, high = np.where(cut, crossing, FAR).min(1), np.where(cut, crossing, -FAR).max(1)
        ends = np.stack([low + 1, high - 1])
        xa, xb = (ends >> 16) + ((ends >> 15) & 1)  # SDL_gfx's rounding of 16.16 to a pixel
        drawn = low < FAR
        return np.where(drawn, np.minimum(xa, xb), 1), np.where(drawn, np.maximum(xa, xb), 0)

    def _window_columns(self, lo: Array, hi: Array, col0: Array) -> tuple[Array, Array]:
        """The window columns (sampled columns from ``col0`` on) inside pixel columns [lo, hi]."""
        return -(-lo // self.step) - col0, hi // self.step - col0

    def __call__(self, states: Array) -> Array:
        """Observations of CartPole states.

        :param states: (x, x_dot, theta, theta_dot) per row, shape (N, 4) or (4,); x and theta matter
        :returns: uint8 of shape (N, 1, H, W): 1 where the frame would be white, else 0
        """
        states = np.asarray(states, dtype=np.float64).reshape(-1, 4)
        flat = np.ones(len(states) * self.rows * self.cols + 1, np.uint8)  # the last byte: off the grid
        for start in range(0, len(states), CHUNK):
            self._draw(states[start : start + CHUNK], flat, start)
        return flat[:-1].reshape(len(states), *self.shape)

    def _draw(self, states: Array, flat: Array, offset: int) -> None:
        """Draw ``states`` into observations ``offset``, ``offset + 1``, ... of the white buffer ``flat``."""
        n, step, rows, cols = len(states), self.step, self.rows, self.cols
        out = flat[:-1].reshape(-1, rows, cols)[offset : offset + n]
        cartx, vx, vy = self.vertices(states[:, 0], states[:, 2])
        cart = np.trunc(cartx[:, None] + [-CART_WIDTH / 2, CART_WIDTH / 2]).astype(np.int64)
        cart_b, cart_t = CART_Y - int(CART_HEIGHT / 2), CART_Y + int(CART_HEIGHT / 2)

        # One window of rows for the batch and one of columns per state, over the cart and the pole.
        pole_lo, pole_hi = vx.min(1), vx.max(1)
        x_lo, x_hi = np.minimum(cart[:, 0], pole_lo), np.maximum(cart[:, 1], pole_hi)
        col0 = -(-x_lo // step)
        span = min(cols, int((x_hi // step - col0).max()) + 1)
        col0 = np.minimum(np.maximum(col0, 0), cols - span)
        pole_b, pole_t = int(vy.min()), int(vy.max())
        y_lo, y_hi = min(cart_b, pole_b), max(cart_t, pole_t)
        row0, row1 = max(0, -((y_hi - self.bottom) // step)), min(rows - 1, (self.bottom - y_lo) // step)
        if row1 >= row0 and span > 0:
            ys = self.bottom - step * np.arange(row0, row1 + 1)
            c = self.columns[:span]
            black = np.zeros((n, len(ys), span), bool)
            first, last = self._window_columns(cart[:, :1], cart[:, 1:], col0[:, None])
            black[:, (ys >= cart_b) & (ys <= cart_t)] = ((c >= first) & (c <= last))[:, None]  # the cart
            first, last = self._window_columns(*self._fill_spans(vx, vy, ys), col0[:, None])  # the pole
            black |= (c >= first[..., None]) & (c <= last[..., None])
            white = ~black
            for state, start in enumerate(col0.tolist()):
                out[state, row0 : row1 + 1, start : start + span] = white[state]
        inside = pole_b >= 0 and pole_t < self.height and pole_lo.min() >= 0 and pole_hi.max() < self.width
        px, py = self._edge_pixels(vx, vy, clip=not inside)
        index = ((offset + np.arange(n)) * (rows * cols))[:, None]
        i, ri = np.divmod(self.bottom - py, step)
        j, rj = np.divmod(px, step)
        on_grid = ((ri | rj) == 0) & (i.view(np.uint64) < rows) & (j.view(np.uint64) < cols)
        flat[(index + i * cols + j)[on_grid]] = 0
        if self.track is not None:
            out[:, self.track] = 0


@lru_cache(maxsize=16)
def renderer(downsample: int, crop_top: int, geometry: Geometry | None = None) -> BinarisedRenderer:
    """A shared :class:`BinarisedRenderer` per setting.

    :param downsample: keep every N-th row and column
    :param crop_top: rows dropped at the top of the frame
    :param geometry: the env's drawing numbers
    """
    return BinarisedRenderer(downsample, crop_top, geometry)
