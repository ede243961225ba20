"""One results pipeline: only the runner writes results CSVs; the tree holds the product, not the notebook.

Read from the source (AST): a call that writes a CSV anywhere outside ``benchmarks/runner/`` must
name a training artefact (a learning curve, a loss, a checkpoint selection), which lives beside
the model it describes; every other CSV (episodes, runs, leaderboards, summaries) is the runner's.
"""

import ast
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("benchmarks", "nearaccident", "racing")
RUNNER = ROOT / "benchmarks" / "runner"
WRITERS = ("write_csv", "DictWriter", "writer", "to_csv", "savetxt")
TRAINING_ARTEFACTS = ("training_curve.csv", "_loss.csv", "low_level_curve.csv", "selection.csv")
"""CSV names (or name endings) a trainer writes beside its model: training artefacts, not results."""


def _csv_names(node: ast.AST) -> list[str]:
    """The string pieces ending in ``.csv`` anywhere inside ``node`` (literals and f-string parts)."""
    return [n.value for n in ast.walk(node) if isinstance(n, ast.Constant) and str(n.value).endswith(".csv")]


def csv_writes(path: Path) -> list[tuple[int, str]]:
    """``(line, what)`` of every CSV-writing call in ``path`` that is not a training artefact."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    found = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.Call):
            continue
        name = getattr(node.func, "attr", getattr(node.func, "id", ""))
        if name not in WRITERS or (name == "writer" and getattr(node.func, "value", None) is None):
            continue
        if name == "writer" and getattr(node.func.value, "id", "") != "csv":
            continue
        names = [n for arg in node.args[:1] for n in _csv_names(arg)]
        if name == "write_csv" and names and all(n.endswith(TRAINING_ARTEFACTS) for n in names):
            continue
        found.append((node.lineno, f"{name}({', '.join(names) or 'a path named elsewhere'})"))
    return found


def package_files() -> list[Path]:
    tracked = subprocess.run(["git", "ls-files", *PACKAGES], cwd=ROOT, capture_output=True, text=True, check=True)
    return [ROOT / p for p in tracked.stdout.split() if p.endswith(".py")]


def test_only_the_runner_writes_results_csvs():
    io = ROOT / "benchmarks" / "io.py"  # the one CSV writer every module calls
    offenders = [
        f"{p.relative_to(ROOT)}:{line}: {what}"
        for p in package_files()
        if RUNNER not in p.parents and p != io
        for line, what in csv_writes(p)
    ]
    assert offenders == [], "results CSVs are the runner's (benchmarks/runner): " + "; ".join(offenders)


@pytest.mark.parametrize(
    ("source", "flagged"),
    [
        ("write_csv(out / 'training_curve.csv', rows)", False),
        ("write_csv(out / f'{name}_loss.csv', rows)", False),
        ("write_csv(out / 'summary.csv', rows)", True),
        ("write_csv(args.csv, rows)", True),
        ("csv.writer(handle)", True),
        ("frame.to_csv('per_seed.csv')", True),
    ],
)
def test_the_check_tells_training_artefacts_from_results(tmp_path, source, flagged):
    module = tmp_path / "m.py"
    module.write_text(source + "\n")
    assert bool(csv_writes(module)) == flagged


def test_the_tree_holds_no_notebook():
    tracked = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    assert not [p for p in tracked if p.startswith(("scripts/", "results-artefacts/"))]
    assert not [p for p in tracked if p.startswith("docs/") and p.endswith(".py") and not p.startswith("docs/hooks/")]
    assert not [p for p in tracked if "/runs/" in p or p.startswith("runs/")]


def _strings(value):
    if isinstance(value, dict):
        for v in value.values():
            yield from _strings(v)
    elif isinstance(value, list):
        for v in value:
            yield from _strings(v)
    elif isinstance(value, str):
        yield value


def test_committed_manifests_name_no_machine_path():
    """A published manifest records the checkout's paths relative to it, never a developer's absolute path."""
    import json

    tracked = subprocess.run(
        ["git", "ls-files", "*manifest.json"], cwd=ROOT, capture_output=True, text=True, check=True
    ).stdout.split()
    assert tracked, "no committed manifest.json found"
    for name in tracked:
        absolute = [s for s in _strings(json.loads((ROOT / name).read_text(encoding="utf-8"))) if s.startswith("/")]
        assert not absolute, f"{name} records absolute paths {sorted(set(absolute))[:3]}"


def test_manifest_paths_are_relative_to_the_checkout(tmp_path):
    from benchmarks.runner import manifest

    assert manifest.portable(manifest.ROOT / "runs" / "x") == "runs/x"
    assert manifest.portable("runs/x") == "runs/x"
    assert manifest.portable(tmp_path) == str(tmp_path)  # outside the checkout: kept as given
    assert not manifest.provenance(["drivebench"])["executable"].startswith(str(manifest.ROOT))
