"""Precision for convolutional Q-networks: which autocast dtype ``fp32 | bf16 | auto`` means here.

The paper's CNN has 134M parameters and sees 120 x 300 frames; bf16 autocast uses the CPU's AMX
(or a GPU's tensor cores) for its convolutions, while the dense layers stay fp32.
"""

from __future__ import annotations

from typing import Literal, get_args

import torch as th

Precision = Literal["fp32", "bf16", "auto"]
PRECISIONS: tuple[str, ...] = get_args(Precision)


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
