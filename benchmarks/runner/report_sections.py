"""The generic sections of ``drivebench report``: they know no suite.

``leaderboard`` is every env of the committed standard ``leaderboard.csv``;
``perf:SUITE`` is the table of ``docs/results/perf/SUITE.json``. Each suite's own
sections live in the module its ``Suite.report_module`` names, and use the same
helpers (:mod:`benchmarks.report`).
"""

from __future__ import annotations

import math
import textwrap
from collections.abc import Mapping, Sequence

from benchmarks.metrics import higher_is_better
from benchmarks.plugins import metrics_for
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


# --- one metric, agents x envs --------------------------------------------------------------------


def _heads(envs: Sequence[str]) -> list[str]:
    """Column heads: the env IDs without their suite prefix, and without ``-v0`` when every env is a v0."""
    names = [e.split("/", 1)[-1] for e in envs]
    return [n.removesuffix("-v0") for n in names] if all(n.endswith("-v0") for n in names) else names


def _fmt_value(metric: str, value: float) -> str:
    if math.isnan(value):
        return "n/a"
    return pct(value) if metric.endswith("_rate") else f"{value:.2f}"


@section("matrix", argument=True)
def matrix(src: Sources, argument: str) -> str:
    """``<!-- report:matrix:METRIC@PREFIX -->``: the IQM of ``METRIC`` of every agent (rows) on every env of
    ``PREFIX/*`` that has it (columns), from the standard ``leaderboard.csv``; one number per cell.

    ``METRIC@PREFIX@ENV,ENV`` names the columns instead (in that order). ``METRIC+worst@...`` adds the
    worst training seed's value from ``runs.csv`` in brackets: a safety figure's IQM trims the seed that
    crashes. Each cell's CI and the runs behind it are in the leaderboard page, not in the cell.
    """
    parts = argument.split("@")
    if len(parts) not in (2, 3) or not parts[0] or not parts[1]:
        raise ReportError(
            f"matrix needs METRIC@PREFIX or METRIC@PREFIX@ENV,ENV (e.g. score@nearaccident), got {argument!r}"
        )
    metric, prefix = parts[0], parts[1]
    metric, worst = (metric.removesuffix("+worst"), True) if metric.endswith("+worst") else (metric, False)
    rows = [r for r in leaderboard_rows(src) if r["metric"] == metric and r["env"].startswith(prefix + "/")]
    rows = [r for r in rows if int(r["n_runs"] or 0) > 0]
    if not rows:
        raise ReportError(f"{STANDARD}/leaderboard.csv has no {metric!r} rows for envs {prefix}/*")
    envs = list(dict.fromkeys(r["env"] for r in rows))
    if len(parts) == 3:
        wanted = [e if "/" in e else f"{prefix}/{e}" for e in parts[2].split(",")]
        unknown = [e for e in wanted if e not in envs]
        if unknown:
            raise ReportError(f"matrix {argument!r}: no {metric!r} rows for {', '.join(unknown)}; known: {envs}")
        envs = wanted
    values = {(r["env"], r["agent"]): number(r["value"]) for r in rows}
    agents = list(dict.fromkeys(r["agent"] for r in rows if r["env"] in envs))
    higher = higher_is_better(metrics_for(envs[0]), metric)

    def cell(env: str, agent: str) -> str:
        if (env, agent) not in values:
            return ""
        text = _fmt_value(metric, values[(env, agent)])
        if worst:
            seeds = [
                number(r.get(metric))
                for r in src.csv(f"{STANDARD}/runs.csv")
                if (r["env"], r["agent"], r["status"]) == (env, agent, "ok") and not math.isnan(number(r.get(metric)))
            ]
            if len(seeds) > 1:
                text += f" ({_fmt_value(metric, min(seeds) if higher else max(seeds))})"
        return text

    body = [[a, *(cell(e, a) for e in envs)] for a in agents]
    what = f"IQM of `{metric}` over training seeds" + (", the worst seed in brackets" if worst else "")
    caption = f"{what}; 95 % CIs and the number of runs in `docs/results/standard.md`. " + source_line(
        src, f"`{STANDARD}/leaderboard.csv`" + (" and `runs.csv`" if worst else "")
    )
    return "\n".join([*table(["agent", *_heads(envs)], body), "", *textwrap.wrap(caption, 100, break_on_hyphens=False)])


@section("intervals", argument=True)
def intervals(src: Sources, argument: str) -> str:
    """``<!-- report:intervals:METRIC@PREFIX -->``: a grid of interval plots (IQM and 95 % CI per agent, sorted),
    one panel per env of ``PREFIX/*`` with ``METRIC``, drawn from the standard ``leaderboard.csv`` into
    ``plots/intervals-PREFIX-METRIC.png``, and the Markdown image of it (linked from a page in docs/results/)."""
    metric, _, prefix = argument.partition("@")
    if not metric or not prefix:
        raise ReportError(f"intervals needs METRIC@PREFIX (e.g. score@nearaccident), got {argument!r}")
    keep = ("env", "agent", "value", "ci_low", "ci_high")
    rows = [
        {k: r[k] for k in keep} | {"metric": metric}
        for r in leaderboard_rows(src)
        if r["metric"] == metric and r["env"].startswith(prefix + "/") and int(r["n_runs"] or 0) > 0
    ]
    if not rows:
        raise ReportError(f"{STANDARD}/leaderboard.csv has no {metric!r} rows for envs {prefix}/*")
    envs = list(dict.fromkeys(r["env"] for r in rows))
    rel = f"{STANDARD}/plots/intervals-{prefix}-{metric}.png"

    def draw(description: str) -> bytes:
        from benchmarks.runner.plots import interval_grid

        return interval_grid(rows, envs, metric, description)

    src.figure(rel, rows, draw)
    lines = [
        f"![{metric} of every agent on every {prefix} env: IQM and 95 % CI]({rel.removeprefix('docs/results/')})",
        "",
        *textwrap.wrap(
            "IQM over training seeds with its stratified-bootstrap 95 % CI, best at the top of each panel. "
            + source_line(src, f"`{STANDARD}/leaderboard.csv`"),
            100,
            break_on_hyphens=False,
        ),
    ]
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
