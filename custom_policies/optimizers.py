"""The optimizers behind the YAML names: torch's arithmetic, bit for bit, in fewer passes and calls.

ChunkedRMSprop: for the paper's 134M-parameter CNN, torch's RMSprop allocates temporaries the size of
the dense layer at every step; updating in cache-sized chunks, in place, removes them, and the
small tensors of a dense network are updated as one flat buffer. Where the native kernel runs
(:mod:`custom_policies.native`: a C loop, built once per machine, checked against torch's kernels),
each update of a contiguous buffer is one pass over memory instead of six, bit for bit. With
``fuse_large``, each large tensor's update is instead one torch.compile'd loop (a single pass over
parameter, gradient and square average, at memory speed): equal to torch's within fp32 rounding
(fused multiply-adds), not bit for bit.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

import torch as th
from torch.optim.optimizer import _get_scalar_dtype

from custom_policies import native
from custom_policies.compiled import CompiledStep, compile_available
from custom_policies.flat import FlatStep, FlatViews
from custom_policies.native import torch_rmsprop


def zero_safe_root(dtype: th.dtype, eps: float, scale: float = 1.0) -> float | None:
    """The floor for sqrt(max(v, floor)) * scale + eps to equal sqrt(v) * scale + eps in ``dtype``,
    or None where ``eps`` is too small for that: the dtype's smallest normal number, ``tiny``.

    :param scale: what the root is multiplied by before eps is added (Adam divides it by
        sqrt(1 - beta2**step), so it takes the reciprocal); 1 for RMSprop.

    torch's CPU square root is up to 24 times slower on zeros than on other values
    (bench/bench_step_parts.py), and dead ReLU units keep square averages of exactly 0. Taking the
    root of max(v, tiny) instead (2**-126 in float32) changes sqrt(v) only where v < tiny, to at
    most sqrt(tiny) (2**-63), and once eps is added that is gone: where sqrt(tiny) < eps *
    finfo.eps / 4, at most half of eps's unit in the last place (float32: eps above about 2**-38),
    sqrt(v) + eps rounds to the same float. Tested bit for bit, flushed or not. With a scale the
    bound is sqrt(tiny) * scale, with a margin for the rounding of the scaled root.
    """
    info = th.finfo(dtype)
    return info.tiny if eps * info.eps / 4 > info.tiny**0.5 * scale * (1 + 2 * info.eps) else None


class ChunkedRMSprop(FlatStep, th.optim.RMSprop):  # type: ignore[misc]  # step: see FlatStep
    """torch's RMSprop, with big contiguous tensors updated in cache-sized chunks, in place.

    Same arithmetic, element by element, as torch's own update (so the results are bit-identical),
    but each chunk's square average, denominator and parameter stay in cache, and no temporary the
    size of the 134M-weight layer is allocated. Options other than lr/alpha/eps fall back to torch.

    :param fuse_large: update each tensor above chunk size in one compiled pass
        (:class:`~custom_policies.compiled.CompiledStep`; eager chunks, with one warning, where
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
        # (params, flat buffers) of a one-group optimizer whose last update was one native pass over
        # the group's flat buffer: the next one goes straight there (:meth:`_planned_update`).
        self._plan: tuple[list[th.Tensor], dict[str, th.Tensor]] | None = None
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
        param: th.Tensor,
        grad: th.Tensor,
        square_avg: th.Tensor,
        alpha: float,
        eps: float,
        lr: float,
        out: th.Tensor | None,
    ) -> None:
        """torch's RMSprop arithmetic (no momentum, not centered), the denominator written to ``out``;
        the square root of max(v, tiny) where that is the same (:func:`zero_safe_root`)."""
        torch_rmsprop(param, grad, square_avg, alpha, eps, lr, zero_safe_root(square_avg.dtype, eps), out)

    @staticmethod
    def _native_update(
        param: th.Tensor,
        grad: th.Tensor,
        square_avg: th.Tensor,
        alpha: float,
        eps: float,
        lr: float,
        check: bool = True,
    ) -> bool:
        """:meth:`_update` in one native pass (:mod:`custom_policies.native`, the same bits), or False.

        :param check: False for buffers that passed the native kernel's checks before and are the
            same tensors (:meth:`_planned_update`)."""
        floor = zero_safe_root(square_avg.dtype, eps)
        return native.rmsprop_update(param, grad, square_avg, alpha, eps, lr, floor, check)

    @th.no_grad()
    def update(self) -> None:
        """The update :meth:`step` makes (options other than lr/alpha/eps: torch's step), without
        torch's profiling wrapper and hooks around ``step`` (see :func:`~custom_policies.flat.lean_step`)."""
        if not self._plain():
            self._torch_step()
            return
        if self._planned_update():
            return
        for index, group in enumerate(self.param_groups):
            lr, alpha, eps = group["lr"], group["alpha"], group["eps"]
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
                    self._update(param, grad, square_avg, alpha, eps, lr, out=None)  # e.g. channels_last
                elif self._fused.enabled and compile_available():
                    self._fused(param, grad, square_avg, alpha, eps, lr)
                elif th.get_num_threads() > 1 or not self._native_update(
                    param, grad, square_avg, alpha, eps, lr
                ):
                    # The native pass runs on one core; torch's chunks split over the threads and were
                    # faster at two (docs/speed-2026-12-15/bench_pixels_cnn_native.txt).
                    out = param.new_empty(self.chunk_elements)  # reused by every chunk
                    for p, g, s in zip(
                        *(t.view(-1).split(self.chunk_elements) for t in (param, grad, square_avg)),
                        strict=True,
                    ):
                        self._update(p, g, s, alpha, eps, lr, out=out[: len(s)])
            if steps:
                th._foreach_add_(steps, 1)  # torch's per-parameter step counts, in one call
            if small[0]:
                flat = self._views.of(index, small[0], self.state)
                if flat is not None:  # one pass of each kernel over all of them
                    flat["step"].add_(1)
                    if self._native_update(flat["param"], flat["grad"], flat["square_avg"], alpha, eps, lr):
                        if (
                            len(self.param_groups) == 1
                            and not steps
                            and len(small[0]) == len(group["params"])
                        ):
                            self._plan = (group["params"], flat)
                        continue
                    out = self._denominators.get(index)
                    if out is None or out.shape != flat["param"].shape:
                        out = self._denominators[index] = th.empty_like(flat["param"])
                    self._update(flat["param"], flat["grad"], flat["square_avg"], alpha, eps, lr, out=out)
                else:
                    th._foreach_add_(small[3], 1)
                    self._update_small(*small[:3], alpha=alpha, eps=eps, lr=lr)

    def _planned_update(self) -> bool:
        """The update as one native pass over the flat buffer the last one used, where nothing it
        covers has changed (the group, every gradient, the state, every tensor's address); False
        otherwise, and :meth:`update` then goes the long way. Saves the per-tensor bookkeeping:
        about a tenth of the paper network's update."""
        if self._plan is None:
            return False
        params, flat = self._plan
        groups, state = self.param_groups, self.state
        if len(groups) != 1 or groups[0]["params"] is not params:
            return False
        if any(p.grad is None or p not in state for p in params):
            return False
        if self._views.of(0, params, state) is not flat:  # a tensor was replaced
            return False
        group = groups[0]
        # The buffers passed the native kernel's checks when the plan was made, and are the same.
        if not self._native_update(
            flat["param"], flat["grad"], flat["square_avg"], group["alpha"], group["eps"], group["lr"], False
        ):
            return False
        flat["step"].add_(1)
        return True

    @staticmethod
    def _update_small(
        params: list[th.Tensor],
        grads: list[th.Tensor],
        square_avgs: list[th.Tensor],
        *,
        alpha: float,
        eps: float,
        lr: float,
    ) -> None:
        """The same arithmetic for the tensors below chunk size, as one list operation per step of it.

        torch's list ("foreach") kernels run each tensor through the same element-wise kernels on
        CPU, so the result is bit-identical; the saving is some forty Python-level calls per step
        for the paper's 8-tensor network. The denominators (at most chunk_elements each) are small.
        """
        th._foreach_mul_(square_avgs, alpha)
        th._foreach_addcmul_(square_avgs, grads, grads, value=1 - alpha)
        floors = {zero_safe_root(t.dtype, eps) for t in square_avgs}
        floor = floors.pop() if len(floors) == 1 else None
        if floor is not None:
            denominators = th._foreach_clamp_min(square_avgs, floor)
            th._foreach_sqrt_(denominators)
        else:
            denominators = th._foreach_sqrt(square_avgs)
        th._foreach_add_(denominators, eps)
        th._foreach_addcdiv_(params, grads, denominators, value=-lr)


def compilable_step(optimizer: th.optim.Optimizer) -> Callable[[], Any]:
    """The update to hand to torch.compile: torch's own ``step`` (ChunkedRMSprop's chunks undone).

    Compiled, torch's RMSprop fuses into one pass per parameter with no temporaries, which is what
    the chunks buy in eager mode; the chunked loop's views and ``out=`` buffers would only give
    Dynamo more to trace.
    """
    if isinstance(optimizer, ChunkedRMSprop):
        return functools.partial(th.optim.RMSprop.step, optimizer)
    return optimizer.step


class FlatAdam(FlatStep, th.optim.Adam):  # type: ignore[misc]  # step: see FlatStep
    """torch's Adam (and AMSGrad), each parameter group updated as one flat buffer per kind.

    torch's CPU Adam updates tensor by tensor, some ten kernel calls each: for the paper's PPO
    actor and critic (six tensors each, stepped up to 160 times per 400-step epoch) that call
    overhead is most of the update. Here parameters, gradients, both moments (and AMSGrad's
    maximum) and the step counts are slices of one buffer per kind (:class:`FlatViews`), and the
    update runs torch's single-tensor arithmetic once over each buffer: the same per-element
    operations, so the same bits (tested). The second moment's root is taken at the zero-safe floor
    (:func:`zero_safe_root`) while enough of it is below that floor: dead ReLU units keep it at
    exactly 0, where torch's CPU square root is several times slower (bench_step_parts), but where
    there are none the floor's extra pass costs more than it saves. Options outside plain
    Adam/AMSGrad (weight decay, maximize, capturable, differentiable, fused, complex parameters) run
    torch's own step.
    """

    def __init__(self, params: Any, *args: Any, **kwargs: Any) -> None:
        super().__init__(params, *args, **kwargs)
        self._setup()

    def __setstate__(self, state: dict[str, Any]) -> None:  # a copy starts with fresh views
        super().__setstate__(state)  # type: ignore[no-untyped-call]  # torch leaves it untyped
        self._setup()

    root_plan_every = 256
    """Steps between two counts of a group's second moments below the zero-safe floor (one pass
    over them): units die slowly, and the count only picks which of two equal computations runs."""

    floor_share = 0.02
    """The share of second moments below the floor (exact zeros, denormals) above which the floored
    root is the faster: bench/bench_step_parts.py (root_costs)."""

    def _setup(self) -> None:
        self._floored: dict[int, bool] = {}  # group -> take the floored root (from the last count)
        self._views: dict[bool, FlatViews] = {
            amsgrad: FlatViews(("exp_avg", "exp_avg_sq", "step", *(("max_exp_avg_sq",) if amsgrad else ())))
            for amsgrad in (False, True)
        }

    def _plain(self) -> bool:
        options = ("maximize", "capturable", "differentiable", "fused", "decoupled_weight_decay")
        for group in self.param_groups:
            if any(group.get(name) for name in options) or group["weight_decay"] != 0:
                return False
            if isinstance(group["lr"], th.Tensor):
                return False
        return True

    @th.no_grad()
    def update(self) -> None:
        """The update :meth:`step` makes, without torch's profiling wrapper and hooks (see
        :func:`~custom_policies.flat.lean_step`)."""
        if not self._plain():
            self._torch_step()
            return
        groups = []
        for index, group in enumerate(self.param_groups):
            params = [p for p in group["params"] if p.grad is not None]
            if not params:
                continue
            if any(p.is_complex() for p in params):
                self._torch_step()
                return
            for param in params:
                state = self.state[param]
                if not state:  # as torch's _init_group
                    state["step"] = th.tensor(0.0, dtype=_get_scalar_dtype())
                    state["exp_avg"] = th.zeros_like(param, memory_format=th.preserve_format)
                    state["exp_avg_sq"] = th.zeros_like(param, memory_format=th.preserve_format)
                    if group["amsgrad"]:
                        state["max_exp_avg_sq"] = th.zeros_like(param, memory_format=th.preserve_format)
            flat = self._views[bool(group["amsgrad"])].of(index, params, self.state)
            if flat is None:
                self._torch_step()
                return
            groups.append((index, group, flat))
        for index, group, flat in groups:
            self._update_flat(index, group, flat)

    def _root(self, index: int, step: float, second: th.Tensor, floor: float | None) -> th.Tensor:
        """torch's ``second.sqrt()``, or the root of max(second, floor), which gives the same
        denominator (:func:`zero_safe_root`), where the floor exists, on the CPU, while more than
        :attr:`floor_share` of the values lie below it (counted at the group's first step here and
        every :attr:`root_plan_every` of its steps)."""
        if floor is None or second.device.type != "cpu":
            return second.sqrt()
        if index not in self._floored or int(step) % self.root_plan_every == 1:
            self._floored[index] = int((second < floor).sum()) > self.floor_share * second.numel()
        return th.clamp_min(second, floor).sqrt_() if self._floored[index] else second.sqrt()

    def _update_flat(self, index: int, group: dict[str, Any], flat: dict[str, th.Tensor]) -> None:
        """torch's _single_tensor_adam for one tensor (not capturable, not differentiable)."""
        beta1, beta2 = group["betas"]
        param, grad, exp_avg, exp_avg_sq = flat["param"], flat["grad"], flat["exp_avg"], flat["exp_avg_sq"]
        flat["step"].add_(1)
        exp_avg.lerp_(grad, 1 - beta1)
        exp_avg_sq.mul_(beta2).addcmul_(grad, grad, value=1 - beta2)
        step = float(flat["step"][0])
        bias_correction1 = 1 - beta1**step
        bias_correction2 = 1 - beta2**step
        step_size = group["lr"] / bias_correction1
        bias_correction2_sqrt = bias_correction2**0.5
        second = exp_avg_sq
        if group["amsgrad"]:
            second = flat["max_exp_avg_sq"]
            th.maximum(second, exp_avg_sq, out=second)
        # torch's root of the second moment, at the zero-safe floor where that gives the same bits
        floor = zero_safe_root(second.dtype, group["eps"], 1 / bias_correction2_sqrt)
        root = self._root(index, step, second, floor)
        denom = (root / bias_correction2_sqrt).add_(group["eps"])
        param.addcdiv_(exp_avg, denom, value=-step_size)


def flat_counterpart(optimizer_class: type[th.optim.Optimizer]) -> type[th.optim.Optimizer]:
    """:class:`FlatAdam` for torch's Adam, else the class itself: what every algorithm the harness
    builds runs. The harness's own (PaperDQN, PaperPPO) keep their gradients in place; SB3's and
    sb3-contrib's drop them at each ``zero_grad()``, and FlatAdam copies the fresh ones into its
    gradient buffer (one call) before its update: the same bits as torch's Adam either way."""
    return FlatAdam if optimizer_class is th.optim.Adam else optimizer_class
