"""Experiment configs: one YAML file each, validated on load, with ``--set key=value`` overrides."""

from __future__ import annotations

import copy
import re
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import yaml

from harness.errors import HarnessError

EXPERIMENTS_DIR = Path(__file__).parent / "experiments"
SECTIONS = ("description", "method", "paper_score", "env", "policy", "algo", "budget", "test", "provenance")
REQUIRED = ("description", "method", "env", "algo", "budget")
OBSERVATIONS = ("state", "pixels")


class _Loader(yaml.SafeLoader):
    """SafeLoader that also reads 1e-3 as a float (YAML 1.1 wants 1.0e-3)."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(
        r"^[-+]?(?:\d[\d_]*(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?$|^[-+]?\.(?:inf|Inf|INF)$|^\.(?:nan|NaN|NAN)$"
    ),
    list("-+0123456789."),
)


def parse_yaml(text: str, source: str) -> Any:
    try:
        return yaml.load(text, Loader=_Loader)
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        raise HarnessError(f"{source}: malformed YAML{where}: {getattr(error, 'problem', error)}") from None


def _is_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _check(condition: bool, source: str, key: str, allowed: str, value: Any) -> None:
    if not condition:
        raise HarnessError(f"{source}: {key} must be {allowed}, got {value!r}")


# Shape checks of the non-algo sections: key -> (test, what is allowed).
_RULES: dict[str, dict[str, tuple[Any, str]]] = {
    "env": {
        "id": (lambda v: isinstance(v, str) and bool(v), "a gymnasium id such as CartPole-v1"),
        "terminal_reward": (lambda v: v is None or _is_number(v), "a number or null (no shaping)"),
        "observation": (lambda v: v in OBSERVATIONS, f"one of {OBSERVATIONS}"),
        "frame_stack": (lambda v: _is_int(v) and v >= 1, "an integer >= 1"),
        "n_envs": (lambda v: _is_int(v) and v >= 1, "an integer >= 1"),
        "downsample": (lambda v: _is_int(v) and v >= 1, "an integer >= 1 (every N-th pixel)"),
    },
    "policy": {
        "net_arch": (
            lambda v: (
                (isinstance(v, list) and all(_is_int(x) and x > 0 for x in v))
                or (isinstance(v, dict) and set(v) <= {"pi", "vf", "qf"})
            ),
            "a list of positive layer sizes, or a dict with pi/vf lists",
        ),
        "activation": (lambda v: v in ("relu", "tanh", "elu", "leaky_relu"), "relu, tanh, elu or leaky_relu"),
        "init": (lambda v: v in ("sb3", "he_uniform", "glorot_uniform"), "sb3, he_uniform or glorot_uniform"),
        "dueling": (lambda v: isinstance(v, bool), "true or false"),
        "optimizer": (lambda v: v in ("adam", "rmsprop", "sgd", "adamw"), "adam, rmsprop, sgd or adamw"),
        "optimizer_kwargs": (lambda v: isinstance(v, dict), "a mapping of torch optimizer arguments"),
        "ortho_init": (lambda v: isinstance(v, bool), "true or false"),
        "n_quantiles": (lambda v: _is_int(v) and v > 0, "a positive integer"),
        "extractor": (lambda v: v in ("paper", "nature"), "paper or nature (SB3 NatureCNN)"),
    },
    "budget": {
        "episodes": (lambda v: v is None or (_is_int(v) and v > 0), "a positive integer or null"),
        "timesteps": (lambda v: v is None or (_is_int(v) and v > 0), "a positive integer or null"),
        "stop_score": (lambda v: v is None or (_is_number(v) and v > 0), "a positive number or null"),
        "eval_stop": (
            lambda v: (
                v is None
                or (
                    isinstance(v, dict)
                    and set(v) == {"every", "episodes", "score"}
                    and all(_is_number(x) and x > 0 for x in v.values())
                )
            ),
            "null or {every: env steps, episodes: N, score: S} (stop once a greedy evaluation reaches S)",
        ),
    },
    "test": {
        "episodes": (lambda v: _is_int(v) and v > 0, "a positive integer"),
    },
}

# Value checks of algo keys, by SB3's names.
_POSITIVE = {
    "learning_rate",
    "vf_learning_rate",
    "buffer_size",
    "batch_size",
    "n_steps",
    "n_epochs",
    "vf_n_epochs",
    "target_kl",
    "n_quantiles",
    "n_critic_updates",
    "cg_max_steps",
    "cg_damping",
    "clip_range",
    "max_grad_norm",
}
_UNIT = {
    "gamma",
    "gae_lambda",
    "tau",
    "exploration_initial_eps",
    "exploration_final_eps",
    "exploration_decay",
    "exploration_fraction",
}
_NON_NEGATIVE = {"learning_starts", "ent_coef", "vf_coef"}
SCHEDULE = re.compile(r"^lin_(\d+(?:\.\d*)?(?:[eE][-+]?\d+)?)$")


def _check_algo_value(source: str, key: str, value: Any) -> None:
    if isinstance(value, str) and key in ("learning_rate", "clip_range"):
        _check(bool(SCHEDULE.match(value)), source, f"algo.{key}", "a positive number or lin_<start>", value)
        return
    if key in _POSITIVE:
        ok = (_is_number(value) and value > 0) or (key in ("target_kl", "max_grad_norm") and value is None)
        _check(ok, source, f"algo.{key}", "a positive number", value)
    elif key in _UNIT:
        _check(_is_number(value) and 0 < value <= 1, source, f"algo.{key}", "a number in (0, 1]", value)
    elif key in _NON_NEGATIVE:
        _check(_is_number(value) and value >= 0, source, f"algo.{key}", "a number >= 0", value)


def validate(config: dict[str, Any], source: str) -> dict[str, Any]:
    """Check every section and key; raise HarnessError naming the file, the key and what is allowed."""
    from harness.registry import check_method_keys  # the registry knows each algorithm's own keys

    if not isinstance(config, dict):
        raise HarnessError(f"{source}: an experiment must be a YAML mapping, got {type(config).__name__}")
    for key in config:
        _check(key in SECTIONS, source, "each top-level key", f"one of {SECTIONS}", key)
    for key in REQUIRED:
        if key not in config:
            raise HarnessError(f"{source}: missing required key {key!r}")
    _check(
        config.get("paper_score") is None or _is_number(config["paper_score"]),
        source,
        "paper_score",
        "a number or null",
        config.get("paper_score"),
    )
    for section, rules in _RULES.items():
        values = config.setdefault(section, {})
        _check(isinstance(values, dict), source, section, "a mapping", values)
        for key, value in values.items():
            if key not in rules:
                raise HarnessError(f"{source}: unknown key {section}.{key}; allowed: {', '.join(rules)}")
            test, allowed = rules[key]
            _check(test(value), source, f"{section}.{key}", allowed, value)
    _check(isinstance(config["algo"], dict), source, "algo", "a mapping", config["algo"])
    for key, value in config["algo"].items():
        _check_algo_value(source, key, value)
    budget = config["budget"]
    if (budget.get("episodes") is None) == (budget.get("timesteps") is None):
        raise HarnessError(f"{source}: budget needs exactly one of budget.episodes and budget.timesteps")
    config["env"].setdefault("id", "CartPole-v1")
    config["env"].setdefault("observation", "state")
    config["env"].setdefault("frame_stack", 1)
    config["env"].setdefault("n_envs", 1)
    if config["env"]["observation"] == "pixels":
        config["env"].setdefault("downsample", 2)
    config["test"].setdefault("episodes", 100)
    check_method_keys(config, source)
    return config


def set_key(config: dict[str, Any], path: str, value: Any, source: str) -> None:
    """Set the dotted ``path`` (e.g. ``algo.learning_rate``) in ``config`` in place."""
    keys = path.strip().split(".")
    if not all(keys):
        raise HarnessError(f"{source}: expected section.key=value, e.g. algo.learning_rate=1e-3")
    node = config
    for key in keys[:-1]:
        node = node.setdefault(key, {})
        if not isinstance(node, dict):
            raise HarnessError(f"{source}: {key} is not a mapping")
    node[keys[-1]] = value


def apply_overrides(config: dict[str, Any], overrides: Iterable[str], source: str) -> dict[str, Any]:
    """Apply ``section.key=value`` strings (values parsed as YAML) to a copy of ``config``."""
    config = copy.deepcopy(config)
    for item in overrides:
        path, sep, text = item.partition("=")
        if not sep:
            raise HarnessError(f"--set {item!r}: expected section.key=value, e.g. algo.learning_rate=1e-3")
        set_key(config, path, parse_yaml(text, f"--set {item!r}"), f"--set {item!r}")
    return validate(config, f"{source} with --set")


def experiment_path(name: str) -> Path:
    """The YAML of a named experiment, or ``name`` itself if it is a path to a YAML file."""
    candidate = Path(name)
    if candidate.suffix in (".yaml", ".yml") and candidate.is_file():
        return candidate
    path = EXPERIMENTS_DIR / f"{name}.yaml"
    if not path.is_file():
        known = ", ".join(list_experiments())
        raise HarnessError(f"unknown experiment {name!r}; known: {known}")
    return path


def list_experiments() -> list[str]:
    return sorted(path.stem for path in EXPERIMENTS_DIR.glob("*.yaml"))


def load_experiment(name: str, overrides: Iterable[str] = ()) -> dict[str, Any]:
    """Load, validate and override an experiment; ``name`` is recorded in the returned config."""
    path = experiment_path(name)
    config = validate(parse_yaml(path.read_text(), str(path)), str(path))
    overrides = list(overrides)
    if overrides:
        config = apply_overrides(config, overrides, str(path))
    config["name"] = path.stem
    return config


def load_config_file(path: Path) -> dict[str, Any]:
    """Load a resolved config.yaml from a run folder."""
    config = parse_yaml(path.read_text(), str(path))
    if not isinstance(config, dict):
        raise HarnessError(f"{path}: a run's config must be a YAML mapping")
    name, seed = config.pop("name", path.parent.parent.name), config.pop("seed", None)
    config = validate(config, str(path))
    config.update(name=name, seed=seed)
    return config


def dump_config(config: dict[str, Any]) -> str:
    return yaml.safe_dump(config, sort_keys=False)
