"""Shared fixtures: real SB3 models on real CartPole, built from the project's own experiment YAMLs."""

from __future__ import annotations

import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
# Ray on loopback only: the driver then connects to 127.0.0.1, not this machine's outward address
# (read when ray is first imported, so it is set before any test imports it).
os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")

import pytest
import torch as th
from stable_baselines3.common.logger import Logger

from harness.config.experiment import load_experiment
from harness.envs.make import make_vec_env
from harness.training.build import build_model

th.set_num_threads(1)  # small networks: one thread is fastest and leaves the other core to subprocesses


@pytest.fixture(autouse=True)
def one_torch_thread():
    """Each test starts on one torch thread: an in-process ``run_study`` with one job gives its worker
    both cores (harness.execution.pool.threads_per_worker), which otherwise lasted into the tests after it
    (the
    denormal-flushing test, which flushes only with one thread, then failed when run after them)."""
    th.set_num_threads(1)
    yield


def build(experiment: str, *overrides: str, seed: int = 0):
    """A model of ``experiment`` (with ``--set`` style overrides) on its vectorised env."""
    config = load_experiment(experiment, overrides)
    model = build_model(config, make_vec_env(config, seed), seed)
    model.set_logger(Logger(folder=None, output_formats=[]))
    return model


@pytest.fixture
def small_dqn():
    """A paper DQN with a small network, so tests run fast; the settings under test are unchanged."""

    def make(experiment: str = "ddqn-initial", *overrides: str):
        return build(experiment, "policy.net_arch=[32, 32]", *overrides)

    return make


from tests.postgres import postgres_url  # noqa: E402, F401 - a session fixture for the tuning tests
from tests.quick_run import uninterrupted  # noqa: E402, F401 - the local quick run others compare to
