"""The experiment schema: every section and key an experiment YAML may hold, and what each allows.

Checks only: nothing here changes the config it reads. :mod:`harness.config.experiment` runs these checks,
then resolves the defaults into a typed :class:`~harness.config.experiment.Experiment`.
"""

from __future__ import annotations

import collections.abc
import math
import re
import types
import typing
from collections.abc import Callable, Mapping
from typing import Any, TypeGuard

from harness.config.methods import ACTIVATIONS, EXTRACTORS, INITS, OPTIMIZERS, extractor_arguments
from harness.core.errors import HarnessError
from harness.core.tasks import PAPER_TASK, check_task

SECTIONS = (
    "description",
    "method",
    "paper_score",
    "group",
    "estimate_s",
    "env",
    "policy",
    "algo",
    "budget",
    "test",
    "provenance",
    "baselines",
)
REQUIRED = ("description", "method", "env", "algo", "budget")
OBSERVATIONS = ("state", "pixels")
RENDERERS = ("pygame", "fast")  # env.renderer: who draws a pixel observation (docs/pixels.md)
# paper: the paper's experiments; comparison: SB3 rows and pixel agents; zoo: rl-zoo3's tuned
# settings; tuned: from a study; custom: the user's own (not in make reproduce).
GROUPS = ("paper", "comparison", "zoo", "tuned", "extra", "custom")  # extra, custom: not in the matrix
SCHEDULE = re.compile(r"^lin_(\d+(?:\.\d*)?(?:[eE][-+]?\d+)?)$")


def is_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def is_number(value: Any) -> TypeGuard[int | float]:
    """A finite int or float (not a bool)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _names(table: Mapping[str, Any] | tuple[str, ...]) -> str:
    return ", ".join(table)


def _check_extractor_kwargs(policy: Mapping[str, Any], source: str) -> None:
    """policy.extractor_kwargs: only arguments the extractor's constructor takes (SB3 passes the
    observation space itself), so that a misspelt one is a clear error, not a TypeError in SB3."""
    if not policy.get("extractor_kwargs"):
        return
    name = policy.get("extractor", "flatten")
    accepted = extractor_arguments(name)
    unknown = sorted(set(policy["extractor_kwargs"]) - set(accepted))
    if unknown:
        takes = ", ".join(accepted) or "no arguments"
        raise HarnessError(
            f"{source}: policy.extractor_kwargs: {unknown[0]!r} is not an argument of extractor "
            f"{name} (it takes {takes})"
        )


def _check(condition: bool, source: str, key: str, allowed: str, value: Any) -> None:
    if not condition:
        raise HarnessError(f"{source}: {key} must be {allowed}, got {value!r}")


def _positive_int(v: Any) -> bool:
    return is_int(v) and v >= 1


Rule = tuple[Callable[[Any], bool], str]

TOP_LEVEL: dict[str, Rule] = {
    "description": (lambda v: isinstance(v, str) and bool(v.strip()), "a non-empty string"),
    "method": (lambda v: isinstance(v, str), "a method name (python -m harness.experiments)"),
    "paper_score": (lambda v: v is None or is_number(v), "a number or null"),
    "group": (lambda v: v in GROUPS, f"one of {_names(GROUPS)}"),
    "estimate_s": (lambda v: v is None or (is_number(v) and v > 0), "a positive number of seconds"),
    "provenance": (lambda v: v is None or isinstance(v, dict), "a mapping"),
    "baselines": (
        lambda v: isinstance(v, list) and all(isinstance(x, str) for x in v),
        "a list of experiment names (the report compares this row with them)",
    ),
}

# Shape checks of the non-algo sections: key -> (test, what is allowed).
SECTION_RULES: dict[str, dict[str, Rule]] = {
    "env": {
        "id": (
            lambda v: isinstance(v, str) and bool(v.strip()),
            "a gymnasium env id with Discrete actions and Box observations (e.g. CartPole-v1, Acrobot-v1)",
        ),
        "terminal_reward": (lambda v: v is None or is_number(v), "a number or null (no shaping)"),
        "observation": (lambda v: v in OBSERVATIONS, f"one of {_names(OBSERVATIONS)}"),
        "frame_stack": (_positive_int, "an integer >= 1"),
        "n_envs": (_positive_int, "an integer >= 1"),
        "downsample": (_positive_int, "an integer >= 1 (every N-th pixel)"),
        "renderer": (lambda v: v in RENDERERS, f"one of {_names(RENDERERS)}"),
        "normalize": (lambda v: isinstance(v, bool), "true or false (SB3's VecNormalize, as rl-zoo3's)"),
    },
    "policy": {
        "net_arch": (
            lambda v: (
                (isinstance(v, list) and all(is_int(x) and x > 0 for x in v))
                or (isinstance(v, dict) and set(v) <= {"pi", "vf", "qf"})
            ),
            "a list of positive layer sizes, or a dict with pi/vf lists",
        ),
        "activation": (lambda v: v in ACTIVATIONS, _names(ACTIVATIONS)),
        "init": (lambda v: v in INITS, _names(INITS)),
        "dueling": (lambda v: isinstance(v, bool), "true or false"),
        "optimizer": (lambda v: v in OPTIMIZERS, _names(OPTIMIZERS)),
        "optimizer_kwargs": (lambda v: isinstance(v, dict), "a mapping of torch optimizer arguments"),
        "ortho_init": (lambda v: isinstance(v, bool), "true or false"),
        "n_quantiles": (_positive_int, "a positive integer"),
        "extractor": (lambda v: v in EXTRACTORS, _names(EXTRACTORS)),
        "extractor_kwargs": (lambda v: isinstance(v, dict), "a mapping of the extractor's arguments"),
        "share_extractor": (lambda v: isinstance(v, bool), "true or false"),
        "normalize_images": (lambda v: isinstance(v, bool), "true or false"),
    },
    "budget": {
        "episodes": (lambda v: v is None or _positive_int(v), "a positive integer or null"),
        "timesteps": (lambda v: v is None or _positive_int(v), "a positive integer or null"),
        "stop_score": (lambda v: v is None or (is_number(v) and v > 0), "a positive number or null"),
        "eval_stop": (
            lambda v: (
                v is None
                or (
                    isinstance(v, dict)
                    and {"every", "episodes", "score"}
                    <= set(v)
                    <= {"every", "episodes", "score", "consecutive", "keep_best", "confirm"}
                    and all(is_number(x) and x > 0 for k, x in v.items() if k != "keep_best")
                    and _positive_int(v.get("consecutive", 1))
                    and isinstance(v.get("keep_best", False), bool)
                    and ("confirm" not in v or (_positive_int(v["confirm"]) and v.get("keep_best") is True))
                )
            ),
            "null or {every: env steps, episodes: N, score: S, consecutive: K (optional, default 1), "
            "keep_best: true|false (optional), confirm: M (optional, with keep_best)} (stop once K "
            "greedy evaluations in a row reach S; keep_best: a run that never stops keeps its "
            "best-evaluated parameters; confirm: a would-be best plays M more episodes first)",
        ),
    },
    "test": {
        "episodes": (_positive_int, "a positive integer"),
        "batch": (_positive_int, "a positive integer (greedy episodes played at once, one forward a step)"),
    },
}

# Value checks of algo keys, by SB3's names (the keys themselves come from the method's class).
POSITIVE = frozenset(
    {
        "learning_rate",
        "vf_learning_rate",
        "buffer_size",
        "batch_size",
        "n_steps",
        "n_epochs",
        "vf_n_epochs",
        "target_kl",
        "n_critic_updates",
        "cg_max_steps",
        "cg_damping",
        "clip_range",
        "max_grad_norm",
    }
)
UNIT = frozenset(
    {
        "gamma",
        "gae_lambda",
        "tau",
        "exploration_initial_eps",
        "exploration_final_eps",
        "exploration_decay",
        "exploration_fraction",
    }
)
NON_NEGATIVE = frozenset({"learning_starts", "ent_coef", "vf_coef"})
NULLABLE = frozenset({"max_grad_norm", "target_kl", "exploration_decay"})  # null: no clipping, no stop...
SCHEDULED = frozenset({"learning_rate", "clip_range"})


def matches(value: Any, hint: Any) -> bool:
    """Does a YAML value fit a class's type annotation? Unknown kinds of annotation pass.

    Numbers must be finite; a callable (SB3's Schedule) is spelled ``lin_<start>``; a class is never
    data, so ``type[...]`` matches nothing.
    """
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if hint is Any:
        return True
    if origin in (typing.Union, types.UnionType):
        return any(matches(value, arg) for arg in args)
    if origin is typing.Literal:
        return value in args
    simple: dict[Any, Callable[[Any], bool]] = {
        type(None): lambda v: v is None,
        bool: lambda v: isinstance(v, bool),
        int: is_int,
        float: is_number,
        str: lambda v: isinstance(v, str),
    }
    if hint in simple:
        return simple[hint](value)
    if origin in (dict, Mapping, collections.abc.Mapping) or hint is dict:
        return isinstance(value, dict)
    if origin in (tuple, list) or hint in (tuple, list):
        if not isinstance(value, (list, tuple)):
            return False
        if origin is tuple and args and Ellipsis not in args:
            return len(value) == len(args) and all(map(matches, value, args))
        return True
    if origin is type:
        return False
    if origin is collections.abc.Callable:
        return isinstance(value, str) and bool(SCHEDULE.match(value))
    return True


def _describe(hint: Any) -> str:
    if typing.get_origin(hint) is typing.Literal:
        return "one of " + ", ".join(map(str, typing.get_args(hint)))
    if isinstance(hint, type):
        return "an integer" if hint is int else hint.__name__
    return str(hint).replace("typing.", "").replace("collections.abc.Callable[[float], float]", "lin_<start>")


def check_algo_type(source: str, key: str, value: Any, hint: Any) -> None:
    """One algo value against the class's annotation of that keyword (if it has one)."""
    if hint is not None and not matches(value, hint):
        raise HarnessError(f"{source}: algo.{key} must be {_describe(hint)}, got {value!r}")


def check_algo_value(source: str, key: str, value: Any, default: Any) -> None:
    """One algo value against its rule; None passes where the class's default is None or null
    means "off" (NULLABLE)."""
    where = f"algo.{key}"
    if value is None and (default is None or key in NULLABLE):
        return
    if isinstance(value, str) and key in SCHEDULED:
        _check(bool(SCHEDULE.match(value)), source, where, "a positive number or lin_<start>", value)
    elif key in POSITIVE:
        _check(is_number(value) and value > 0, source, where, "a positive number", value)
    elif key in UNIT:
        _check(is_number(value) and 0 < value <= 1, source, where, "a number in (0, 1]", value)
    elif key in NON_NEGATIVE:
        _check(is_number(value) and value >= 0, source, where, "a number >= 0", value)


def check_shape(raw: Mapping[str, Any], source: str) -> None:
    """Top-level keys and the env/policy/budget/test sections; raises naming the file and the key."""
    for key in raw:
        _check(key in SECTIONS, source, "each top-level key", f"one of {', '.join(SECTIONS)}", key)
    for key in REQUIRED:
        if key not in raw:
            raise HarnessError(f"{source}: missing required key {key!r}")
    for key, (test, allowed) in TOP_LEVEL.items():
        if key in raw:
            _check(test(raw[key]), source, key, allowed, raw[key])
    for section, rules in SECTION_RULES.items():
        values = raw.get(section) or {}
        _check(isinstance(values, dict), source, section, "a mapping", values)
        for key, value in values.items():
            if key not in rules:
                raise HarnessError(f"{source}: unknown key {section}.{key}; allowed: {', '.join(rules)}")
            test, allowed = rules[key]
            _check(test(value), source, f"{section}.{key}", allowed, value)
    env = raw.get("env") or {}
    if env.get("renderer", "pygame") != "pygame" and env.get("observation", "state") != "pixels":
        renderer = env["renderer"]
        raise HarnessError(
            f"{source}: env.renderer {renderer} draws pixels; it needs env.observation: pixels"
        )
    _check_extractor_kwargs(raw.get("policy") or {}, source)
    _check(isinstance(raw["algo"], dict), source, "algo", "a mapping", raw["algo"])
    budget = raw["budget"]
    if (budget.get("episodes") is None) == (budget.get("timesteps") is None):
        raise HarnessError(f"{source}: budget needs exactly one of budget.episodes and budget.timesteps")


def check_env(env: Mapping[str, Any], source: str) -> None:
    """The task is one the harness supports, and CartPole's own parts (the paper's reward shaping,
    pixels) stay on CartPole; each refusal is one line naming what to change."""
    found = check_task(env.get("id", PAPER_TASK), source)
    if found.paper:
        return
    if env.get("terminal_reward") is not None:
        raise HarnessError(
            f"{source}: env.terminal_reward is the paper's CartPole reward shaping; {found.id} trains on "
            "its own rewards: set env.terminal_reward: null"
        )
    if env.get("observation", "state") != "state":
        raise HarnessError(
            f"{source}: env.observation {env['observation']} is CartPole's pixel pipeline; {found.id} "
            "observes its state: leave env.observation out"
        )
