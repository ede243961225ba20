"""The generic sections of ``drivebench report``: they know no suite.

``leaderboard`` is every env of the committed standard ``leaderboard.csv``;
``perf:SUITE`` is the table of ``docs/results/perf/SUITE.json``. Each suite's own
sections live in the module its ``Suite.report_module`` names, and use the same
helpers (:mod:`benchmarks.report`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from benchmarks.report import (
    STANDARD,
    ReportError,
    Sources,
    leaderboard_rows,
    number,
    pct,
    runs,
    section,
    source_line,
    table,
)

# --- the standard leaderboard ----------------------------------------------------------------------


def _board_cell(row: Mapping[str, str]) -> str:
    metric = row["metric"]
    fmt = pct if metric.endswith("_rate") else (lambda v: "n/a" if math.isnan(v) else f"{v:.2f}")
    value, lo, hi = number(row["value"]), number(row["ci_low"]), number(row["ci_high"])
    return fmt(value) if math.isnan(lo) else f"{fmt(value)} [{fmt(lo)}, {fmt(hi)}]"


@section("leaderboard")
def leaderboard(src: Sources) -> str:
    """The README's leaderboard: every env of ``leaderboard.csv`` (mode shares left to the full one)."""
    envs: dict[str, dict[str, dict[str, Mapping[str, str]]]] = {}
    for r in leaderboard_rows(src):
        if r["metric"].startswith("mode_share_"):
            continue
        envs.setdefault(r["env"], {}).setdefault(r["agent"], {})[r["metric"]] = r
    lines = [
        "Values are interquartile means (IQM) over runs (training seeds), with stratified-bootstrap 95 % "
        "confidence intervals in brackets (`docs/statistics.md`); `runs` is the number of seeds.",
        "",
    ]
    for env, per_agent in envs.items():
        episodes = sorted({r["episodes"] for r in runs(src, env)})
        lines += [f"**{env}** ({'/'.join(episodes)} evaluation episodes per run)", ""]
        metrics = list(dict.fromkeys(m for per in per_agent.values() for m in per))
        # a metric no run of the env has (e.g. the family's score on the seed scenario) is not a column
        metrics = [m for m in metrics if any(int(per[m]["n_runs"]) > 0 for per in per_agent.values() if m in per)]
        body = []
        for agent, per in per_agent.items():
            n = max(int(r["n_runs"]) for r in per.values())
            body.append([agent, str(n), *(_board_cell(per[m]) if m in per else "" for m in metrics)])
        lines += table(["agent", "runs", *metrics], body) + [""]
    lines.append(source_line(src, f"`{STANDARD}/leaderboard.csv`"))
    return "\n".join(lines)


# --- perf --------------------------------------------------------------------------------------------


def _rate(value: float) -> str:
    """A speed with three significant digits at least (``81.0``, ``2.0``, ``30,413``)."""
    return f"{value:,.0f}" if value >= 100 else f"{value:.1f}"


def perf_block(src: Sources, suite: str) -> str:
    """The table of one ``drivebench perf SUITE --out docs/results/perf/SUITE.json`` file."""
    rel = f"docs/results/perf/{suite}.json"
    doc = src.json(rel)
    try:
        rows, ratios, command = doc["rows"], doc.get("ratios", []), doc["command"]  # type: ignore[index]
        date, repeats, machine = doc.get("date", ""), doc.get("repeats", ""), doc.get("machine", {})  # type: ignore[union-attr]
        body = [[f"{r['label']}", _rate(float(r["steps_per_s"])), str(r["unit"])] for r in rows]
        body += [
            [
                f"{q.get('label', 'ratio')}: {q['numerator']} / {q['denominator']}",
                f"**{float(q['median']):.1f}x**",
                "per repeat " + ", ".join(f"{float(x):.1f}" for x in q.get("per_repeat", [])),
            ]
            for q in ratios
        ]
    except (KeyError, TypeError, ValueError) as exc:
        raise ReportError(
            f"{rel} does not have the perf schema (rows with label, steps_per_s, unit; ratios with "
            f"name, numerator, denominator, median): {exc!r}; rewrite it with `drivebench perf {suite} "
            f"--out {rel}`"
        ) from exc
    where = (
        "; ".join(f"{k} {' / '.join(map(str, v)) if isinstance(v, list) else v}" for k, v in machine.items())
        if isinstance(machine, dict)
        else str(machine)
    )
    lines = [
        *table(["measured", "median", "unit"], body),
        "",
        f"Median of {repeats} repeats, measured {str(date)[:10]} ({where or 'machine not recorded'}) by "
        f"`{command}`. Source: `{rel}`.",
    ]
    return "\n".join(lines)


@section("perf", argument=True)
def perf(src: Sources, suite: str) -> str:
    """``<!-- report:perf:SUITE -->``: the table of ``docs/results/perf/SUITE.json``."""
    return perf_block(src, suite)
