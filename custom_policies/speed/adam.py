"""FlatAdam, what torch's Adam runs as in every algorithm the harness builds: each parameter group
updated as one flat buffer per kind, torch's arithmetic bit for bit (``flat_counterpart``).

Gain over torch's fused Adam: 1.11-1.51 on the DQN and PPO rows' training (the table in
:mod:`custom_policies.speed`); off: ``HARNESS_SPEED_OFF=flat``.
"""

from __future__ import annotations

from typing import Any

import torch as th
from torch.optim.optimizer import _get_scalar_dtype

from custom_policies.speed.flat import FlatStep, FlatViews, zero_safe_root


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
        :func:`~custom_policies.speed.flat.lean_step`)."""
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
