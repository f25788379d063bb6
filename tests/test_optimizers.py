"""The flat optimizers (FlatAdam, ChunkedRMSprop) and the gradient-norm clip: torch's arithmetic bit for
bit, through reloads, replaced tensors and fallbacks; and the harness's algorithms without torch's
Dynamo import."""

from __future__ import annotations

import copy
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
import torch as th

from custom_policies.speed.adam import FlatAdam
from custom_policies.speed.flat import FlatViews, clip_grad_norm, zero_safe_root
from custom_policies.speed.lean import flushed_denormals
from custom_policies.speed.rmsprop import ChunkedRMSprop
from tests.conftest import build

ROOT = Path(__file__).resolve().parent.parent


FUSED_SCRIPT = """
import warnings
import torch as th
from custom_policies.speed.rmsprop import ChunkedRMSprop
size = 2 * ChunkedRMSprop.chunk_elements + 123  # above chunk size: the fused (or chunked) path
start = th.randn(size, generator=th.Generator().manual_seed(0))
grads = [th.randn(size, generator=th.Generator().manual_seed(i)) * 1e-2 for i in range(1, 21)]
ours, torchs = th.nn.Parameter(start.clone()), th.nn.Parameter(start.clone())
fused = ChunkedRMSprop([ours], lr=2.5e-4, alpha=0.95, eps=0.01, fuse_large=True)
plain = th.optim.RMSprop([torchs], lr=2.5e-4, alpha=0.95, eps=0.01)
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    for grad in grads:
        for param, optimizer in ((ours, fused), (torchs, plain)):
            param.grad = grad.clone()
            optimizer.step()
ours_sq, torchs_sq = fused.state[ours]["square_avg"], plain.state[torchs]["square_avg"]
print(fused._fused.compiled, th.equal(ours.data, torchs.data), th.equal(ours_sq, torchs_sq))
print(float((ours.data - torchs.data).abs().max()), float(((ours_sq - torchs_sq) / torchs_sq).abs().max()))
ours_warnings = [str(w.message) for w in caught if "torch.compile failed" in str(w.message)]
print(len(ours_warnings), *ours_warnings)
"""


@pytest.mark.slow
def test_fused_rmsprop_equals_torchs_within_fp32_rounding_and_falls_back_to_the_exact_chunks(tmp_path):
    """fuse_large: one compiled pass per large tensor, torch's RMSprop to fp32 rounding over 20 steps;
    without a C++ compiler, one warning naming the switch, then the chunks, torch's bit for bit."""
    runs = {}
    for label, extra in (("compiled", {}), ("no compiler", {"CXX": str(tmp_path / "no-compiler")})):
        env = {**os.environ, "TORCHINDUCTOR_CACHE_DIR": str(tmp_path / label), **extra}
        done = subprocess.run(
            [sys.executable, "-c", FUSED_SCRIPT],
            cwd=ROOT,
            env=env,
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert done.returncode == 0, done.stderr[-3000:]
        runs[label] = done.stdout.strip().splitlines()
    compiled, differences, warned = runs["compiled"]
    assert compiled == "True False False" and warned == "0"  # compiled, and not torch's bit for bit ...
    param_diff, square_rel = map(float, differences.split())
    assert 0 < param_diff < 1e-6 and square_rel < 1e-6  # ... but within fp32 rounding (|param| ~ 1)
    compiled, _, warned = runs["no compiler"]
    assert compiled == "False True True"  # the first step ran the whole-tensor pass eagerly, then chunks
    assert warned.startswith("1 ") and "policy.optimizer_kwargs.fuse_large: false" in warned


@pytest.mark.parametrize("flush", [False, True])
@pytest.mark.parametrize("eps", [0.01, 1e-12])  # 1e-12: too small for the zero-safe root, plain sqrt
def test_flat_rmsprop_is_torchs_bit_for_bit_with_dead_units_and_after_a_reload(flush, eps):
    """The paper network's tensors updated as one flat group (zeros kept out of sqrt) equal torch's
    RMSprop exactly: with dead units (square averages of exactly 0), gradients so small that their
    squares underflow, denormals flushed or not, and after a state dict replaced the flat views."""
    generator = th.Generator().manual_seed(0)
    shapes = [(512, 4), (512,), (256, 512), (256,), (64, 256), (64,), (2, 64), (2,)]
    starts = [th.randn(*s, generator=generator) for s in shapes]
    starts[2][:, :7] = 0  # where the gradients are tiny: each update shows in the last bit
    ours = [th.nn.Parameter(t.clone()) for t in starts]
    torchs = [th.nn.Parameter(t.clone()) for t in starts]
    kwargs = {"lr": 2.5e-4, "alpha": 0.95, "eps": eps}
    flat, reference = ChunkedRMSprop(ours, **kwargs), th.optim.RMSprop(torchs, **kwargs)
    with flushed_denormals(flush):
        for step in range(40):
            grads = [th.randn(*s, generator=generator) for s in shapes]
            grads[0][:100] = 0  # dead units: their square averages stay exactly 0
            grads[2][:, :7] *= 1e-21  # squares below float32's smallest normal
            for params, optimizer in ((ours, flat), (torchs, reference)):
                for param, grad in zip(params, grads, strict=True):
                    if param.grad is None:
                        param.grad = grad.clone()
                    else:
                        param.grad.copy_(grad)  # in place, as the training loops write them
                optimizer.step()
            if step == 20:  # a reload replaces the state's tensors: the flat views are rebuilt
                flat.load_state_dict(reference.state_dict())
    storages = {p.untyped_storage().data_ptr() for p in ours}
    assert len(storages) == 1  # the parameters are views of one flat buffer
    for ours_param, torchs_param in zip(ours, torchs, strict=True):
        assert th.equal(ours_param, torchs_param)
        ours_state, torchs_state = flat.state[ours_param], reference.state[torchs_param]
        assert th.equal(ours_state["square_avg"], torchs_state["square_avg"])
        assert float(ours_state["step"]) == float(torchs_state["step"]) == 40
    assert (flat.state[ours[0]]["square_avg"][:100] == 0).all()


@pytest.mark.parametrize("amsgrad", [False, True])
@pytest.mark.parametrize(
    "eps, betas, flush, dead",
    [
        (1e-7, (0.9, 0.999), False, True),
        (1e-8, (0.9, 0.9999), True, True),  # torch's default eps, a slow second moment, flushed
        (1e-30, (0.9, 0.999), False, True),  # too small for the zero-safe root: torch's plain sqrt
        (1e-7, (0.9, 0.999), False, False),  # no dead units: torch's plain sqrt is the faster
    ],
)
def test_flat_adam_is_torchs_bit_for_bit_in_place_replaced_and_reloaded(amsgrad, eps, betas, flush, dead):
    """FlatAdam equals torch's Adam exactly: gradients written in place (the flat path), gradients
    replaced by new tensors (the views rebuilt), a state dict loaded from torch's optimizer; with
    dead units (second moments of exactly 0, whose root FlatAdam then takes at the zero-safe floor)
    and gradients whose squares underflow, denormals flushed or not, and without them."""
    generator = th.Generator().manual_seed(0)
    shapes = [(64, 4), (64,), (64, 64), (64,), (2, 64), (2,)]
    starts = [th.randn(*s, generator=generator) for s in shapes]
    starts[2][20:30] = 0  # where the gradients are tiny: each update shows in full
    ours = [th.nn.Parameter(t.clone()) for t in starts]
    torchs = [th.nn.Parameter(t.clone()) for t in starts]
    kwargs = {"lr": 3e-4, "eps": eps, "betas": betas, "amsgrad": amsgrad}
    flat, reference = FlatAdam(ours, **kwargs), th.optim.Adam(torchs, **kwargs)
    with flushed_denormals(flush):
        for step in range(30):
            grads = [th.randn(*s, generator=generator) * (0.1 if step % 7 else 3.0) for s in shapes]
            if dead:
                grads[2][:20] = 0  # dead units: their second moments stay exactly 0
                grads[2][20:30] *= 1e-21  # squares below float32's smallest normal
            for params, optimizer in ((ours, flat), (torchs, reference)):
                for param, grad in zip(params, grads, strict=True):
                    if param.grad is None or step % 10 == 5:  # a fresh gradient tensor now and then
                        param.grad = grad.clone()
                    else:
                        param.grad.copy_(grad)
                optimizer.step()
            if step == 17:
                flat.load_state_dict(reference.state_dict())
    assert len({p.untyped_storage().data_ptr() for p in ours}) == 1  # one flat buffer
    for ours_param, torchs_param in zip(ours, torchs, strict=True):
        assert th.equal(ours_param, torchs_param)
        for name, value in reference.state[torchs_param].items():
            assert th.equal(flat.state[ours_param][name], value), name
    assert (flat.state[ours[2]]["exp_avg_sq"][:20] == 0).all() == dead
    assert (zero_safe_root(th.float32, eps, 1 / (1 - betas[1]) ** 0.5) is None) == (eps < 1e-20)
    assert flat._floored.get(0, False) == (dead and eps > 1e-20)  # the floored root ran


@pytest.mark.parametrize("scale", [0.01, 100.0])  # clipping off, clipping on
def test_clip_grad_norm_is_torchs_bit_for_bit(scale):
    """custom_policies.speed.flat.clip_grad_norm gives torch's clip_grad_norm_'s norm and gradients exactly,
    with a parameter without gradient; gradients of mixed dtypes take torch's own function."""
    generator = th.Generator().manual_seed(3)
    shapes = [(256, 4), (256,), (256, 256), (256,), (2, 256), (2,)]
    twins = [[th.nn.Parameter(th.randn(*s, generator=generator)) for s in shapes] for _ in range(2)]
    for index, shape in enumerate(shapes):
        grad = th.randn(*shape, generator=generator) * scale
        for params in twins:
            params[index].grad = None if index == 3 else grad.clone()
    ours, torchs = clip_grad_norm(twins[0], 10.0), th.nn.utils.clip_grad_norm_(twins[1], 10.0)
    assert th.equal(ours, torchs) and (float(ours) > 10.0) == (scale > 1)
    for mine, theirs in zip(*twins, strict=True):
        assert (mine.grad is None and theirs.grad is None) or th.equal(mine.grad, theirs.grad)
    mixed = [th.nn.Parameter(th.ones(3)), th.nn.Parameter(th.ones(3, dtype=th.float64))]
    for param in mixed:
        param.grad = th.full_like(param, 10.0)
    assert float(clip_grad_norm(mixed, 1.0)) == pytest.approx(600**0.5)
    assert float(th.linalg.vector_norm(mixed[1].grad)) == pytest.approx(1.0 / 2**0.5, rel=1e-5)


@pytest.mark.parametrize(
    "experiment, overrides, steps",
    [
        # sb3-contrib's own QRDQN.train (a tanh network: LeanQRDQN writes out ReLU ones only, in place)
        (
            "qrdqn-zoo",
            (
                "algo.learning_starts=100",
                "algo.train_freq=16",
                "algo.gradient_steps=8",
                "policy.activation=tanh",
            ),
            600,
        ),
        # SB3's own PPO.train (an entropy bonus: LeanPPO writes out the update without one, in place)
        ("ppo-sb3", ("algo.n_steps=64", "algo.batch_size=32", "algo.n_epochs=3", "algo.ent_coef=0.01"), 256),
        ("trpo-zoo", ("algo.n_steps=64", "algo.batch_size=64", "algo.n_critic_updates=3"), 256),
    ],
)
def test_sb3_algorithms_learn_torchs_adam_bits_with_flat_adam(experiment, overrides, steps, monkeypatch):
    """SB3's and sb3-contrib's algorithms drop their gradients at each zero_grad(); FlatAdam copies the
    fresh ones into its buffer, and a short run ends with the same weights as with torch's Adam."""
    copies: list[bool] = []
    real_copy = FlatViews._copy_fresh_gradients

    def counted(*args: object) -> bool:
        copies.append(real_copy(*args))  # type: ignore[arg-type]
        return copies[-1]

    monkeypatch.setattr(FlatViews, "_copy_fresh_gradients", staticmethod(counted))
    ours = build(experiment, *overrides)  # each model built, then trained: SB3 seeds the global RNGs
    start = copy.deepcopy(ours.policy.state_dict())
    ours.learn(steps)
    assert len(copies) > 5 and all(copies)  # each step after the first copied the fresh gradients
    stepped = [p for p in ours.policy.parameters() if p.grad is not None]
    assert stepped and len({p.untyped_storage().data_ptr() for p in stepped}) == 1  # one flat buffer
    monkeypatch.setattr("harness.training.build.flat_counterpart", lambda optimizer_class: optimizer_class)
    torchs = build(experiment, *overrides)
    torchs.learn(steps)
    assert type(ours.policy.optimizer) is FlatAdam and type(torchs.policy.optimizer) is th.optim.Adam
    mine, theirs = ours.policy.state_dict(), torchs.policy.state_dict()
    assert mine.keys() == theirs.keys()
    assert all(th.equal(mine[name], theirs[name]) for name in mine)
    assert any(not th.equal(mine[name], start[name]) for name in mine)  # it did learn


def test_flat_optimizers_fall_back_to_torch_copy_and_take_any_dtype():
    """Where the tensors cannot be one buffer (a channels_last convolution, a parameter whose first
    gradient comes later) FlatAdam and ChunkedRMSprop run torch's step, once, hooks once; a deep
    copy keeps working; float64 parameters get torch's float64 arithmetic."""
    generator = th.Generator().manual_seed(1)
    for make, reference_class, kwargs in (
        (FlatAdam, th.optim.Adam, {"lr": 1e-3, "eps": 1e-7}),
        (ChunkedRMSprop, th.optim.RMSprop, {"lr": 1e-3, "alpha": 0.95, "eps": 0.01}),
    ):
        for dtype in (th.float32, th.float64):
            conv = th.randn(8, 4, 3, 3, generator=generator, dtype=dtype).to(memory_format=th.channels_last)
            starts = [conv, th.randn(8, generator=generator, dtype=dtype), th.randn(5, 3, dtype=dtype)]
            ours = [th.nn.Parameter(t.clone(memory_format=th.preserve_format)) for t in starts]
            torchs = [th.nn.Parameter(t.clone(memory_format=th.preserve_format)) for t in starts]
            optimizer, reference = make(ours, **kwargs), reference_class(torchs, **kwargs)
            calls = []
            optimizer.register_step_pre_hook(lambda *_, calls=calls: calls.append(1))
            for step in range(12):
                grads = [th.randn(t.shape, generator=generator, dtype=dtype) for t in starts]
                grads[1][:3] = 0  # zeros in the square averages
                for params, opt in ((ours, optimizer), (torchs, reference)):
                    for index, (param, grad) in enumerate(zip(params, grads, strict=True)):
                        if index == 2 and step < 4:
                            continue  # no gradient yet: unequal step counts later
                        param.grad = grad.clone(memory_format=th.preserve_format)
                    opt.step()
                if step == 6:
                    copied = copy.deepcopy(optimizer)  # torch pickles state and groups only
                    copied.step()
            assert len(calls) == 12  # each step's hooks ran once
            for a, b in zip(ours, torchs, strict=True):
                assert a.dtype == dtype and th.equal(a, b), (make.__name__, dtype)


@pytest.mark.slow
def test_the_harness_algorithms_train_and_save_without_importing_dynamo(tmp_path):
    """torch wraps Optimizer.add_param_group, zero_grad and state_dict in a lazy torch._dynamo import
    (1.4 s of a process's start); the flat optimizers skip it, so PaperPPO and PaperDQN runs, saved
    and reloaded, never import it. SB3's own torch Adam still does (the check sees that)."""
    script = textwrap.dedent(
        f"""
        import sys
        from pathlib import Path
        from harness.config.experiment import load_experiment
        from harness.training.safe_load import load_model
        from harness.training.train import train
        for name, steps in (("ppo", 800), ("ddqn-initial", 600), ("dqn-v2", 600)):
            config = load_experiment(name, [f"budget.timesteps={{steps}}", "budget.episodes=null"])
            run = train(config, 0, Path({str(tmp_path)!r}) / name, progress_bar=False)
            load_model(config, run / "model.zip")
            assert "torch._dynamo" not in sys.modules, name
        import torch
        torch.optim.Adam([torch.zeros(1, requires_grad=True)])
        assert "torch._dynamo" in sys.modules
        print("ok")
        """
    )
    env = {**os.environ, "SDL_VIDEODRIVER": "dummy"}
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, env=env, check=False
    )
    assert done.returncode == 0 and done.stdout.strip() == "ok", done.stderr[-2000:]


def test_optimizer_bookkeeping_without_dynamo_is_torchs():
    """FlatAdam's zero_grad, state_dict and load_state_dict (torch's methods without the Dynamo
    wrapper) leave the same state as torch's Adam's."""
    th.manual_seed(0)
    params = [th.randn(5, 3, requires_grad=True), th.randn(3, requires_grad=True)]
    twins = [p.detach().clone().requires_grad_(True) for p in params]
    ours, torchs = FlatAdam(params, lr=1e-2), th.optim.Adam(twins, lr=1e-2)
    for _ in range(3):
        for group in (params, twins):
            sum((p**2).sum() for p in group).backward()
        ours.step()
        torchs.step()
        ours.zero_grad(set_to_none=False)
        torchs.zero_grad(set_to_none=False)
    assert all(p.grad is not None and not p.grad.any() for p in params)
    mine, theirs = ours.state_dict(), torchs.state_dict()
    assert mine["param_groups"] == theirs["param_groups"]
    for key in theirs["state"]:
        for name, value in theirs["state"][key].items():
            assert th.equal(mine["state"][key][name], value)
    ours.load_state_dict(theirs)
    assert th.equal(ours.state[params[0]]["exp_avg"], torchs.state[twins[0]]["exp_avg"])
