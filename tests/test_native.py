"""The native RMSprop kernel: torch's arithmetic bit for bit, and torch's kernels where it cannot run."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import torch as th

from custom_policies.speed import native
from custom_policies.speed.lean import flushed_denormals
from custom_policies.speed.native import RMSpropHyper, torch_rmsprop
from custom_policies.speed.rmsprop import ChunkedRMSprop

ROOT = Path(__file__).resolve().parent.parent
HAS_COMPILER = shutil.which(os.environ.get("CC") or "cc") is not None


@pytest.mark.skipif(not HAS_COMPILER, reason="no C compiler: the fallback test covers this machine")
@pytest.mark.parametrize("flush", [False, True])
@pytest.mark.parametrize("floor", [th.finfo(th.float32).tiny, None])
def test_native_rmsprop_is_torchs_kernels_bit_for_bit(flush, floor):
    """Sizes around torch's 2048-element blocks and vector widths; dead units (zero square
    averages), gradients whose squares underflow, large ones; flushed denormals or not."""
    assert native.available()
    generator = th.Generator().manual_seed(1)
    for size in (1, 15, 2048, 2049, 150_466):
        param = th.randn(size, generator=generator)
        grad = th.randn(size, generator=generator) * th.logspace(-25, 3, size)
        grad[::5] = 0
        square_avg = th.rand(size, generator=generator) * th.logspace(-40, 2, size)
        square_avg[::9] = 0
        ours = [t.clone() for t in (param, grad, square_avg)]
        theirs = [t.clone() for t in (param, grad, square_avg)]
        with flushed_denormals(flush):
            for _ in range(4):
                assert native.rmsprop_update(
                    *ours, RMSpropHyper(alpha=0.95, eps=0.01, lr=2.5e-4, floor=floor)
                )
                torch_rmsprop(*theirs, RMSpropHyper(alpha=0.95, eps=0.01, lr=2.5e-4, floor=floor))
        assert th.equal(ours[0], theirs[0]) and th.equal(ours[2], theirs[2])


def test_native_kernel_refuses_what_it_does_not_cover():
    """Non-contiguous, float64 or mismatched tensors are left to torch's kernels, untouched."""
    param, grad, square_avg = th.ones(8, 2), th.ones(8, 2), th.zeros(8, 2)
    hyper = RMSpropHyper(0.95, 0.01, 1e-3, None)
    assert not native.rmsprop_update(param.t(), grad.t(), square_avg.t(), hyper)
    assert not native.rmsprop_update(param.double(), grad.double(), square_avg.double(), hyper)
    assert not native.rmsprop_update(param, grad[:4], square_avg, hyper)
    assert th.equal(param, th.ones(8, 2)) and th.equal(square_avg, th.zeros(8, 2))


FALLBACK_SCRIPT = """
import warnings
import torch as th
from custom_policies.speed import native
from custom_policies.speed.rmsprop import ChunkedRMSprop
start = th.randn(3000, generator=th.Generator().manual_seed(0))
ours, torchs = th.nn.Parameter(start.clone()), th.nn.Parameter(start.clone())
chunked = ChunkedRMSprop([ours], lr=1e-3, alpha=0.95, eps=0.01)
plain = th.optim.RMSprop([torchs], lr=1e-3, alpha=0.95, eps=0.01)
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    for seed in range(5):
        grad = th.randn(3000, generator=th.Generator().manual_seed(seed + 1))
        for param, optimizer in ((ours, chunked), (torchs, plain)):
            param.grad = grad.clone()
            optimizer.step()
print(native.available(), th.equal(ours.data, torchs.data))
ours_warnings = [str(w.message) for w in caught if "native RMSprop kernel" in str(w.message)]
print(len(ours_warnings), *ours_warnings)
"""


@pytest.mark.slow
@pytest.mark.parametrize("setting", ["no compiler", "HARNESS_SPEED_OFF=native"])
def test_without_the_native_kernel_torchs_kernels_give_the_same_result(tmp_path, setting):
    """No C compiler: one warning line that says why, then torch's kernels (torch's RMSprop, bit for
    bit). HARNESS_SPEED_OFF=native: the same, without a warning; nothing is built."""
    cache = tmp_path / "cache"
    extra = (
        {"CC": str(tmp_path / "no-compiler")} if setting == "no compiler" else {"HARNESS_SPEED_OFF": "native"}
    )
    env = {**os.environ, "HARNESS_NATIVE_CACHE": str(cache), **extra}
    done = subprocess.run(
        [sys.executable, "-c", FALLBACK_SCRIPT],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    available, warned = done.stdout.strip().splitlines()
    assert available == "False True"
    if setting == "no compiler":
        assert warned.startswith("1 ") and "no C compiler" in warned and "same results" in warned
        assert "\n" not in warned
    else:
        assert warned == "0"
    assert not cache.exists()


@pytest.mark.slow
@pytest.mark.skipif(not HAS_COMPILER, reason="no C compiler: the fallback test covers this machine")
def test_native_library_is_built_once_into_the_cache(tmp_path):
    """A fresh cache gets one library; a second process loads it without building again."""
    env = {**os.environ, "HARNESS_NATIVE_CACHE": str(tmp_path)}
    probe = "from custom_policies.speed import native; print(native.available())"
    times = []
    for _ in range(2):
        done = subprocess.run(
            [sys.executable, "-c", probe], cwd=ROOT, env=env, capture_output=True, text=True
        )
        assert done.stdout.strip() == "True", done.stderr[-2000:]
        times.append([p.stat().st_mtime_ns for p in tmp_path.iterdir()])
    assert len(times[0]) == 1 and times[0] == times[1]  # one file, not rebuilt
    assert next(tmp_path.iterdir()).name.startswith("rmsprop-")


@pytest.mark.skipif(not HAS_COMPILER, reason="no C compiler: the fallback test covers this machine")
def test_flat_update_takes_the_planned_native_path_also_after_a_gradient_is_replaced():
    """The paper network's tensors: after the first update the next ones go straight to the native
    pass; a gradient replaced by a new tensor (not written in place) is copied into the flat buffer
    and becomes its view again, so that update is planned too; torch's RMSprop bit for bit
    throughout."""
    generator = th.Generator().manual_seed(0)
    shapes = [(512, 4), (512,), (256, 512), (256,), (64, 256), (64,), (2, 64), (2,)]
    starts = [th.randn(*s, generator=generator) for s in shapes]
    ours = [th.nn.Parameter(t.clone()) for t in starts]
    torchs = [th.nn.Parameter(t.clone()) for t in starts]
    kwargs = {"lr": 2.5e-4, "alpha": 0.95, "eps": 0.01}
    flat, reference = ChunkedRMSprop(ours, **kwargs), th.optim.RMSprop(torchs, **kwargs)
    planned = []
    for step in range(12):
        grads = [th.randn(*s, generator=generator) for s in shapes]
        for params in (ours, torchs):
            for param, grad in zip(params, grads, strict=True):
                if param.grad is None or step == 6:
                    param.grad = grad.clone()  # step 6: a new tensor, outside the flat buffer
                else:
                    param.grad.copy_(grad)
        planned.append(flat._planned_update() if flat._plan is not None else None)
        if not planned[-1]:
            flat.step()
        reference.step()
    assert planned == [None, *[True] * 11]
    assert len({p.grad.untyped_storage().data_ptr() for p in ours}) == 1  # views of one buffer again
    for ours_param, torchs_param in zip(ours, torchs, strict=True):
        assert th.equal(ours_param, torchs_param)
        assert th.equal(flat.state[ours_param]["square_avg"], reference.state[torchs_param]["square_avg"])
        assert float(flat.state[ours_param]["step"]) == 12
