"""The lean paths around SB3's loop: skipped mode switches, short and batched greedy actions, denormal
flushing, the lean replay buffer, and algo.compile with its eager fallback."""

from __future__ import annotations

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
from stable_baselines3.common.policies import BasePolicy

from custom_policies.dqn.buffers import LeanReplayBuffer
from custom_policies.speed.lean import FlushesDenormals, flushed_denormals, mode_matters
from harness.config.experiment import load_experiment
from harness.core.errors import HarnessError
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


@pytest.mark.slow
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


@pytest.mark.slow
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
    """custom_policies.speed.greedy: the test's and evaluations' actions equal ``model.predict``'s (SB3's
    own path) on random observations one at a time, whether given alone or batched, after some
    learning; the short path is taken exactly for plain MLP policies."""
    from custom_policies.speed.greedy import greedy_actions
    from harness.envs.episodes import greedy_predictor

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
    from custom_policies.speed.greedy import greedy_scores, sure_argmax
    from harness.envs.episodes import greedy_predictor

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

    from harness.envs.episodes import held_out_seeds, run_episodes
    from harness.envs.make import make_env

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
