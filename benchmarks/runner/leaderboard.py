"""Tidy CSVs and the leaderboard, rebuilt from the per-cell files of a sweep.

Aggregates are always rebuilt from ``DIR/cells/*`` (never appended to), in the
sweep's fixed cell order, so a resumed sweep neither duplicates nor loses rows and
two runs of the same command write byte-identical files. Timing lives only in
``timing.csv``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from benchmarks.runner.cells import Cell, read_cell
from benchmarks.stats import iqm, stratified_bootstrap_ci

RUN_COLUMNS = ("env", "agent", "seed", "budget", "episodes", "eval_seed", "status", "error")
LEADERBOARD_COLUMNS = ("env", "agent", "metric", "value", "ci_low", "ci_high", "n_runs", "worst")
"""``worst``: the worst run's value (the lowest if higher is better, else the highest; empty if the
metric has no direction). An IQM trims the tails, so a safety figure needs the seed that crashes."""
TABLE_COLUMNS = 5
"""Metrics per table of ``leaderboard.md``: wider tables scroll sideways in a browser (1280 px)."""
CI_COLUMNS = 4
"""Metrics per table of CIs, whose cells are twice as wide."""
TIMING_COLUMNS = ("env", "agent", "seed", "train_s", "eval_s")
BOOTSTRAP_SEED = 0


def collect(
    out: str | Path, cells: Sequence[Cell]
) -> tuple[list[dict[str, Any]], list[dict[str, Any]], list[dict[str, Any]]]:
    """Read every cell's files: ``(episode rows, run rows, timing rows)`` in cell order.

    Cells never run (e.g. the sweep was interrupted) are left out; failed cells get a
    run row with ``status=failed`` and their error, and no episode rows.
    """
    episodes: list[dict[str, Any]] = []
    runs: list[dict[str, Any]] = []
    timing: list[dict[str, Any]] = []
    for cell in cells:
        state = read_cell(out, cell)
        if state is None:
            continue
        episodes.extend(state["episodes"])
        runs.append(
            {
                "env": cell.env_id,
                "agent": cell.agent,
                "seed": cell.seed,
                "budget": cell.budget,
                "episodes": cell.episodes,
                "eval_seed": cell.eval_seed,
                "status": state["status"],
                "error": state["error"],
                **state["metrics"],
            }
        )
        timing.append(
            {
                "env": cell.env_id,
                "agent": cell.agent,
                "seed": cell.seed,
                "train_s": state["timing"].get("train_s", ""),
                "eval_s": state["timing"].get("eval_s", ""),
            }
        )
    return episodes, runs, timing


def _float(value: Any) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def leaderboard(runs: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """One row per (env, agent, metric): IQM over successful runs and its bootstrap 95 % CI.

    Runs whose value of a metric is NaN (e.g. no lap finished) are left out of that
    metric; ``n_runs`` counts the runs used.
    """
    from benchmarks.metrics import higher_is_better
    from benchmarks.plugins import metrics_for

    groups: dict[tuple[str, str], list[Mapping[str, Any]]] = {}
    for row in runs:
        if row.get("status") == "ok":
            groups.setdefault((str(row["env"]), str(row["agent"])), []).append(row)
    rows: list[dict[str, Any]] = []
    for (env, agent), members in groups.items():
        metrics: dict[str, None] = {}
        for m in members:
            metrics.update(dict.fromkeys(k for k in m if k not in RUN_COLUMNS))
        for metric in metrics:
            values = [_float(m.get(metric)) for m in members]
            values = [v for v in values if not math.isnan(v)]
            if not values:
                rows.append(
                    dict(
                        env=env,
                        agent=agent,
                        metric=metric,
                        value=math.nan,
                        ci_low=math.nan,
                        ci_high=math.nan,
                        n_runs=0,
                        worst=math.nan,
                    )
                )
                continue
            low, high = stratified_bootstrap_ci(values, iqm, seed=BOOTSTRAP_SEED)
            direction = higher_is_better(metrics_for(env), metric)
            worst = math.nan if direction is None else (min(values) if direction else max(values))
            rows.append(
                dict(
                    env=env,
                    agent=agent,
                    metric=metric,
                    value=iqm(values),
                    ci_low=low,
                    ci_high=high,
                    n_runs=len(values),
                    worst=worst,
                )
            )
    return rows


def _fmt(value: float, metric: str) -> str:
    if math.isnan(value):
        return "n/a"
    if metric.endswith("_rate") or metric.startswith("mode_share_"):
        return f"{100 * value:.1f} %"
    return f"{value:.2f}"


def _is_safety(metric: str, env: str) -> bool:
    """A rate where lower is better (collisions, timeouts, cars not finishing): its worst seed is shown."""
    from benchmarks.metrics import higher_is_better
    from benchmarks.plugins import metrics_for

    return metric.endswith("_rate") and higher_is_better(metrics_for(env), metric) is False


def markdown(rows: Sequence[Mapping[str, Any]]) -> str:
    """The leaderboard as Markdown, per env: the IQMs (one number per cell), their 95 % CIs, and the worst
    seed of the safety rates, each in tables of at most :data:`TABLE_COLUMNS` metrics; mode shares apart."""
    envs: dict[str, dict[str, dict[str, Mapping[str, Any]]]] = {}
    for r in rows:
        envs.setdefault(str(r["env"]), {}).setdefault(str(r["agent"]), {})[str(r["metric"])] = r
    parts: list[str] = []

    def tables(title: str, by_agent: dict, metrics: list[str], cell: Any, runs: bool = False, width: int = 0) -> None:
        width = width or TABLE_COLUMNS
        for start in range(0, len(metrics), width):
            chunk = metrics[start : start + width]
            parts.append(f"{title}\n")
            parts.append("| agent |" + (" runs |" if runs else "") + "".join(f" {m} |" for m in chunk))
            parts.append("|---|" + ("---|" if runs else "") + "---|" * len(chunk))
            for agent, per in by_agent.items():
                n = f" {max(int(r['n_runs']) for r in per.values())} |" if runs else ""
                parts.append(f"| {agent} |{n}" + "".join(f" {cell(per.get(m), m)} |" for m in chunk))
            parts.append("")

    def iqm_cell(r: Mapping[str, Any] | None, metric: str) -> str:
        return "" if r is None else _fmt(_float(r["value"]), metric)

    def ci_cell(r: Mapping[str, Any] | None, metric: str) -> str:
        if r is None or math.isnan(_float(r["ci_low"])):
            return ""
        return f"{_fmt(_float(r['ci_low']), metric)} – {_fmt(_float(r['ci_high']), metric)}"

    def worst_cell(r: Mapping[str, Any] | None, metric: str) -> str:
        return "" if r is None or math.isnan(_float(r.get("worst"))) else _fmt(_float(r["worst"]), metric)

    for env, by_agent in envs.items():
        metrics: dict[str, None] = {}
        for per in by_agent.values():  # a metric no run of the env has (n_runs 0 everywhere) is no column
            metrics.update(dict.fromkeys(m for m, r in per.items() if int(r["n_runs"]) > 0))
        fixed = [m for m in metrics if not m.startswith("mode_share_")]
        shares = [m for m in metrics if m.startswith("mode_share_")]
        parts.append(f"### {env}\n")
        tables("IQM over runs (seeds); `runs`: successful runs of the agent", by_agent, fixed, iqm_cell, runs=True)
        tables("Stratified-bootstrap 95 % CI of each IQM", by_agent, fixed, ci_cell, width=CI_COLUMNS)
        safety = [m for m in fixed if _is_safety(m, env)]
        if safety:
            tables("The worst run (seed) of each safety rate: the IQM trims it", by_agent, safety, worst_cell)
        if shares:
            tables("Share of each mode (hierarchical agents), IQM over runs", by_agent, shares, iqm_cell)
    return "\n".join(parts)


def key_metric(env: str, rows: Sequence[Mapping[str, Any]]) -> str | None:
    """The metric ``drivebench run`` shows for ``env``: the first of its suite's ``key`` (then headline, then
    every metric) that some agent has a value of; ``None`` if the env has no value at all."""
    from benchmarks.plugins import metrics_for

    spec = metrics_for(env)
    preferred = [*spec.key, *spec.headline, *(m.name for m in spec.metrics)] if spec is not None else []
    present = [str(r["metric"]) for r in rows if r["env"] == env and int(r["n_runs"]) > 0]
    for metric in [*preferred, *present]:
        if metric in present and not all(math.isnan(_float(r["value"])) for r in rows if r["metric"] == metric):
            return metric
    return None


def terminal_summary(rows: Sequence[Mapping[str, Any]], width: int = 120) -> str:
    """``drivebench run``'s summary: per env, its key metric's IQM and 95 % CI per agent, best first.

    Every line fits ``width`` columns; the full leaderboard is ``leaderboard.md``.
    """
    from benchmarks.metrics import higher_is_better
    from benchmarks.plugins import metrics_for

    out: list[str] = []
    for env in dict.fromkeys(str(r["env"]) for r in rows):
        metric = key_metric(env, rows)
        if metric is None:
            continue
        mine = [r for r in rows if r["env"] == env and r["metric"] == metric and int(r["n_runs"]) > 0]
        higher = higher_is_better(metrics_for(env), metric)
        spec = metrics_for(env)
        unit = (spec.metric(metric).unit if spec is not None and spec.metric(metric) is not None else "") or ""
        direction = {True: "higher is better", False: "lower is better"}.get(higher, "")
        head = f"{env}: {metric}" + (f" [{unit}]" if unit and unit != "count" else "")
        out.append((head + f", IQM [95 % CI] over runs{'; ' + direction if direction else ''}")[:width])
        sign = -1.0 if higher else 1.0
        ranked = sorted(mine, key=lambda r: math.inf if math.isnan(_float(r["value"])) else sign * _float(r["value"]))
        name_w = min(max(len(str(r["agent"])) for r in ranked), 40)
        for r in ranked:
            v, lo, hi = _float(r["value"]), _float(r["ci_low"]), _float(r["ci_high"])
            ci = "" if math.isnan(lo) else f"[{_fmt(lo, metric)}, {_fmt(hi, metric)}]"
            runs = f"{r['n_runs']} run" + ("s" if int(r["n_runs"]) != 1 else "")
            out.append(f"  {str(r['agent'])[:name_w]:<{name_w}}  {_fmt(v, metric):>10}  {ci:<24}  {runs}"[:width])
        out.append("")
    return "\n".join(out)


def write_outputs(out: str | Path, cells: Sequence[Cell]) -> dict[str, Any]:
    """Rebuild ``episodes.csv``, ``runs.csv``, ``timing.csv``, ``leaderboard.csv`` and ``leaderboard.md``.

    Returns:
        ``{"runs": run rows, "leaderboard": leaderboard rows}``.
    """
    from benchmarks.io import atomic_write_text, write_csv

    out = Path(out)
    episodes, runs, timing = collect(out, cells)
    board = leaderboard(runs)
    if episodes:
        write_csv(out / "episodes.csv", episodes)
    else:
        atomic_write_text(out / "episodes.csv", "")
    write_csv(out / "runs.csv", runs, _columns(runs, RUN_COLUMNS))
    write_csv(out / "timing.csv", timing, TIMING_COLUMNS)
    write_csv(out / "leaderboard.csv", board, LEADERBOARD_COLUMNS)
    atomic_write_text(out / "leaderboard.md", markdown(board))
    return {"runs": runs, "leaderboard": board}


def _columns(rows: Sequence[Mapping[str, Any]], first: Sequence[str]) -> list[str]:
    seen: dict[str, None] = dict.fromkeys(first)
    for row in rows:
        seen.update(dict.fromkeys(row))
    return list(seen)


def write_episodes(out: str | Path, records: Sequence[Mapping[str, Any]]) -> Path:
    """``drivebench eval --out DIR``'s ``DIR/episodes.csv``, the runner's episode schema (docs/csv-schemas.md)."""
    from benchmarks.io import write_csv

    return write_csv(Path(out) / "episodes.csv", records)
