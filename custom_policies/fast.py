"""Speed for big convolutional Q-networks: a precision setting, an in-place RMSprop, a steady heap.

The paper's CNN has 134M parameters and sees 120 x 300 frames; in plain fp32 one batch-32 gradient
step takes seconds on a 2-core CPU. bf16 autocast uses the CPU's AMX (or a GPU's tensor cores),
channels_last keeps oneDNN's convolutions and pooling in their fast layout, and the two helpers
below remove the half-gigabyte temporaries that otherwise page-fault anew at every step.
"""

from __future__ import annotations

import contextlib
import ctypes
import sys
from collections.abc import Callable

import torch as th

PRECISIONS: tuple[str, ...] = ("fp32", "bf16", "auto")


def _cpu_has_fast_bf16() -> bool:
    """AMX tiles or AVX512-BF16: bf16 matmuls and convolutions run faster than fp32 ones."""
    checks = ("_is_amx_tile_supported", "_is_avx512_bf16_supported")
    return any(getattr(th.cpu, name, lambda: False)() for name in checks)


def resolve_precision(precision: str, device: th.device) -> th.dtype | None:
    """The autocast dtype for ``precision`` on ``device``: None means plain fp32.

    ``auto`` picks bf16 where the hardware runs it natively (a CUDA GPU with bf16, a CPU with AMX or
    AVX512-BF16), else fp32.
    """
    if precision not in PRECISIONS:
        raise ValueError(f"precision must be one of {PRECISIONS}, got {precision!r}")
    if precision == "fp32":
        return None
    if precision == "bf16":
        return th.bfloat16
    if device.type == "cuda":
        return th.bfloat16 if th.cuda.is_bf16_supported() else None
    return th.bfloat16 if device.type == "cpu" and _cpu_has_fast_bf16() else None


def autocast(device: th.device, dtype: th.dtype | None) -> contextlib.AbstractContextManager:
    """``torch.autocast`` to ``dtype`` on ``device``, or a no-op context for fp32."""
    if dtype is None:
        return contextlib.nullcontext()
    return th.autocast(device.type, dtype=dtype)


def keep_freed_memory() -> bool:
    """Tell glibc to serve large blocks from the heap and keep freed ones (no mmap, no trim).

    Without this every batch's multi-hundred-MB activations and optimizer temporaries are fresh
    mmaps, and first-touch page faults cost more than the arithmetic. The heap then stays at its
    peak size. Returns False where glibc's mallopt is not available (other C libraries, macOS).
    """
    if not sys.platform.startswith("linux"):
        return False
    try:
        mallopt: Callable[[int, int], int] = ctypes.CDLL("libc.so.6").mallopt
    except (OSError, AttributeError):
        return False
    m_trim_threshold, m_mmap_max = -1, -4
    return bool(mallopt(m_mmap_max, 0)) and bool(mallopt(m_trim_threshold, 2**62))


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
