"""No module of nearaccident/ imports another that imports it back (directly or through others)."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2] / "nearaccident"


def _imports() -> dict[str, set[str]]:
    """Each module's imports of other ``nearaccident`` modules, at any depth of its code."""
    mods = {}
    for path in ROOT.rglob("*.py"):
        name = ".".join(path.relative_to(ROOT.parent).with_suffix("").parts).removesuffix(".__init__")
        mods[name] = path
    edges: dict[str, set[str]] = {m: set() for m in mods}
    for name, path in mods.items():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                edges[name] |= {a.name for a in node.names if a.name in mods}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module in mods:
                subs = {f"{node.module}.{a.name}" for a in node.names} & set(mods)
                edges[name] |= subs or {node.module}
    return edges


def test_no_import_cycles():
    edges = _imports()
    reach = {m: set(e) for m, e in edges.items()}
    changed = True
    while changed:  # transitive closure
        changed = False
        for r in reach.values():
            more = set().union(*(reach[x] for x in r)) - r if r else set()
            if more:
                r |= more
                changed = True
    cycles = sorted(m for m, r in reach.items() if m in r)
    assert not cycles, f"modules on an import cycle: {cycles}"
