"""Experiment configs: a YAML file is checked (:mod:`harness.config.schema`), then resolved once into a typed
:class:`Experiment` that holds every value that takes effect.

Resolution, in order: the method's class defaults (its signature), the keys the method fixes, the
method's policy defaults, then the YAML. A run folder's config.yaml is :meth:`Experiment.to_dict`:
reading it back (:func:`read_run_config`) takes the values as written, without the current defaults.
"""

from __future__ import annotations

import copy
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from harness.config.methods import METHODS, Method, get_method
from harness.config.schema import check_algo_type, check_algo_value, check_env, check_shape
from harness.core.errors import HarnessError
from harness.core.tasks import PAPER_TASK
from harness.core.yamlio import dump_yaml, parse_yaml, read_mapping

EXPERIMENTS_DIR = Path(__file__).resolve().parent.parent / "experiments"
STATE_TEST_BATCH = 100
"""``test.batch`` of a state experiment that sets none: its MLP's greedy actions are the same batched
as one episode at a time (harness.envs.episodes.greedy_predictor), so its 100 test episodes run side by
side. A pixel experiment's default stays 1: a batched CNN may round a near-tie differently."""


@dataclass(frozen=True)
class EnvSpec:
    """The task as an experiment sees it (SPEC.md: environment, reward shaping, pixels).

    ``terminal_reward``, pixels and the renderers are the paper's CartPole's (harness.core.tasks);
    ``normalize`` wraps the training envs in SB3's VecNormalize (observations and rewards, its
    defaults, as rl-zoo3's ``normalize: true``); the test plays on the training's observation
    statistics, frozen."""

    id: str = PAPER_TASK
    terminal_reward: float | None = None  # the reward of a terminating step; None: unshaped
    observation: str = "state"  # state | pixels
    frame_stack: int = 1
    n_envs: int = 1
    downsample: int | None = None  # pixels only: every N-th row and column
    renderer: str = (
        "pygame"  # pixels only: pygame (render() + PixelObservation) | fast (harness.envs.fast_render)
    )
    normalize: bool = False

    @property
    def pixels(self) -> bool:
        return self.observation == "pixels"


@dataclass(frozen=True)
class EvalStop:
    """Stop once ``episodes`` greedy evaluation episodes, every ``every`` env steps, average ``score``
    at ``consecutive`` evaluations in a row (1: the first one that does). With ``keep_best``, a run
    whose budget ends before the stop fires keeps the parameters of its best evaluation (the latest
    of equals) instead of its last ones, as SB3's EvalCallback keeps best_model. With ``confirm``, an
    evaluation that would be the new best first plays ``confirm`` more episodes, and competes with
    the mean of all its episodes: a lucky ``episodes``-episode mean alone does not become the kept one."""

    every: int
    episodes: int
    score: float
    consecutive: int = 1
    keep_best: bool = False
    confirm: int = 0


@dataclass(frozen=True)
class Budget:
    episodes: int | None = None
    timesteps: int | None = None
    stop_score: float | None = None  # the paper's rule: stop at the first training episode this long
    eval_stop: EvalStop | None = None


@dataclass(frozen=True)
class Experiment:
    """A resolved experiment: every hyperparameter that takes effect, in one typed object.

    ``policy`` and ``algo`` hold the method's keys under the harness's and SB3's names (they differ
    per method); the other sections are typed.
    """

    name: str
    description: str
    method: str
    env: EnvSpec
    policy: Mapping[str, Any]
    algo: Mapping[str, Any]
    budget: Budget
    test_episodes: int = 100
    # greedy episodes (test and evaluations) played at once, their observations batched into one
    # forward: a pixel network reads its weights once a step instead of once per episode
    # (resolve's default: STATE_TEST_BATCH for a state experiment, 1 for a pixel one)
    test_batch: int = 1
    paper_score: float | None = None
    group: str = "custom"
    estimate_s: float | None = None  # seconds per run on the 2-core reference machine
    provenance: Mapping[str, Any] | None = None
    baselines: tuple[str, ...] = ()  # rows the report's probability of improvement compares this one with

    @property
    def pixels(self) -> bool:
        return self.env.pixels

    def to_dict(self) -> dict[str, Any]:
        """The experiment-YAML layout, every value spelled out (what config.yaml holds)."""
        stop = self.budget.eval_stop
        data: dict[str, Any] = {
            "name": self.name,
            "description": self.description,
            "method": self.method,
            "paper_score": self.paper_score,
            "group": self.group,
            "estimate_s": self.estimate_s,
            "env": vars(self.env).copy(),
            "policy": copy.deepcopy(dict(self.policy)),
            "algo": copy.deepcopy(dict(self.algo)),
            "budget": {**vars(self.budget), "eval_stop": None if stop is None else vars(stop).copy()},
            "test": {"episodes": self.test_episodes, "batch": self.test_batch},
            "baselines": list(self.baselines),
        }
        if self.provenance is not None:
            data["provenance"] = copy.deepcopy(dict(self.provenance))
        return data

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], name: str) -> Experiment:
        """An experiment from :meth:`to_dict` output, values as written (missing ones: the defaults)."""
        return cls(
            name=str(data.get("name", name)),
            description=str(data.get("description", "")),
            method=str(data["method"]),
            env=EnvSpec(**(data.get("env") or {})),
            policy=dict(data.get("policy") or {}),
            algo=dict(data.get("algo") or {}),
            budget=_budget(data.get("budget") or {}),
            test_episodes=int((data.get("test") or {}).get("episodes", 100)),
            test_batch=int((data.get("test") or {}).get("batch", 1)),
            paper_score=data.get("paper_score"),
            group=str(data.get("group", "custom")),
            estimate_s=data.get("estimate_s"),
            provenance=data.get("provenance"),
            baselines=tuple(data.get("baselines") or ()),
        )


def _budget(section: Mapping[str, Any]) -> Budget:
    """The budget section (an experiment's, or a config.yaml's) as a Budget."""
    values = dict(section)
    stop = values.pop("eval_stop", None)
    eval_stop = (
        EvalStop(
            int(stop["every"]),
            int(stop["episodes"]),
            stop["score"],
            int(stop.get("consecutive", 1)),
            bool(stop.get("keep_best", False)),
            int(stop.get("confirm", 0)),
        )
        if stop
        else None
    )
    return Budget(**values, eval_stop=eval_stop)


def _fixed(method: Method, section: str) -> dict[str, Any]:
    return {path.split(".")[1]: v for path, v in method.fixed.items() if path.startswith(f"{section}.")}


def _layered(
    defaults: Mapping[str, Any], fixed: Mapping[str, Any], given: Mapping[str, Any]
) -> dict[str, Any]:
    """given over fixed over defaults, in reading order: the YAML's keys first, then the rest."""
    merged = {**defaults, **fixed, **copy.deepcopy(dict(given))}
    return {key: merged[key] for key in dict.fromkeys([*given, *fixed, *defaults])}


def _check_fixed(raw: Mapping[str, Any], method: Method, source: str) -> None:
    """A key the method decides may be restated, not changed; the error names the method to use."""
    for path, value in method.fixed.items():
        section, key = path.split(".")
        given = (raw.get(section) or {}).get(key, value)
        if given != value:
            others = [
                name
                for name, other in METHODS.items()
                if other.algo_class is method.algo_class and other.fixed.get(path) == given
            ]
            hint = f"use method: {' or '.join(others)}" if others else "no method has that value"
            raise HarnessError(
                f"{source}: {path} is decided by method {raw['method']} ({value!r}), got {given!r}; {hint}"
            )


def _resolve_algo(raw: Mapping[str, Any], method: Method, source: str) -> dict[str, Any]:
    defaults, hints = method.algo_defaults(), method.algo_hints()
    for key, value in raw["algo"].items():
        if key not in defaults:
            raise HarnessError(
                f"{source}: unknown key algo.{key} for method {raw['method']} "
                f"({method.algo_class.__name__}); allowed: {', '.join(sorted(defaults))}"
            )
        check_algo_type(source, key, value, hints.get(key))
        check_algo_value(source, key, value, defaults[key])
    return _layered(defaults, _fixed(method, "algo"), raw["algo"])


def _resolve_policy(
    raw: Mapping[str, Any], method: Method, algo: Mapping[str, Any], pixels: bool, source: str
) -> dict[str, Any]:
    given = raw.get("policy") or {}
    supported = method.policy_keys()
    for key in given:
        if key not in supported:
            raise HarnessError(
                f"{source}: policy.{key} is not supported by method {raw['method']} "
                f"({method.policy_class.__name__})"
            )
    if given.get("ortho_init") and given.get("init", "sb3") != "sb3":
        raise HarnessError(f"{source}: policy.ortho_init: true conflicts with policy.init {given['init']}")
    defaults = {k: v for k, v in method.policy_defaults(given, algo, pixels).items() if k in supported}
    return _layered(defaults, _fixed(method, "policy"), given)


def resolve(raw: Mapping[str, Any], source: str, name: str) -> Experiment:
    """Check ``raw`` (an experiment YAML's mapping) and resolve it; ``raw`` is not changed.

    Raises HarnessError naming ``source``, the key and what is allowed.
    """
    if not isinstance(raw, Mapping):
        raise HarnessError(f"{source}: an experiment must be a YAML mapping, got {type(raw).__name__}")
    check_shape(raw, source)
    method = get_method(raw["method"], source)
    _check_fixed(raw, method, source)
    env_given = raw.get("env") or {}
    check_env(env_given, source)
    env = EnvSpec(**{"downsample": 2 if env_given.get("observation") == "pixels" else None, **env_given})
    algo = _resolve_algo(raw, method, source)
    return Experiment(
        name=name,
        description=raw["description"],
        method=raw["method"],
        env=env,
        policy=_resolve_policy(raw, method, algo, env.pixels, source),
        algo=algo,
        budget=_budget(raw["budget"]),
        test_episodes=(raw.get("test") or {}).get("episodes", 100),
        test_batch=(raw.get("test") or {}).get("batch", 1 if env.pixels else STATE_TEST_BATCH),
        paper_score=raw.get("paper_score"),
        group=raw.get("group", "custom"),
        estimate_s=raw.get("estimate_s"),
        provenance=copy.deepcopy(raw.get("provenance")),
        baselines=tuple(raw.get("baselines") or ()),
    )


def set_key(config: dict[str, Any], path: str, value: Any, source: str) -> None:
    """Set the dotted ``path`` (e.g. ``algo.learning_rate``) in the raw mapping ``config``, in place."""
    keys = path.strip().split(".")
    if not all(keys):
        raise HarnessError(f"{source}: expected section.key=value, e.g. algo.learning_rate=1e-3")
    node = config
    for key in keys[:-1]:
        node = node.setdefault(key, {})
        if not isinstance(node, dict):
            raise HarnessError(f"{source}: {key} is not a mapping")
    node[keys[-1]] = value


def apply_overrides(raw: Mapping[str, Any], overrides: Iterable[str]) -> dict[str, Any]:
    """A copy of ``raw`` with ``section.key=value`` strings applied (values parsed as YAML)."""
    result = copy.deepcopy(dict(raw))
    for item in overrides:
        path, sep, text = item.partition("=")
        if not sep:
            raise HarnessError(f"--set {item!r}: expected section.key=value, e.g. algo.learning_rate=1e-3")
        set_key(result, path, parse_yaml(text, f"--set {item!r}"), f"--set {item!r}")
    return result


def find_yaml(name: str, folder: Path, kind: str) -> Path:
    """``name`` as a path to a YAML file, else ``folder/NAME.yaml``; one-line errors for either."""
    candidate = Path(name)
    if candidate.suffix in (".yaml", ".yml"):
        if not candidate.is_file():
            raise HarnessError(f"{kind} file not found: {candidate}")
        return candidate
    path = folder / f"{name}.yaml"
    if not path.is_file():
        known = ", ".join(sorted(p.stem for p in folder.glob("*.yaml")))
        raise HarnessError(f"unknown {kind} {name!r}; known: {known}")
    return path


def list_experiments() -> list[str]:
    return sorted(path.stem for path in EXPERIMENTS_DIR.glob("*.yaml"))


def load_raw(name: str) -> tuple[dict[str, Any], Path]:
    """An experiment's YAML mapping as written, and its path."""
    path = find_yaml(name, EXPERIMENTS_DIR, "experiment")
    return read_mapping(path), path


def load_experiment(name: str, overrides: Iterable[str] = ()) -> Experiment:
    """Load, override and resolve an experiment (a name in harness/experiments/ or a YAML path)."""
    raw, path = load_raw(name)
    overrides = list(overrides)
    source = f"{path} with --set" if overrides else str(path)
    return resolve(apply_overrides(raw, overrides), source, path.stem)


def read_run_config(path: Path) -> tuple[Experiment, int | None]:
    """A run folder's config.yaml as written, and its seed (no re-resolution against the current code)."""
    data = read_mapping(path)
    if "method" not in data:
        raise HarnessError(f"{path}: not a run config (no method)")
    try:
        return Experiment.from_dict(data, name=path.parent.parent.name), data.get("seed")
    except (TypeError, ValueError, KeyError) as error:
        raise HarnessError(f"{path}: not a run config this harness can read ({error})") from None


def dump_run_config(config: Experiment, seed: int) -> str:
    return dump_yaml({**config.to_dict(), "seed": seed})
