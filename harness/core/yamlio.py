"""YAML in and out: a SafeLoader that reads ``1e-3`` as a float, and one-line errors for bad files.

Torch-free on purpose: the report and ``harness.runs`` read run folders with nothing else.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml

from harness.core.errors import HarnessError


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
    """Parse ``text``; malformed YAML raises HarnessError naming ``source`` and the line."""
    try:
        return yaml.load(text, Loader=_Loader)
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        raise HarnessError(f"{source}: malformed YAML{where}: {getattr(error, 'problem', error)}") from None


def read_mapping(path: Path) -> dict[str, Any]:
    """A YAML file that must hold a mapping (an experiment, a study, a run's config.yaml)."""
    data = parse_yaml(path.read_text(), str(path))
    if not isinstance(data, dict):
        raise HarnessError(f"{path}: must be a YAML mapping, got {type(data).__name__}")
    return data


class _PlainDumper(yaml.SafeDumper):
    """SafeDumper that writes a value shared by two keys twice, not as an ``&id001`` anchor and alias."""

    def ignore_aliases(self, data: Any) -> bool:
        return True


def dump_yaml(data: Any) -> str:
    """Block-style YAML in the mapping's own key order, without anchors or aliases."""
    return yaml.dump(data, Dumper=_PlainDumper, sort_keys=False)
