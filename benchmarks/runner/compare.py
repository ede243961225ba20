"""``drivebench compare A B``: did B improve on A? Per (env, agent, metric).

For each (env, agent, metric) present in both sweeps' ``runs.csv`` it reports the
IQM over runs of A and of B and the probability of improvement
``P(B better than A)``: the chance that a random run of B beats a random run of A
(ties count half), with "better" meaning lower for metrics such as
``collision_rate``. 0.5 means no difference; rliable suggests reading > 0.5 with a
CI excluding 0.5 as an improvement, so the bootstrap 95 % CI is given too.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.errors import DrivebenchError
from benchmarks.metrics import higher_is_better
from benchmarks.plugins import metrics_for
from benchmarks.runner.leaderboard import RUN_COLUMNS
from benchmarks.stats import iqm, probability_of_improvement

COMPARE_COLUMNS = ("env", "agent", "metric", "a", "b", "n_a", "n_b", "p_improvement", "p_low", "p_high")


def _runs(out: str | Path) -> list[dict[str, str]]:
    from benchmarks.io import read_csv

    path = Path(out) / "runs.csv"
    if not path.is_file():
        raise DrivebenchError(f"{path} does not exist: pass directories written by `drivebench run --out DIR`")
    return [r for r in read_csv(path) if r.get("status") == "ok"]


def _values(rows: Sequence[Mapping[str, str]]) -> dict[tuple[str, str, str], list[float]]:
    out: dict[tuple[str, str, str], list[float]] = {}
    for r in rows:
        for metric, text in r.items():
            if metric in RUN_COLUMNS or text in ("", None):
                continue
            v = float(text)
            if not math.isnan(v):
                out.setdefault((r["env"], r["agent"], metric), []).append(v)
    return out


def poi_ci(a: Sequence[float], b: Sequence[float], *, reps: int = 1000, seed: int = 0) -> tuple[float, float]:
    """Bootstrap 95 % CI of ``probability_of_improvement(b, a)``, resampling each side's runs."""
    x, y = np.asarray(b, float), np.asarray(a, float)
    rng = np.random.default_rng(seed)
    dist = []
    for _ in range(reps):
        xb = x[rng.integers(0, len(x), len(x))]
        yb = y[rng.integers(0, len(y), len(y))]
        diff = xb[:, None] - yb[None, :]
        dist.append(np.mean(diff > 0) + 0.5 * np.mean(diff == 0))
    low, high = np.percentile(dist, [2.5, 97.5])
    return float(low), float(high)


def compare(dir_a: str | Path, dir_b: str | Path) -> list[dict[str, Any]]:
    """Rows of the comparison of sweep ``dir_b`` against sweep ``dir_a``.

    ``p_improvement`` is empty for metrics with no known direction (mode shares).

    Raises:
        DrivebenchError: a directory has no ``runs.csv``, or the two share no
            (env, agent, metric).
    """
    va, vb = _values(_runs(dir_a)), _values(_runs(dir_b))
    keys = [k for k in va if k in vb]
    if not keys:
        raise DrivebenchError(f"{dir_a} and {dir_b} share no (env, agent, metric) with successful runs")
    rows = []
    for env, agent, metric in keys:
        a, b = va[(env, agent, metric)], vb[(env, agent, metric)]
        direction = higher_is_better(metrics_for(env), metric)
        row: dict[str, Any] = dict(
            env=env,
            agent=agent,
            metric=metric,
            a=iqm(a),
            b=iqm(b),
            n_a=len(a),
            n_b=len(b),
            p_improvement="",
            p_low="",
            p_high="",
        )
        if direction is not None:
            sa, sb = (a, b) if direction else ([-v for v in a], [-v for v in b])
            row["p_improvement"] = probability_of_improvement(sb, sa)
            row["p_low"], row["p_high"] = poi_ci(sa, sb)
        rows.append(row)
    return rows


def format_table(rows: Sequence[Mapping[str, Any]], label_a: str, label_b: str) -> str:
    """The comparison as a plain-text table."""
    header = f"{'env':<30} {'agent':<16} {'metric':<22} {'A':>10} {'B':>10}  P(B better than A) [95% CI]"
    lines = [f"A = {label_a}", f"B = {label_b}", "", header, "-" * len(header)]
    for r in rows:
        p = "" if r["p_improvement"] == "" else f"{r['p_improvement']:.2f} [{r['p_low']:.2f}, {r['p_high']:.2f}]"
        lines.append(f"{r['env']:<30} {r['agent']:<16} {r['metric']:<22} {r['a']:>10.4g} {r['b']:>10.4g}  {p}")
    return "\n".join(lines)


def write_comparison(path: str | Path, rows: Sequence[Mapping[str, Any]]) -> Path:
    """Write ``drivebench compare --csv``'s rows (columns :data:`COMPARE_COLUMNS`), atomically."""
    from benchmarks.io import write_csv

    return write_csv(path, rows, COMPARE_COLUMNS)
