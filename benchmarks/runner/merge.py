"""``drivebench merge OUT SRC [SRC ...]``: one results directory from several sweeps' outputs.

A published leaderboard is often assembled from sweeps run at different times or on
different machines (one env re-run after its models were published, a Ray sweep beside
a local one). This merges their ``runs.csv``: rows are keyed by (env, agent, seed) and a
later source replaces an earlier one's row of the same key, so ``drivebench merge
docs/results/standard docs/results/standard runs/na-std`` swaps in the re-run cells and
keeps the rest. From the merged runs it rebuilds ``leaderboard.csv`` and
``leaderboard.md`` exactly as a sweep does (:mod:`benchmarks.runner.leaderboard`), and
the bar and mode-usage plots of the envs the later sources hold. ``manifest.json`` keeps every
source's invocations and adds a ``merges`` record: the sources, and how many rows each
gave. Everything is written atomically; the sources are only read (OUT may be one of
them). ``episodes.csv`` and ``timing.csv`` are not merged: a results directory holds
the run-level table; the per-episode rows stay in the sweep directories.

``--envs`` and ``--agents`` keep only those rows of every source, for example a
leaderboard's scripted rows that another sweep would only recompute:
``drivebench merge docs/results/standard --envs nearaccident/HaltingCar-v0 --agents
expert-timid oracle --out runs/scripted``.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from benchmarks.errors import ConfigError

KEY = ("env", "agent", "seed")


def _runs(source: Path) -> list[dict[str, str]]:
    from benchmarks.io import read_csv

    path = source / "runs.csv"
    if not path.is_file():
        raise ConfigError(f"{source} has no runs.csv: pass a sweep directory (drivebench run --out) or a results one")
    return read_csv(path)


def _as_run(row: dict[str, str]) -> dict[str, str]:
    """A ``runs.csv`` row as a sweep hands it to the leaderboard: the run columns, then its non-empty
    metrics in its suite's display order (a CSV row holds every column of its table)."""
    from benchmarks.plugins import metrics_for
    from benchmarks.runner.leaderboard import RUN_COLUMNS

    spec = metrics_for(row["env"])
    order = [m.name for m in spec.metrics] if spec is not None else []
    metrics = sorted(
        (k for k, v in row.items() if k not in RUN_COLUMNS and v != ""),
        key=lambda k: (k not in order, order.index(k) if k in order else 0),
    )
    return {**{k: row[k] for k in RUN_COLUMNS if k in row}, **{k: row[k] for k in metrics}}


def merge(
    out: str | Path,
    sources: Sequence[str | Path],
    *,
    command: Sequence[str] | None = None,
    envs: Sequence[str] | None = None,
    agents: Sequence[str] | None = None,
) -> dict[str, Any]:
    """Merge the ``runs.csv`` of ``sources`` (later ones win per (env, agent, seed)) into ``out``.

    Args:
        envs, agents: keep only the rows of these env IDs / agent names (``None``: all).

    Returns:
        ``{"runs": merged run rows, "leaderboard": its rows, "from": rows taken per source}``.

    Raises:
        ConfigError: no source, a source without ``runs.csv``, or an ``envs`` / ``agents``
            name that no source has a row of.
    """
    import sys

    from benchmarks.io import atomic_write_json, atomic_write_text, write_csv
    from benchmarks.runner import manifest as mf
    from benchmarks.runner.leaderboard import LEADERBOARD_COLUMNS, RUN_COLUMNS, _columns, leaderboard, markdown
    from benchmarks.runner.plots import write_leaderboard_plots

    if not sources:
        raise ConfigError("drivebench merge needs at least one source directory")
    paths = [Path(s) for s in sources]
    tables = [_runs(p) for p in paths]  # read everything before writing anything: OUT may be a source
    for column, wanted in (("env", envs), ("agent", agents)):
        if wanted is None:
            continue
        unknown = sorted(set(wanted) - {r[column] for rows in tables for r in rows})
        if unknown:
            raise ConfigError(
                f"--{column}s {', '.join(map(repr, unknown))}: no source has a row of it; "
                f"check the spelling against the sources' runs.csv"
            )
        tables = [[r for r in rows if r[column] in wanted] for rows in tables]
    manifests = [
        json.loads((p / "manifest.json").read_text()) if (p / "manifest.json").is_file() else {} for p in paths
    ]
    merged: dict[tuple[str, ...], dict[str, str]] = {}
    origin: dict[tuple[str, ...], int] = {}
    for i, rows in enumerate(tables):
        for row in rows:
            key = tuple(row[k] for k in KEY)
            merged[key] = row  # dict order: first appearance, so the first source's order is kept
            origin[key] = i
    runs = list(merged.values())
    board = leaderboard([_as_run(r) for r in runs])
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    write_csv(out / "runs.csv", runs, _columns(runs, RUN_COLUMNS))
    write_csv(out / "leaderboard.csv", board, LEADERBOARD_COLUMNS)
    atomic_write_text(out / "leaderboard.md", markdown(board))
    taken = [sum(1 for o in origin.values() if o == i) for i in range(len(paths))]
    invocations: list[dict[str, Any]] = []
    for m in manifests:
        for inv in m.get("invocations", []):
            if inv not in invocations:
                invocations.append(inv)
    earlier_merges = [r for m in manifests for r in m.get("merges", [])]
    manifest = {
        "suite": next((m["suite"] for m in manifests if m.get("suite")), None),
        "cells": len(runs),
        "invocations": invocations,
        "merges": [
            *[r for i, r in enumerate(earlier_merges) if r not in earlier_merges[:i]],
            {
                **mf.provenance(list(command) if command is not None else list(sys.argv)),
                "at": mf.now(),
                "sources": [
                    {"path": mf.portable(p.absolute()), "rows": len(t), "rows_kept": k}
                    for p, t, k in zip(paths, tables, taken, strict=True)
                ],
                **({"envs": list(envs)} if envs is not None else {}),
                **({"agents": list(agents)} if agents is not None else {}),
            },
        ],
    }
    atomic_write_json(out / "manifest.json", manifest)
    changed = sorted({row["env"] for rows in tables[1:] for row in rows})
    write_leaderboard_plots(out, board, changed)
    return {"runs": runs, "leaderboard": board, "from": taken}
