"""The layout's rules, read from the source: imports go one way (function-local ones counted), and
no module outgrows about 300 lines."""

from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("harness", "custom_policies")
MAX_LINES = 330
# harness's stage packages, lowest first: a package imports only those before it (and custom_policies);
# the commands at harness/'s top (train, evaluate, tune, reproduce, report, runs, experiments) may
# import any of them.
STAGES = ("core", "config", "envs", "runfolder", "training", "reporting", "execution", "tuning")


def module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def modules() -> dict[str, Path]:
    return {
        module_name(path): path for package in PACKAGES for path in sorted((ROOT / package).rglob("*.py"))
    }


def imports(path: Path, known: dict[str, Path]) -> set[str]:
    """Every module of ours that ``path`` imports, anywhere in the file (functions included)."""
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names if alias.name in known)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            # ``from pkg import sub`` imports the module pkg.sub; ``from pkg import name``, pkg itself
            for alias in node.names:
                if f"{node.module}.{alias.name}" in known:
                    found.add(f"{node.module}.{alias.name}")
                elif node.module in known:
                    found.add(node.module)
    return found


def graph() -> dict[str, set[str]]:
    known = modules()
    return {name: imports(path, known) - {name} for name, path in known.items()}


def find_cycle(edges: dict[str, set[str]]) -> list[str] | None:
    """One import circle as a list of modules, or None."""
    state: dict[str, int] = {}  # 1 on the stack, 2 done
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(edges.get(node, ())):
            if state.get(nxt) == 1:
                return [*stack[stack.index(nxt) :], nxt]
            if nxt not in state and (cycle := visit(nxt)):
                return cycle
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(edges):
        if node not in state and (cycle := visit(node)):
            return cycle
    return None


def test_the_checker_finds_a_circle() -> None:
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": set()}) is None


def test_no_import_circle() -> None:
    assert find_cycle(graph()) is None


def stage(module: str) -> int | None:
    parts = module.split(".")
    return STAGES.index(parts[1]) if parts[0] == "harness" and len(parts) > 2 and parts[1] in STAGES else None


def test_stages_import_downwards() -> None:
    upward = [
        f"{module} -> {target}"
        for module, targets in graph().items()
        for target in targets
        if (own := stage(module)) is not None and (theirs := stage(target)) is not None and theirs > own
    ]
    commands = [m for m in graph() if m.startswith("harness.") and m.count(".") == 1]
    into_commands = [f"{m} -> {t}" for m, ts in graph().items() for t in ts if t in commands and m != t]
    assert not upward
    assert not into_commands  # the commands sit on top: nothing imports them


def test_custom_policies_never_import_the_harness() -> None:
    assert not [
        f"{m} -> {t}"
        for m, ts in graph().items()
        if m.startswith("custom_policies")
        for t in ts
        if t.startswith("harness")
    ]


def test_the_report_side_imports_no_torch() -> None:
    """results/ and the runs table are built from plain files: no torch, SB3 or custom_policies."""
    heavy = ("torch", "stable_baselines3", "sb3_contrib", "custom_policies")
    for name, path in modules().items():
        if name.startswith(("harness.reporting", "harness.runfolder")):
            tree = ast.parse(path.read_text())
            imported = {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
            imported |= {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module}
            assert not [m for m in imported if m.split(".")[0] in heavy], name


def test_no_module_over_the_limit() -> None:
    long = {
        name: n for name, path in modules().items() if (n := len(path.read_text().splitlines())) > MAX_LINES
    }
    assert not long


WORK_ITEM = re.compile(r"\b[Ii]ssue \d+|\bwork item \d+")
DIARY = re.compile(r"this machine that day|the second run|this session|earlier stop|yesterday", re.IGNORECASE)
DATED_FOLDER = re.compile(r"docs/[\w/-]*\d{4}-\d{2}-\d{2}")


def project_files() -> list[Path]:
    """The code, tests, benches, YAML, the Makefile and the README (not docs/: history is kept there)."""
    files = [ROOT / "Makefile", ROOT / "README.md"]
    for folder in ("harness", "custom_policies", "tests", "bench", "studies"):
        files += [p for p in (ROOT / folder).rglob("*") if p.suffix in (".py", ".yaml", ".c") and p.is_file()]
    return [p for p in files if p != Path(__file__).resolve()]


def test_no_history_in_the_code() -> None:
    """Commit messages and docs/history/ hold the history: no work-item numbers, diary phrases or
    dated docs folders in the code, the tests, the YAML, the Makefile or the README."""
    found = [
        f"{path.relative_to(ROOT)}:{number}: {line.strip()[:80]}"
        for path in project_files()
        for number, line in enumerate(path.read_text().splitlines(), 1)
        if WORK_ITEM.search(line)
        or DIARY.search(line)
        or (path.suffix != ".md" and DATED_FOLDER.search(line))
    ]
    assert not found
