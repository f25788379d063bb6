"""ChunkedRMSprop, the ``rmsprop`` of the YAML: torch's RMSprop arithmetic, bit for bit, in fewer passes.

ChunkedRMSprop: for the paper's 134M-parameter CNN, torch's RMSprop allocates temporaries the size
of the dense layer at every step; updating in cache-sized chunks, in place, removes them, and the
small tensors of a dense network are updated as one flat buffer. With ``fuse_large``, each large
tensor's update is instead one torch.compile'd loop (a single pass over parameter, gradient and
square average, at memory speed): equal to torch's within fp32 rounding (fused multiply-adds), not
bit for bit.

Gain over torch's RMSprop with ``foreach=True``: 1.26 on ddqn-initial's training, 2.50 on the paper
CNN's step (the table in :mod:`custom_policies.speed`); off: ``HARNESS_SPEED_OFF=flat``.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import torch as th

from custom_policies.speed.compiled import CompiledStep, compile_available
from custom_policies.speed.flat import FlatStep, FlatViews, zero_safe_root


@dataclass(frozen=True)
class RMSpropHyper:
    """One RMSprop update's settings: the decay ``alpha``, ``eps``, ``lr``, and ``floor``: the square
    root is taken of max(v, floor) (None: of v; :func:`zero_safe_root` says where that is exact)."""

    alpha: float
    eps: float
    lr: float
    floor: float | None = None


def torch_rmsprop(
    param: th.Tensor,
    grad: th.Tensor,
    square_avg: th.Tensor,
    hyper: RMSpropHyper,
    out: th.Tensor | None = None,
) -> None:
    """torch's RMSprop arithmetic (no momentum, not centered) with torch's kernels, in place; the
    denominator is written to ``out`` where given."""
    square_avg.mul_(hyper.alpha).addcmul_(grad, grad, value=1 - hyper.alpha)
    if hyper.floor is not None:
        denominator = th.clamp_min(square_avg, hyper.floor, out=out).sqrt_()
    else:
        denominator = th.sqrt(square_avg, out=out)
    param.addcdiv_(grad, denominator.add_(hyper.eps), value=-hyper.lr)


def hyper_of(group: dict[str, Any], dtype: th.dtype = th.float32) -> RMSpropHyper:
    """A parameter group's RMSprop settings, with the zero-safe floor for square averages of ``dtype``."""
    return RMSpropHyper(group["alpha"], group["eps"], group["lr"], zero_safe_root(dtype, group["eps"]))


class ChunkedRMSprop(FlatStep, th.optim.RMSprop):  # type: ignore[misc]  # step: see FlatStep
    """torch's RMSprop, with big contiguous tensors updated in cache-sized chunks, in place.

    Same arithmetic, element by element, as torch's own update (so the results are bit-identical),
    but each chunk's square average, denominator and parameter stay in cache, and no temporary the
    size of the 134M-weight layer is allocated. Options other than lr/alpha/eps fall back to torch.

    :param fuse_large: update each tensor above chunk size in one compiled pass
        (:class:`~custom_policies.speed.compiled.CompiledStep`; eager chunks, with one warning, where
        torch.compile cannot run). The paper CNN's update then moves its 134M weights' state once
        instead of five times through the cache; the result differs from torch's in the last bit.
    """

    chunk_elements = 1 << 18

    def __init__(self, params: Any, *args: Any, fuse_large: bool = False, **kwargs: Any) -> None:
        super().__init__(params, *args, **kwargs)
        self._setup(fuse_large)

    def __getstate__(self) -> dict[str, Any]:  # torch keeps defaults, state and param_groups only
        return {**super().__getstate__(), "fuse_large": self._fused.enabled}

    def __setstate__(self, state: dict[str, Any]) -> None:
        fuse_large = state.pop("fuse_large", False)
        super().__setstate__(state)  # type: ignore[no-untyped-call]  # torch leaves it untyped
        self._setup(fuse_large)

    def _setup(self, fuse_large: bool) -> None:
        self._views = FlatViews(("square_avg", "step"))  # the tensors up to chunk size, per group
        self._denominators: dict[int, th.Tensor] = {}
        self._fused = CompiledStep(
            functools.partial(self._update, out=None),  # whole tensors: one compiled loop, no temporaries
            "RMSprop update of the large tensors",
            enabled=fuse_large,
            switch="policy.optimizer_kwargs.fuse_large: false",
        )

    def _plain(self) -> bool:
        options = ("momentum", "centered", "weight_decay", "maximize", "capturable", "differentiable")
        return not any(group[name] for group in self.param_groups for name in options)

    @staticmethod
    def _update(
        param: th.Tensor, grad: th.Tensor, square_avg: th.Tensor, hyper: RMSpropHyper, out: th.Tensor | None
    ) -> None:
        """torch's RMSprop arithmetic (no momentum, not centered), the denominator written to ``out``;
        the square root of max(v, tiny) where that is the same (:func:`zero_safe_root`)."""
        torch_rmsprop(param, grad, square_avg, hyper, out)

    @th.no_grad()
    def update(self) -> None:
        """The update :meth:`step` makes (options other than lr/alpha/eps: torch's step), without
        torch's profiling wrapper and hooks around ``step`` (:func:`~.flat.lean_step`)."""
        if not self._plain():
            self._torch_step()
            return
        for index, group in enumerate(self.param_groups):
            hyper = hyper_of(group)  # lr, alpha, eps and the zero-safe floor of float32 moments
            # parameters, gradients, square averages, step counts of the tensors up to chunk size
            small: tuple[list[th.Tensor], ...] = ([], [], [], [])
            steps = []  # the step counts of the tensors above chunk size
            for param in group["params"]:
                if param.grad is None:
                    continue
                state = self.state[param]
                if not state:
                    state["step"] = th.tensor(0.0)
                    state["square_avg"] = th.zeros_like(param, memory_format=th.preserve_format)
                grad, square_avg = param.grad, state["square_avg"]
                if param.numel() <= self.chunk_elements:  # updated together below
                    for bucket, tensor in zip(small, (param, grad, square_avg, state["step"]), strict=True):
                        bucket.append(tensor)
                    continue
                steps.append(state["step"])
                if not (param.is_contiguous() and grad.is_contiguous() and square_avg.is_contiguous()):
                    self._update(param, grad, square_avg, hyper_of(group, square_avg.dtype), out=None)
                elif self._fused.enabled and compile_available():
                    self._fused(param, grad, square_avg, hyper_of(group, square_avg.dtype))
                else:
                    out = param.new_empty(self.chunk_elements)  # reused by every chunk
                    for p, g, s in zip(
                        *(t.view(-1).split(self.chunk_elements) for t in (param, grad, square_avg)),
                        strict=True,
                    ):
                        self._update(p, g, s, hyper_of(group, s.dtype), out=out[: len(s)])
            if steps:
                th._foreach_add_(steps, 1)  # torch's per-parameter step counts, in one call
            if small[0]:
                flat = self._views.of(index, small[0], self.state)
                if flat is not None:  # one pass of each kernel over all of them
                    flat["step"].add_(1)
                    flat_hyper = hyper_of(group, flat["square_avg"].dtype)
                    out = self._denominators.get(index)
                    if out is None or out.shape != flat["param"].shape:
                        out = self._denominators[index] = th.empty_like(flat["param"])
                    self._update(flat["param"], flat["grad"], flat["square_avg"], flat_hyper, out=out)
                else:
                    th._foreach_add_(small[3], 1)
                    self._update_small(*small[:3], hyper=hyper)

    @staticmethod
    def _update_small(
        params: list[th.Tensor], grads: list[th.Tensor], square_avgs: list[th.Tensor], *, hyper: RMSpropHyper
    ) -> None:
        """The same arithmetic for the tensors below chunk size, as one list operation per step of it.

        torch's list ("foreach") kernels run each tensor through the same element-wise kernels on
        CPU, so the result is bit-identical; the saving is some forty Python-level calls per step
        for the paper's 8-tensor network. The denominators (at most chunk_elements each) are small.
        """
        th._foreach_mul_(square_avgs, hyper.alpha)
        th._foreach_addcmul_(square_avgs, grads, grads, value=1 - hyper.alpha)
        floors = {zero_safe_root(t.dtype, hyper.eps) for t in square_avgs}
        floor = floors.pop() if len(floors) == 1 else None
        if floor is not None:
            denominators = th._foreach_clamp_min(square_avgs, floor)
            th._foreach_sqrt_(denominators)
        else:
            denominators = th._foreach_sqrt(square_avgs)
        th._foreach_add_(denominators, hyper.eps)
        th._foreach_addcdiv_(params, grads, denominators, value=-hyper.lr)
