"""The layers do not reach up: the core names no suite, and no suite uses the runner or the CLI.

Read from the source files (AST), so a lazy import inside a function counts as much
as one at the top of a module.
"""

import ast
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SUITES = ("nearaccident", "racing")
CORE = "benchmarks"
RUNNER = ("benchmarks.runner", "benchmarks.cli")

# Files allowed to break a rule, each with its reason. Empty: the layers hold everywhere.
ALLOWED: dict[str, str] = {}


def imported_modules(path: Path) -> list[tuple[int, str]]:
    """Every module ``path`` imports (absolute names), with its line."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    package = ".".join(path.relative_to(ROOT).with_suffix("").parts[:-1])
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:  # relative: resolve against the file's package
                parts = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*parts, base] if base else parts)
            found.append((node.lineno, base))
            found += [(node.lineno, f"{base}.{alias.name}") for alias in node.names]
        elif isinstance(node, ast.Call) and getattr(node.func, "attr", getattr(node.func, "id", "")) in (
            "import_module",
            "__import__",
        ):
            if node.args and isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str):
                found.append((node.lineno, node.args[0].value))
    return found


def within(module: str, packages: tuple[str, ...]) -> bool:
    return any(module == p or module.startswith(p + ".") for p in packages)


def violations(package: str, forbidden: tuple[str, ...]) -> list[str]:
    out = []
    for path in sorted((ROOT / package).rglob("*.py")):
        rel = str(path.relative_to(ROOT))
        if rel in ALLOWED:
            continue
        out += [
            f"{rel}:{line} imports {module}" for line, module in imported_modules(path) if within(module, forbidden)
        ]
    return out


def test_the_core_imports_no_suite():
    assert violations(CORE, SUITES) == []


@pytest.mark.parametrize("suite", SUITES)
def test_no_suite_imports_the_runner_or_the_cli(suite):
    assert violations(suite, RUNNER) == []


def test_the_checker_sees_every_kind_of_import(tmp_path, monkeypatch):
    """The checker itself can fail: each way of importing a suite is caught."""
    monkeypatch.setattr(sys.modules[__name__], "ROOT", tmp_path)
    pkg = tmp_path / CORE / "sub"
    pkg.mkdir(parents=True)
    (pkg / "a.py").write_text("import racing.env\n")
    (pkg / "b.py").write_text("def f():\n    from nearaccident import agents\n")
    (pkg / "c.py").write_text("import importlib\nimportlib.import_module('racing.agents')\n")
    (pkg / "d.py").write_text("from .. import cli\nfrom racingline import x  # another package\n")
    found = violations(CORE, SUITES)
    assert found == [
        "benchmarks/sub/a.py:1 imports racing.env",
        "benchmarks/sub/b.py:2 imports nearaccident",
        "benchmarks/sub/b.py:2 imports nearaccident.agents",
        "benchmarks/sub/c.py:2 imports racing.agents",
    ]
    assert violations(CORE, ("benchmarks.cli",)) == ["benchmarks/sub/d.py:1 imports benchmarks.cli"]


def test_no_cycle_between_the_registry_and_the_scripted_agents():
    agents = {m for _, m in imported_modules(ROOT / CORE / "agents.py")}
    scripted = {m for _, m in imported_modules(ROOT / CORE / "scripted.py")}
    assert "benchmarks.scripted" in agents
    assert not any(within(m, ("benchmarks.agents",)) or m == "benchmarks" for m in scripted)


def test_the_parallel_env_file_stays_a_thin_adapter():
    # racing/env.py holds the ParallelEnv only: config, actions, observation, race bookkeeping,
    # rewards and infos live in their own modules (under 400 lines).
    lines = (ROOT / "racing" / "env.py").read_text(encoding="utf-8").splitlines()
    assert len(lines) < 400, f"racing/env.py has {len(lines)} lines; move what is not the ParallelEnv out"
