"""The optimizers behind the YAML names: torch's arithmetic, bit for bit, in fewer passes.

ChunkedRMSprop: for the paper's 134M-parameter CNN, torch's RMSprop allocates temporaries the size of
the dense layer at every step; updating in cache-sized chunks, in place, removes them, and the
small tensors of a dense network go through torch's list kernels in one call each. With
``fuse_large``, each large tensor's update is instead one torch.compile'd loop (a single pass over
parameter, gradient and square average, at memory speed): equal to torch's within fp32 rounding
(fused multiply-adds), not bit for bit.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

import torch as th

from custom_policies.compiled import CompiledStep, compile_available


class ChunkedRMSprop(th.optim.RMSprop):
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
        """torch's RMSprop arithmetic (no momentum, not centered), the denominator written to ``out``."""
        square_avg.mul_(alpha).addcmul_(grad, grad, value=1 - alpha)
        param.addcdiv_(grad, th.sqrt(square_avg, out=out).add_(eps), value=-lr)

    # torch types Optimizer.step with overloads (closure None -> None, a closure -> float) that one
    # signature cannot restate; this is torch's RMSprop.step signature.
    @th.no_grad()
    def step(self, closure: Callable[[], float] | None = None) -> float | None:  # type: ignore[override]
        if not self._plain():
            return super().step(closure)
        loss = None
        if closure is not None:
            with th.enable_grad():
                loss = closure()
        for group in self.param_groups:
            lr, alpha, eps = group["lr"], group["alpha"], group["eps"]
            small: tuple[list[th.Tensor], list[th.Tensor], list[th.Tensor]] = ([], [], [])
            for param in group["params"]:
                if param.grad is None:
                    continue
                state = self.state[param]
                if not state:
                    state["step"] = th.tensor(0.0)
                    state["square_avg"] = th.zeros_like(param, memory_format=th.preserve_format)
                state["step"] += 1
                grad, square_avg = param.grad, state["square_avg"]
                if param.numel() <= self.chunk_elements:  # updated together below
                    for bucket, tensor in zip(small, (param, grad, square_avg), strict=True):
                        bucket.append(tensor)
                elif not (param.is_contiguous() and grad.is_contiguous() and square_avg.is_contiguous()):
                    self._update(param, grad, square_avg, alpha, eps, lr, out=None)  # e.g. channels_last
                elif self._fused.enabled and compile_available():
                    self._fused(param, grad, square_avg, alpha, eps, lr)
                else:
                    out = param.new_empty(self.chunk_elements)  # reused by every chunk
                    for p, g, s in zip(
                        *(t.view(-1).split(self.chunk_elements) for t in (param, grad, square_avg)),
                        strict=True,
                    ):
                        self._update(p, g, s, alpha, eps, lr, out=out[: len(s)])
            if small[0]:
                self._update_small(*small, alpha=alpha, eps=eps, lr=lr)
        return loss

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
