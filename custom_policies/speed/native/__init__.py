"""Native element-wise kernels: small C loops, compiled once per machine and called through ctypes.

An optimizer update of a small network is a handful of element-wise torch kernels, each one pass
over memory; for the paper's 4-512-256-64-2 network the six passes of RMSprop are about a fifth of
a DQN gradient step on this project's CPUs, because the step's working set (weights, target
weights, gradients, optimizer state) is larger than the core's cache. ``rmsprop.c`` does the same
arithmetic in one pass.

The library is built with the system's C compiler (``$CC``, else ``cc``) at its first use and kept
in ``$HARNESS_NATIVE_CACHE`` (default ``~/.cache/cartpole-harness/native``) under a name that hashes
the source, the flags, the compiler's file (path, size, modification time) and the CPU's feature
flags, so another machine or compiler builds its own. torch's CPU square root is not sqrtf: where
torch is built with MKL it is MKL's vector routine (``vmsSqrt``, within an ulp, not always
correctly rounded), so the kernel calls that same routine from torch's library, the way torch
calls it. Before its first use in a process the kernel's results are compared with torch's own
kernels, bit for bit, on values that take every branch; it is used only where they agree. Where no
compiler runs, the build fails or the check disagrees, :func:`rmsprop_update` returns False after
one warning line, and the caller runs torch's kernels: the same results, slower.
``HARNESS_SPEED_OFF=native`` turns the kernels off (:mod:`custom_policies.speed`).
"""

from __future__ import annotations

import ctypes
import functools
import hashlib
import os
import platform
import shutil
import subprocess
import tempfile
import warnings
from dataclasses import dataclass
from pathlib import Path

import torch as th

from custom_policies import speed

SOURCE = Path(__file__).with_name("rmsprop.c")
FLAGS = ("-O3", "-march=native", "-mprefer-vector-width=512", "-ffp-contract=off", "-fno-math-errno")
_FLOAT = ctypes.c_float


def cache_dir() -> Path:
    """Where built libraries are kept (``$HARNESS_NATIVE_CACHE``, else under ``~/.cache``)."""
    configured = os.environ.get("HARNESS_NATIVE_CACHE")
    return Path(configured) if configured else Path.home() / ".cache" / "cartpole-harness" / "native"


def _cpu_flags() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith(("flags", "Features")):
                return line
    except OSError:
        pass
    return platform.processor()


def _build() -> ctypes.CDLL:
    """The compiled library, built into the cache where it is not there yet (raises on failure)."""
    compiler = os.environ.get("CC") or "cc"
    found = shutil.which(compiler)
    if found is None:
        raise OSError(f"no C compiler {compiler!r} on PATH (set CC)")
    # The compiler by its resolved file, not by running it: a process that finds the library built
    # starts no subprocess (one that a Ctrl-C to the process group could interrupt).
    binary = Path(found).resolve()
    stat = binary.stat()
    identity = f"{binary} {stat.st_size} {stat.st_mtime_ns}"
    key = hashlib.sha256(
        "\n".join([SOURCE.read_text(), " ".join(FLAGS), identity, platform.machine(), _cpu_flags()]).encode()
    ).hexdigest()[:16]
    target = cache_dir() / f"rmsprop-{key}.so"
    if not target.exists():
        target.parent.mkdir(parents=True, exist_ok=True)
        # Built beside the target and renamed into place: parallel workers never load a partial file.
        with tempfile.TemporaryDirectory(dir=target.parent) as tmp:
            built = Path(tmp) / target.name
            command = [compiler, *FLAGS, "-shared", "-fPIC", str(SOURCE), "-o", str(built), "-lm"]
            done = subprocess.run(command, capture_output=True, text=True, check=False)
            if done.returncode != 0:
                last = (done.stderr.strip().splitlines() or [f"exit status {done.returncode}"])[-1]
                raise OSError(f"{compiler} failed: {last}")
            os.replace(built, target)
    library = ctypes.CDLL(str(target))
    library.rmsprop_update.restype = None
    library.rmsprop_update.argtypes = [
        *[ctypes.c_void_p] * 3,
        ctypes.c_ssize_t,
        *[_FLOAT] * 5,
        ctypes.c_int,
        ctypes.c_void_p,
        ctypes.c_longlong,
    ]
    return library


# MKL's mode flags as torch's vml.h passes them: VML_HA | VML_FTZDAZ_OFF | VML_ERRMODE_IGNORE.
MKL_SQRT_MODE = 0x2 | 0x140000 | 0x100


def _square_roots() -> list[tuple[int | None, int]]:
    """The square roots torch may take, most likely first: MKL's ``vmsSqrt`` from torch's own
    library (its address and mode), then the C library's sqrtf (None)."""
    found: list[tuple[int | None, int]] = []
    for name in ("libtorch_cpu.so", "libtorch_cpu.dylib"):
        path = Path(th.__file__).parent / "lib" / name
        if path.exists():
            try:
                address = ctypes.cast(ctypes.CDLL(str(path)).vmsSqrt, ctypes.c_void_p).value
            except (OSError, AttributeError):
                continue
            found.append((address, MKL_SQRT_MODE))
    return [*found, (None, 0)]


@dataclass(frozen=True)
class RMSpropHyper:
    """One RMSprop update's settings: the decay ``alpha``, ``eps``, ``lr``, and ``floor``: the square
    root is taken of max(v, floor) (None: of v; ``rmsprop.zero_safe_root`` says where that is exact)."""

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
    """torch's RMSprop arithmetic (no momentum, not centered) with torch's kernels: what the native
    kernel must equal; the denominator is written to ``out`` where given."""
    square_avg.mul_(hyper.alpha).addcmul_(grad, grad, value=1 - hyper.alpha)
    if hyper.floor is not None:
        denominator = th.clamp_min(square_avg, hyper.floor, out=out).sqrt_()
    else:
        denominator = th.sqrt(square_avg, out=out)
    param.addcdiv_(grad, denominator.add_(hyper.eps), value=-hyper.lr)


def _agrees(library: ctypes.CDLL, root: tuple[int | None, int]) -> bool:
    """The native update equals torch's bit for bit, with and without the floor, on values with
    zeros, tiny and large gradients and a tail that is not a multiple of any vector width."""
    generator = th.Generator().manual_seed(0)
    size = 3 * 2048 + 1027
    grad = th.randn(size, generator=generator) * th.logspace(-20, 2, size)
    grad[::13] = 0
    square_avg = th.rand(size, generator=generator) * th.logspace(-30, 1, size)
    square_avg[::7] = 0
    param = th.randn(size, generator=generator)
    for floor in (th.finfo(th.float32).tiny, None):
        for eps in (0.01, 1e-8):
            ours = [t.clone() for t in (param, grad, square_avg)]
            theirs = [t.clone() for t in (param, grad, square_avg)]
            hyper = RMSpropHyper(alpha=0.95, eps=eps, lr=2.5e-4, floor=floor)
            for _ in range(3):
                _call(library, root, ours[0], ours[1], ours[2], hyper)
                torch_rmsprop(theirs[0], theirs[1], theirs[2], hyper)
            if not all(th.equal(a, b) for a, b in zip(ours, theirs, strict=True)):
                return False
    return True


def _call(
    library: ctypes.CDLL,
    root: tuple[int | None, int],
    param: th.Tensor,
    grad: th.Tensor,
    square_avg: th.Tensor,
    hyper: RMSpropHyper,
) -> None:
    library.rmsprop_update(
        param.data_ptr(),
        grad.data_ptr(),
        square_avg.data_ptr(),
        param.numel(),
        hyper.alpha,
        1 - hyper.alpha,  # rounded to float32 as torch rounds addcmul's value
        hyper.eps,
        -float(hyper.lr),
        hyper.floor or 0.0,
        hyper.floor is not None,
        *root,
    )


@functools.cache
def _library() -> tuple[ctypes.CDLL, tuple[int | None, int]] | None:
    """The built library and the square root with which it equals torch, or None (one warning)."""
    if not speed.enabled("native"):
        return None
    try:
        library = _build()
        for root in _square_roots():
            if _agrees(library, root):
                return library, root
        why = "its results differ from torch's kernels on this machine"
    except OSError as error:  # no compiler, a failed build, a library that does not load
        why = str(error)
    warnings.warn(
        f"native RMSprop kernel not used ({why}): torch's kernels run instead, same results, slower",
        RuntimeWarning,
        stacklevel=3,
    )
    return None


def available() -> bool:
    """Whether the native kernels run in this process (built, loaded and checked)."""
    return _library() is not None


def rmsprop_update(
    param: th.Tensor,
    grad: th.Tensor,
    square_avg: th.Tensor,
    hyper: RMSpropHyper,
    check: bool = True,
) -> bool:
    """:func:`torch_rmsprop` in one native pass, in place; False (nothing done) where the kernel is
    unavailable or the tensors are not contiguous float32 CPU tensors of one size.

    Runs in the calling thread, so torch's denormal flushing (``set_flush_denormal``) applies.

    :param check: False skips the tensor checks, for tensors that passed them before and are the
        same tensors (the caller checked their addresses): an optimizer's flat buffers, every step.
    """
    found = _library()
    tensors = (param, grad, square_avg)
    if found is None or (
        check
        and not all(
            t.dtype == th.float32
            and t.device.type == "cpu"
            and t.is_contiguous()
            and t.numel() == param.numel()
            for t in tensors
        )
    ):
        return False
    _call(*found, param, grad, square_avg, hyper)
    return True
