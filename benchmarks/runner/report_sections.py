"""The generic sections of ``drivebench report`` and the helpers every section uses.

Generic: they know no suite. ``leaderboard`` is every env of the committed standard
``leaderboard.csv``; ``perf:SUITE`` is the table of ``docs/results/perf/SUITE.json``.
The pages' suite-specific sections (``docs/report/*.py``) read the same committed
outputs through :class:`~benchmarks.runner.report.Sources` and format them with the
helpers here, so every block states its statistic and the command behind its data
(:func:`source_line`) the same way.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence

from benchmarks.runner.report import ReportError, Sources, section
from benchmarks.stats import t_interval

STANDARD = "docs/results/standard"


# --- reading the committed outputs ------------------------------------------------------------


def number(value: str | float | None) -> float:
    """A CSV cell as a float; empty and non-numeric cells are NaN."""
    if value is None or value == "":
        return math.nan
    try:
        return float(value)
    except ValueError:
        return math.nan


def runs(src: Sources, env: str) -> list[dict[str, str]]:
    """The successful run rows of ``env`` in ``runs.csv``, in file order."""
    rows = [r for r in src.csv(f"{STANDARD}/runs.csv") if r["env"] == env and r["status"] == "ok"]
    if not rows:
        raise ReportError(f"{STANDARD}/runs.csv has no successful run of {env}")
    return rows


def agents_of(rows: Iterable[Mapping[str, str]]) -> list[str]:
    """Agent names in first-seen order."""
    return list(dict.fromkeys(r["agent"] for r in rows))


def by_agent(rows: Sequence[Mapping[str, str]], agent: str) -> list[Mapping[str, str]]:
    """``agent``'s rows sorted by seed."""
    found = sorted((r for r in rows if r["agent"] == agent), key=lambda r: int(r["seed"]))
    if not found:
        raise ReportError(f"{STANDARD}/runs.csv has no run of agent {agent!r}; known: {', '.join(agents_of(rows))}")
    return found


def column(rows: Sequence[Mapping[str, str]], name: str) -> list[float]:
    """Column ``name`` of ``rows`` as floats."""
    return [number(r.get(name)) for r in rows]


def command_line(src: Sources) -> str:
    """The invocation that wrote the standard outputs (the last in manifest.json), with its date and commit."""
    manifest = src.json(f"{STANDARD}/manifest.json")
    invocations = manifest.get("invocations") if isinstance(manifest, dict) else None
    if not invocations:
        raise ReportError(f"{STANDARD}/manifest.json has no invocations; it is written by `drivebench run`")
    merges = manifest.get("merges") or []
    if merges:  # assembled by drivebench merge: name the merge, the sweeps are in the manifest
        m = merges[-1]
        sweeps = ", ".join(f"`{x['path']}`" for x in m["sources"])
        return (
            f"`{' '.join(m['command'])}` ({str(m.get('at', ''))[:10]}, commit "
            f"`{str((m.get('git') or {}).get('commit', ''))[:7]}`: {sweeps}, later sweeps' rows replacing earlier ones; "
            f"the {len(invocations)} `drivebench run` invocations behind them are in `{STANDARD}/manifest.json`)"
        )
    last = invocations[-1]
    command = " ".join(last["command"])
    date = str(last.get("end") or last.get("start") or "")[:10]
    commit = str((last.get("git") or {}).get("commit", ""))[:7]
    earlier = len(invocations) - 1
    more = f"; {earlier} earlier invocation(s) into the same directory" if earlier else ""
    return f"`{command}` ({date}, commit `{commit}`{more}; all in `{STANDARD}/manifest.json`)"


def source_line(src: Sources, files: str) -> str:
    """The provenance line every standard-run block ends with."""
    return f"Source: {files}, written by {command_line(src)}."


def leaderboard_rows(src: Sources) -> list[dict[str, str]]:
    """Rows of the committed ``leaderboard.csv``."""
    return src.csv(f"{STANDARD}/leaderboard.csv")


def iqm(src: Sources, env: str, agent: str, metric: str) -> float:
    """The leaderboard value (IQM over runs) of one (env, agent, metric)."""
    for r in leaderboard_rows(src):
        if (r["env"], r["agent"], r["metric"]) == (env, agent, metric):
            return number(r["value"])
    raise ReportError(f"{STANDARD}/leaderboard.csv has no row ({env}, {agent}, {metric})")


# --- formatting -----------------------------------------------------------------------------------


def pct(value: float, digits: int = 1) -> str:
    """A rate as a percentage, ``n/a`` for NaN."""
    return "n/a" if math.isnan(value) else f"{100 * value:.{digits}f} %"


def pm(values: Sequence[float], digits: int = 2, scale: float = 1.0) -> str:
    """``mean ± t half-width`` over the finite ``values``; one value alone has no ±, none is ``n/a``."""
    mean, half = t_interval([v * scale for v in values])
    if math.isnan(mean):
        return "n/a"
    return f"{mean:.{digits}f}" if math.isnan(half) else f"{mean:.{digits}f} ± {half:.{digits}f}"


def mean(values: Sequence[float]) -> float:
    """Mean of the finite values (NaN if none)."""
    return t_interval(values)[0]


def per_seed(values: Sequence[float], fmt: str = "{:.3f}") -> str:
    """Per-seed values joined with `` / ``."""
    return " / ".join("n/a" if math.isnan(v) else fmt.format(v) for v in values)


def table(header: Sequence[str], rows: Iterable[Sequence[str]]) -> list[str]:
    """A Markdown table."""
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(row) + " |" for row in rows]
    return out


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
