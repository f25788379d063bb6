"""ChunkedRMSprop: torch's RMSprop, bit for bit, without half-gigabyte temporaries.

For the paper's 134M-parameter CNN, torch's RMSprop allocates temporaries the size of the dense
layer at every step; updating in cache-sized chunks, in place, removes them.
"""

from __future__ import annotations

from collections.abc import Callable

import torch as th


class ChunkedRMSprop(th.optim.RMSprop):
    """torch's RMSprop, with big contiguous tensors updated in cache-sized chunks, in place.

    Same arithmetic, element by element, as torch's own update (so the results are bit-identical),
    but each chunk's square average, denominator and parameter stay in cache, and no temporary the
    size of the 134M-weight layer is allocated. Options other than lr/alpha/eps fall back to torch.
    """

    chunk_elements = 1 << 18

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
            for param in group["params"]:
                if param.grad is None:
                    continue
                state = self.state[param]
                if not state:
                    state["step"] = th.tensor(0.0)
                    state["square_avg"] = th.zeros_like(param, memory_format=th.preserve_format)
                state["step"] += 1
                grad, square_avg = param.grad, state["square_avg"]
                tensors = (param, grad, square_avg)
                if not all(t.is_contiguous() for t in tensors):  # e.g. channels_last conv weights
                    self._update(param, grad, square_avg, alpha, eps, lr, out=None)
                    continue
                out = param.new_empty(min(self.chunk_elements, param.numel()))  # reused by every chunk
                for p, g, s in zip(*(t.view(-1).split(self.chunk_elements) for t in tensors), strict=True):
                    self._update(p, g, s, alpha, eps, lr, out=out[: len(s)])
        return loss
