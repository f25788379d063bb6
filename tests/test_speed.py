"""The lean paths (issue 12): same numbers as SB3's formulation, and algo.compile with its fallback."""

from __future__ import annotations

import copy
import functools
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
import torch as th
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.policies import ActorCriticPolicy, BasePolicy

from custom_policies.dqn.buffers import LeanReplayBuffer
from custom_policies.flat import FlatViews, clip_grad_norm
from custom_policies.lean import FlushesDenormals, flushed_denormals, mode_matters
from custom_policies.optimizers import ChunkedRMSprop, FlatAdam, zero_safe_root
from custom_policies.ppo.policies import LeanActorCritic
from harness.config import load_experiment
from harness.errors import HarnessError
from harness.reproduce import ReproduceSettings, matrix
from tests.conftest import build

ROOT = Path(__file__).resolve().parent.parent


def test_short_predict_path_gives_sb3s_actions():
    model = build("ddqn-initial", "policy.net_arch=[32, 32]")
    policy = model.policy
    observations = np.random.default_rng(0).normal(size=(64, 4)).astype(np.float32)
    ours, _ = policy.predict(observations, deterministic=True)
    sb3s, _ = BasePolicy.predict(policy, observations, deterministic=True)  # SB3's own path
    assert ours.shape == sb3s.shape == (64,) and ours.dtype == sb3s.dtype
    assert np.array_equal(ours, sb3s) and len(set(ours.tolist())) == 2
    single, _ = policy.predict(observations[0], deterministic=True)  # unbatched: SB3's path
    assert single.shape == () and single == sb3s[0]


def test_mode_switch_is_skipped_only_when_nothing_changes():
    model = build("ppo")
    policy = model.policy
    assert not mode_matters(policy)  # Linear, Tanh, SB3's extractors: no module reads its mode
    policy.set_training_mode(False)
    assert all(m.training for m in policy.modules())  # skipped: nothing would change
    # PPO's categorical distribution is torch's, without argument checks
    distribution = policy.get_distribution(th.zeros(3, 4)).distribution
    assert isinstance(distribution, th.distributions.Categorical) and not distribution._validate_args

    with_dropout = build("ppo").policy
    with_dropout.mlp_extractor.policy_net.append(th.nn.Dropout(0.5))
    assert mode_matters(with_dropout)
    with_dropout.set_training_mode(False)
    assert not any(m.training for m in with_dropout.modules())
    with_dropout.set_training_mode(True)
    assert all(m.training for m in with_dropout.modules())

    class Undeclared(th.nn.Module):  # a class that does not say its forward ignores the mode
        pass

    q_policy = build("ddqn-initial").policy
    assert not mode_matters(q_policy)
    q_policy.q_net.add_module("extra", Undeclared())
    assert mode_matters(q_policy)


@pytest.mark.parametrize(
    ("experiment", "overrides"),
    [
        ("dqn-initial", ()),  # online target, keras_mse, RMSprop
        ("ddqn-initial", ()),  # double
        ("dqn-v2", ()),  # five hidden layers, Adam
        ("ddqn-initial", ("algo.loss=mse",)),
        ("ddqn-initial", ("algo.loss=huber", "algo.target_mode=double")),
        ("dqn-initial", ("method=dqn-target", "algo.target_update_interval=500")),  # SB3's max over Q'
        # SB3's DQN loss with a clip that binds (dqn-zoo clips at 10): Huber, a target network
        ("dqn-initial", ("method=dqn-target", "algo.loss=huber", "algo.max_grad_norm=0.05")),
        # SB3's target rule: max over a target network
    ],
)
def test_written_out_backward_is_autogradss_bit_for_bit(experiment, overrides):
    """The dense path's parameters after 300 gradient steps equal autograd's exactly."""
    params, used = [], []
    for dense in (True, False):
        model = build(experiment, "policy.net_arch=[64, 32]", "algo.learning_starts=200", *overrides)
        if not dense:
            model._dense = None  # decided: autograd
        model.learn(500)
        used.append(model._dense is not None)
        params.append(th.nn.utils.parameters_to_vector(model.policy.parameters()).detach())
    assert used == [True, False]
    assert th.equal(params[0], params[1])


@pytest.mark.parametrize(
    ("experiment", "overrides"),
    [
        ("cnn-dqn", ("env.downsample=8",)),  # the paper's CNN on 30x75 frames, online target, bf16 convs
        ("cnn-dqn", ("env.downsample=8", "algo.precision=fp32", "algo.channels_last=false")),
        ("cnn-dqn-stack", ("algo.max_grad_norm=null",)),  # NatureCNN, double, a target network, Huber
        ("cnn-dqn-stack", ()),  # the same with its gradient-norm clip at 10
    ],
)
def test_written_out_head_after_a_cnn_is_autograds_bit_for_bit(experiment, overrides):
    """A CNN's dense head written out (the CNN's backward by autograd): parameters after 40 gradient
    steps equal autograd's for the whole network exactly, and so do the episodes."""
    params, used, scores = [], [], []
    for dense in (True, False):
        model = build(
            experiment, "policy.net_arch=[32]", "algo.learning_starts=60", "algo.buffer_size=200", *overrides
        )
        if not dense:
            model._dense = None  # decided: autograd
        model.learn(100)
        used.append(model._dense is not None)
        params.append(th.cat([p.detach().reshape(-1) for p in model.q_net.parameters()]))  # channels_last
        scores.append([info["r"] for info in model.ep_info_buffer])
    assert used == [True, False]
    assert th.equal(params[0], params[1])
    assert scores[0] == scores[1] and len(scores[0]) > 1


def test_compiled_step_trains_and_learns_the_same_loss_scale():
    """algo.compile: the compiled loss and update run (no fallback) and give eager's loss to rounding."""
    losses = {}
    for flag in ("false", "true"):
        model = build("ddqn-initial", "policy.net_arch=[32, 32]", f"algo.compile={flag}")
        model.learn(1300)
        loss_step, update = model._steps
        assert loss_step.compiled == update.compiled == (flag == "true")
        losses[flag] = model.logger.name_to_value["train/loss"]
    assert np.isfinite(losses["true"]) and losses["true"] > 0
    assert abs(losses["true"] - losses["false"]) <= 0.05 * abs(losses["false"]) + 1e-6


def test_compile_falls_back_to_eager_with_one_warning_line(tmp_path):
    """No working C++ compiler (CXX points nowhere, an empty Inductor cache): one warning, then eager."""
    script = textwrap.dedent(
        """
        import warnings
        warnings.simplefilter("always")
        from tests.conftest import build
        model = build("ddqn-initial", "policy.net_arch=[16]", "algo.compile=true")
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            model.learn(1100)
        loss_step, update = model._steps
        ours = [str(w.message) for w in caught if "torch.compile failed" in str(w.message)]
        print(len(ours), loss_step.compiled, update.compiled, model.logger.name_to_value["train/loss"] > 0)
        print(ours[0])
        """
    )
    env = {**os.environ, "CXX": str(tmp_path / "no-compiler"), "TORCHINDUCTOR_CACHE_DIR": str(tmp_path / "c")}
    done = subprocess.run(
        [sys.executable, "-c", script], cwd=ROOT, env=env, capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr[-3000:]
    counts, message = done.stdout.strip().splitlines()[-2:]
    assert counts == "1 False False True"
    assert "running eagerly" in message and "algo.compile: false" in message and "\n" not in message


def test_reproduce_set_reaches_every_job_and_is_validated():
    jobs = matrix(ReproduceSettings(seeds=2, only=("dqn-initial",), overrides=("algo.compile=true",)))
    assert [job.overrides for job in jobs] == [("algo.compile=true",)] * 2
    assert load_experiment("dqn-initial", jobs[0].overrides).algo["compile"] is True


FUSED_SCRIPT = """
import warnings
import torch as th
from custom_policies.optimizers import ChunkedRMSprop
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


# One experiment per algorithm class with algo.flush_denormal (the DQN family), budgets shrunk.
FLUSHING = {
    "ddqn-initial": ("policy.net_arch=[16]",),  # PaperDQN
    "dqn-zoo": ("algo.learning_starts=10", "algo.train_freq=8", "algo.gradient_steps=2"),  # SB3 DQN
    "qrdqn-zoo": ("algo.learning_starts=10", "algo.train_freq=8", "algo.gradient_steps=2"),  # QR-DQN
}


@pytest.mark.parametrize("experiment", FLUSHING)
def test_denormals_are_flushed_while_an_algorithm_learns_and_only_then(experiment):
    """``algo.flush_denormal`` (FlushesDenormals) on each DQN-family class: flushed inside learn with
    true, torch's default with false, and restored after either; the actor-critic classes lack it."""
    denormal = th.tensor(1e-39)
    assert float(denormal * 1.0) != 0.0
    with flushed_denormals():
        assert float(denormal * 1.0) == 0.0  # read as zero (DAZ)
    assert float(denormal * 1.0) != 0.0

    class Probe(BaseCallback):
        flushed: list[bool] = []

        def _on_step(self) -> bool:
            self.flushed.append(float(denormal * 1.0) == 0.0)
            return True

    for flag, expected in (("true", True), ("false", False)):
        Probe.flushed = []
        model = build(experiment, *FLUSHING[experiment], f"algo.flush_denormal={flag}")
        assert isinstance(model, FlushesDenormals) and model.flush_denormal is expected
        model.learn(64, callback=Probe())
        assert Probe.flushed and set(Probe.flushed) == {expected}
        assert float(denormal * 1.0) != 0.0  # restored after learn
    for other in ("ppo", "ppo-zoo", "trpo-zoo"):  # torch's default arithmetic, and no such key
        assert not isinstance(build(other), FlushesDenormals)
        with pytest.raises(HarnessError, match="flush_denormal"):
            build(other, "algo.flush_denormal=true")


def test_lean_replay_buffer_samples_sb3s_batches_without_sharing_its_arrays():
    model = build("ddqn-initial", "policy.net_arch=[16]", "algo.learning_starts=400")
    model.learn(300)
    lean = model.replay_buffer
    assert isinstance(lean, LeanReplayBuffer)
    lean.timeouts[::3] = lean.dones[::3]  # some episode ends are time limits: their dones are masked
    sb3s = ReplayBuffer(lean.buffer_size, lean.observation_space, lean.action_space, device="cpu")
    for name in ("observations", "next_observations", "actions", "rewards", "dones", "timeouts"):
        setattr(sb3s, name, getattr(lean, name).copy())
    sb3s.pos, sb3s.full = lean.pos, lean.full
    batches, after = [], []
    for buffer in (lean, sb3s):
        np.random.seed(7)  # SB3 samples indices from numpy's global generator
        batches.append(buffer.sample(256))  # most of the 300 stored: masked and unmasked dones
        after.append(np.random.random())  # and leaves it where SB3 does
    assert after[0] == after[1]
    for ours, theirs in zip(*batches, strict=True):
        if ours is not None:
            assert ours.dtype == theirs.dtype and th.equal(ours, theirs)
    before = batches[0].observations.clone()
    lean.observations[:] = 123.0  # the batch does not alias the buffer
    assert th.equal(batches[0].observations, before)


@pytest.mark.parametrize("experiment", ["ppo", "ppo-tuned"])
def test_lean_actor_critic_forward_is_sb3s_bit_for_bit(experiment):
    """Actions (the same multinomial draws), values and log-probabilities equal SB3's forward."""
    policy = build(experiment).policy
    observations = th.as_tensor(np.random.default_rng(1).normal(size=(64, 4)).astype(np.float32))
    for deterministic in (False, True):
        results = []
        for forward in (policy.forward, functools.partial(ActorCriticPolicy.forward, policy)):
            th.manual_seed(3)
            with th.no_grad():
                results.append(forward(observations, deterministic=deterministic))
        for ours, sb3s in zip(*results, strict=True):
            assert ours.shape == sb3s.shape and ours.dtype == sb3s.dtype and th.equal(ours, sb3s)
    assert isinstance(policy._lean, LeanActorCritic)
    assert len(set(results[0][0].tolist())) == 2  # both actions occur
    assert LeanActorCritic.of(build("cnn-ppo").policy) is None  # images: SB3's own path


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
    """custom_policies.flat.clip_grad_norm gives torch's clip_grad_norm_'s norm and gradients exactly,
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
    monkeypatch.setattr("harness.build.flat_counterpart", lambda optimizer_class: optimizer_class)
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


def test_denormals_are_flushed_only_with_one_torch_thread():
    denormal = th.tensor(1e-39)
    threads = th.get_num_threads()
    try:
        th.set_num_threads(2)
        with flushed_denormals():  # the worker threads would keep denormals: nothing changes
            assert float(denormal * 1.0) != 0.0
        th.set_num_threads(1)
        with flushed_denormals(), flushed_denormals():
            pass
        with flushed_denormals():
            with flushed_denormals():
                assert float(denormal * 1.0) == 0.0
            assert float(denormal * 1.0) == 0.0  # the outer block still flushes
        assert float(denormal * 1.0) != 0.0
    finally:
        th.set_num_threads(threads)


def test_the_harness_algorithms_train_and_save_without_importing_dynamo(tmp_path):
    """torch wraps Optimizer.add_param_group, zero_grad and state_dict in a lazy torch._dynamo import
    (1.4 s of a process's start); the flat optimizers skip it, so PaperPPO and PaperDQN runs, saved
    and reloaded, never import it. SB3's own torch Adam still does (the check sees that)."""
    script = textwrap.dedent(
        f"""
        import sys
        from pathlib import Path
        from harness.config import load_experiment
        from harness.safe_load import load_model
        from harness.train import train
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


def test_dense_backward_writes_autogradss_bits_into_gradient_views_at_any_offset():
    """MKL's product rounds otherwise into an output not aligned as a fresh tensor: gradient views of
    one flat buffer that start after a 1- or 2-element bias still get autograd's bits."""
    from custom_policies.dense import dense_backward

    generator = th.Generator().manual_seed(0)
    layers = [th.nn.Linear(4, 64), th.nn.Linear(64, 64), th.nn.Linear(64, 1)]
    obs = th.randn(400, 4, generator=generator)
    grad = th.randn(400, 1, generator=generator)
    out, inputs = obs, []
    for index, layer in enumerate(layers):
        inputs.append(out)
        out = th.addmm(layer.bias, out, layer.weight.t())
        out = th.tanh(out) if index < len(layers) - 1 else out
    out.backward(grad)
    autograds = [t.grad.clone() for layer in layers for t in (layer.weight, layer.bias)]
    tensors = [t for layer in layers for t in (layer.weight, layer.bias)]
    for offset in (0, 1, 2, 3):
        buffer = th.zeros(offset + sum(t.numel() for t in tensors))
        start = offset
        for tensor in tensors:
            tensor.grad = buffer[start : start + tensor.numel()].view_as(tensor)
            start += tensor.numel()
        with th.no_grad():
            dense_backward(layers, grad, [t.detach() for t in inputs], "tanh")
        assert all(th.equal(t.grad, g) for t, g in zip(tensors, autograds, strict=True)), offset
        assert tensors[0].grad.untyped_storage().data_ptr() == buffer.untyped_storage().data_ptr()


@pytest.mark.parametrize(
    "overrides", [(), ("policy.activation=relu",), ("policy.net_arch={pi: [8], vf: [32, 16, 8]}",)]
)
def test_ppo_critics_written_out_gradients_are_autogradss_bit_for_bit(overrides):
    """LeanActorCritic.value_loss_and_grad: the loss and every critic gradient equal autograd's
    through SB3's predict_values, for tanh and ReLU critics of any depth."""
    policy = build("ppo", *overrides).policy
    lean = policy.lean()
    assert isinstance(lean, LeanActorCritic) and lean.critic_activation in ("tanh", "relu")
    rng = np.random.default_rng(2)
    obs = th.as_tensor(rng.normal(size=(400, 4)).astype(np.float32))
    returns = th.as_tensor(rng.normal(scale=30.0, size=400).astype(np.float32))
    critic = policy.critic_parameters()
    expected = th.nn.functional.mse_loss(policy.predict_values(obs).flatten(), returns)
    expected.backward()
    autograds = [p.grad.clone() for p in critic]
    for p in critic:
        p.grad.fill_(7.0)  # overwritten, not accumulated
    loss = lean.value_loss_and_grad(obs, returns)
    assert th.equal(loss, expected.detach())
    assert all(th.equal(p.grad, g) for p, g in zip(critic, autograds, strict=True))
    # SB3's PPO: vf_coef * F.mse_loss(returns, values), the arguments the other way round
    for p in critic:
        p.grad = None
    sb3s = th.nn.functional.mse_loss(returns, policy.predict_values(obs).flatten())
    (0.3 * sb3s).backward()
    unscaled, autograds = autograds, [p.grad.clone() for p in critic]
    assert not any(th.equal(g, u) for g, u in zip(autograds, unscaled, strict=True))
    assert th.equal(lean.value_loss_and_grad(obs, returns, scale=0.3), sb3s.detach())
    assert all(th.equal(p.grad, g) for p, g in zip(critic, autograds, strict=True))


@pytest.mark.parametrize(
    "overrides", [(), ("policy.activation=relu",), ("policy.net_arch={pi: [32, 16, 8], vf: [8]}",)]
)
@pytest.mark.parametrize("old", ["the same policy", "drifted"])
def test_ppo_actors_written_out_gradients_are_autogradss_bit_for_bit(overrides, old):
    """LeanActorCritic.clip_loss_and_grad: PPO's clipped loss and every actor gradient equal
    autograd's through PaperPPO._actor_loss; ratios at 1 (every term a tie of the min), inside
    and outside the clip range."""
    model = build("ppo", *overrides)
    lean = model.policy.lean()
    assert isinstance(lean, LeanActorCritic) and lean.actor_activation in ("tanh", "relu")
    rng = np.random.default_rng(4)
    obs = th.as_tensor(rng.normal(size=(400, 4)).astype(np.float32))
    actions = th.as_tensor(rng.integers(0, 2, size=400))
    advantages = th.as_tensor(rng.normal(size=400).astype(np.float32))
    with th.no_grad():
        old_log_prob = lean.log_prob(obs, actions)
    if old == "drifted":
        old_log_prob = old_log_prob + th.as_tensor(rng.normal(scale=0.3, size=400).astype(np.float32))
    actor = model.policy.actor_parameters()
    expected = model._actor_loss(lean.log_prob(obs, actions), advantages, old_log_prob, 0.2)
    expected.backward()
    autograds = [p.grad.clone() for p in actor]
    for p in actor:
        p.grad.fill_(7.0)  # overwritten, not accumulated
    loss = lean.clip_loss_and_grad(lean.actor_pass(obs, actions), old_log_prob, advantages, 0.2)
    assert th.equal(loss, expected.detach())
    assert all(th.equal(p.grad, g) for p, g in zip(actor, autograds, strict=True))
    if old == "drifted":
        ratio = th.exp(lean.actor_pass(obs, actions).log_prob - old_log_prob)
        assert ((ratio < 0.8) | (ratio > 1.2)).any() and ((ratio > 0.8) & (ratio < 1.2)).any()


EARLY = ("algo.learning_starts=100", "algo.train_freq=4", "algo.gradient_steps=1")  # the zoo's DQNs learn


@pytest.mark.parametrize(
    ("experiment", "overrides", "lean"),
    [
        ("dqn-zoo", EARLY, True),  # SB3's DQN
        ("qrdqn-zoo", EARLY, True),  # sb3-contrib's QR-DQN, 10 quantiles
        ("ppo-sb3", (), True),  # SB3's PPO
        ("trpo-zoo", (), True),  # sb3-contrib's TRPO
        ("ppo", (), True),  # the harness's PaperPPO: SB3's _predict on its policy
        ("ddqn-initial", (), True),  # the harness's PaperQPolicy
        ("dueling-initial", (), False),  # a dueling head: predict's own path
    ],
)
def test_greedy_short_path_gives_predicts_actions_bit_for_bit(experiment, overrides, lean):
    """custom_policies.greedy: the test's and evaluations' actions equal ``model.predict``'s (SB3's
    own path) on random observations one at a time, whether given alone or batched, after some
    learning; the short path is taken exactly for plain MLP policies."""
    from custom_policies.greedy import greedy_actions
    from harness.episodes import greedy_predictor

    model = build(experiment, "policy.net_arch=[32, 32]", *overrides)
    model.learn(600)
    th.manual_seed(0)
    with th.no_grad():  # weights far from the start, whatever 600 steps learned: both actions chosen
        for param in model.policy.parameters():
            param.add_(th.randn_like(param))
    assert (greedy_actions(model.policy) is not None) == lean
    predict = greedy_predictor(model)
    rng = np.random.default_rng(0)
    for rows in (1, 7, 256):
        observations = (rng.normal(size=(rows, 4)) * [1.0, 2.0, 0.1, 2.0]).astype(np.float32)
        ours = predict(observations)
        sb3s = np.concatenate(
            [BasePolicy.predict(model.policy, row[None], deterministic=True)[0] for row in observations]
        )
        assert ours.shape == sb3s.shape == (rows,) and ours.dtype == sb3s.dtype
        assert np.array_equal(ours, sb3s)
    assert len(set(predict(observations).tolist())) == 2  # a real choice between the actions


@pytest.mark.parametrize("experiment", ["ppo-sb3", "ddqn-initial", "dueling-initial", "qrdqn-zoo"])
def test_batched_greedy_actions_decide_near_ties_one_row_at_a_time(experiment):
    """A batch's rows whose two best scores are within rounding of a tie are flagged and decided
    alone, so the batch gives each row's own greedy action; the other rows come from one forward."""
    from custom_policies.greedy import greedy_scores, sure_argmax
    from harness.episodes import greedy_predictor

    model = build(experiment, "policy.net_arch=[32, 32]")
    policy = model.policy
    names = {"ppo-sb3": "action_net", "dueling-initial": "q_net.advantage_head", "qrdqn-zoo": "quantile_net"}
    layer = policy.get_submodule(names.get(experiment, "q_net"))  # the actions' scores come from it
    if not isinstance(layer, th.nn.Linear):
        layer = [m for m in layer.modules() if isinstance(m, th.nn.Linear)][-1]
    observations = (np.random.default_rng(3).normal(size=(300, 4)) * [1.0, 2.0, 0.1, 2.0]).astype(np.float32)
    scores = greedy_scores(model.policy)
    assert scores is not None
    for near_ties in (False, True):
        if near_ties:  # each action's score within about 1e-7 of the one before
            with th.no_grad():  # the layer's rows are (quantile,) action
                weight, bias = layer.weight.view(-1, 2, layer.in_features), layer.bias.view(-1, 2)
                weight[:, 1] = weight[:, 0] * (1 + 1e-7)
                bias[:, 1] = bias[:, 0]
        one_at_a_time = np.concatenate(
            [BasePolicy.predict(model.policy, row[None], deterministic=True)[0] for row in observations]
        )
        unsure = sure_argmax(scores(th.as_tensor(observations)))[1]
        assert len(unsure) == len(observations) if near_ties else len(unsure) < len(observations) // 10
        assert np.array_equal(greedy_predictor(model)(observations), one_at_a_time)
    assert sure_argmax(th.tensor([[1.0, float("nan")], [2.0, 1.0]]))[1] == [0]


def test_greedy_episodes_on_the_bare_env_score_as_sb3s_vecenv_and_predict():
    """run_episodes steps a state env itself, with the short predict: the same scores, seed by seed,
    as SB3's one-env DummyVecEnv with ``model.predict`` (the loop it replaced), one at a time and
    batched."""
    import dataclasses

    from stable_baselines3.common.vec_env import DummyVecEnv

    from harness.envs import make_env
    from harness.episodes import held_out_seeds, run_episodes

    model = build("ppo-sb3", "policy.net_arch=[32, 32]")
    model.learn(1500)
    config = load_experiment("ppo-sb3")
    seeds = held_out_seeds(12)
    reference = []
    for seed in seeds:
        env = DummyVecEnv([lambda: make_env(config)])
        env.seed(seed)
        obs, steps, done = env.reset(), 0, False
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, _, dones, _ = env.step(action)
            steps, done = steps + 1, bool(dones[0])
        reference.append(steps)
    assert len(set(reference)) > 3  # episodes of many lengths
    assert run_episodes(model, config, seeds) == reference
    assert run_episodes(model, dataclasses.replace(config, test_batch=5), seeds) == reference
