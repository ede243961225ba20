"""Plots of a sweep (matplotlib, Agg backend): learning curves, metric bars, mode usage.

Learning curves read each learned cell's ``model/training_curve.csv`` (columns
``timesteps`` and ``mean_return``, see docs/csv-schemas.md); cells without one are
skipped.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.plugins import metrics_for
from benchmarks.runner.cells import Cell, cell_dir

CURVE_FILE = "training_curve.csv"
ROLLING_WINDOW = 20
"""Rows averaged when a training curve has per-episode ``return`` instead of ``mean_return``."""


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def _slug(env_id: str) -> str:
    return env_id.replace("/", "-")


def read_curve(path: str | Path, window: int = ROLLING_WINDOW) -> tuple[np.ndarray, np.ndarray] | None:
    """``(timesteps, mean_return)`` of a training-curve CSV, or ``None`` if absent or unusable.

    The contract is a ``mean_return`` column. A file with only per-episode
    ``return`` values is accepted too: its running mean over the last ``window``
    rows is used.
    """
    from benchmarks.io import read_csv

    path = Path(path)
    if not path.is_file():
        return None
    rows = read_csv(path)
    if not rows or "timesteps" not in rows[0]:
        return None
    column = "mean_return" if "mean_return" in rows[0] else "return" if "return" in rows[0] else None
    if column is None:
        return None
    pairs = sorted((float(r["timesteps"]), float(r[column])) for r in rows)
    x, y = np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])
    if column == "return":
        cumsum = np.cumsum(np.insert(y, 0, 0.0))
        idx = np.arange(1, len(y) + 1)
        lo = np.maximum(idx - window, 0)
        y = (cumsum[idx] - cumsum[lo]) / (idx - lo)
    keep = ~np.isnan(y)
    return (x[keep], y[keep]) if keep.any() else None


def curve_band(
    curves: Sequence[tuple[np.ndarray, np.ndarray]], points: int = 50, seed: int = 0
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Mean over seeds of curves interpolated on a common grid, with a bootstrap 95 % band.

    The grid spans the timesteps every curve covers. With one curve the band is the curve.

    Returns:
        ``(grid, mean, low, high)``.
    """
    start = max(float(c[0][0]) for c in curves)
    stop = min(float(c[0][-1]) for c in curves)
    grid = np.linspace(start, stop, points) if stop > start else np.array([start])
    ys = np.stack([np.interp(grid, x, y) for x, y in curves])  # (seeds, points)
    mean = ys.mean(axis=0)
    if len(curves) == 1:
        return grid, mean, mean, mean
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, len(curves), size=(1000, len(curves)))
    boot = ys[idx].mean(axis=1)  # (reps, points)
    low, high = np.percentile(boot, [2.5, 97.5], axis=0)
    return grid, mean, low, high


def write_plots(out: str | Path, cells: Sequence[Cell], leaderboard: Sequence[Mapping[str, Any]]) -> list[Path]:
    """Write every plot of the sweep under ``out/plots/`` and return their paths."""
    plt = _pyplot()
    plots = Path(out) / "plots"
    plots.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    env_ids = list(dict.fromkeys(c.env_id for c in cells))
    for env_id in env_ids:
        written += _learning_curves(plt, plots, env_id, [c for c in cells if c.env_id == env_id], out)
    return written + write_leaderboard_plots(out, leaderboard, env_ids)


def write_leaderboard_plots(
    out: str | Path, leaderboard: Sequence[Mapping[str, Any]], env_ids: Sequence[str]
) -> list[Path]:
    """The plots drawn from leaderboard rows alone (metric bars, mode usage) of ``env_ids``, under ``out/plots/``."""
    plt = _pyplot()
    plots = Path(out) / "plots"
    plots.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    for env_id in env_ids:
        rows = [r for r in leaderboard if r["env"] == env_id]
        written += _bars(plt, plots, env_id, rows)
        written += _mode_usage(plt, plots, env_id, rows)
    return written


def _save(plt: Any, fig: Any, path: Path) -> Path:
    import io

    from benchmarks.io import atomic_write_bytes

    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=110, bbox_inches="tight", metadata={"Software": None})
    plt.close(fig)
    return atomic_write_bytes(path, buffer.getvalue())


def _learning_curves(plt: Any, plots: Path, env_id: str, cells: Sequence[Cell], out: str | Path) -> list[Path]:
    by_agent: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {}
    for cell in cells:
        curve = read_curve(cell_dir(out, cell) / "model" / CURVE_FILE)
        if curve is not None and (cell_dir(out, cell) / "done").is_file():
            by_agent.setdefault(cell.agent, []).append(curve)
    if not by_agent:
        return []
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for agent, curves in by_agent.items():
        grid, mean, low, high = curve_band(curves)
        (line,) = ax.plot(grid, mean, label=f"{agent} ({len(curves)} seeds)")
        ax.fill_between(grid, low, high, color=line.get_color(), alpha=0.2)
    ax.set_xlabel("training timesteps")
    ax.set_ylabel("mean episode return")
    ax.set_title(f"{env_id}: learning curves (mean, bootstrap 95 % CI over seeds)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return [_save(plt, fig, plots / f"{_slug(env_id)}__learning_curves.png")]


def interval_panel(ax: Any, rows: Sequence[Mapping[str, Any]], metric: str, higher: bool | None, title: str) -> None:
    """One interval plot (rliable style): each agent's IQM as a point with its 95 % CI as a bar, best at the top."""
    sel = [r for r in rows if r["metric"] == metric and not math.isnan(float(r["value"]))]
    sign = -1.0 if higher is False else 1.0  # best first: highest, or lowest where lower is better
    sel = sorted(sel, key=lambda r: sign * float(r["value"]))
    y = np.arange(len(sel))
    values = np.array([float(r["value"]) for r in sel])
    low = np.array([float(r["ci_low"]) for r in sel])
    high = np.array([float(r["ci_high"]) for r in sel])
    low, high = np.where(np.isnan(low), values, low), np.where(np.isnan(high), values, high)
    ax.errorbar(values, y, xerr=np.vstack([values - low, high - values]), fmt="o", color="#4C72B0", capsize=3)
    ax.set_yticks(y, [str(r["agent"]) for r in sel], fontsize=8)
    ax.set_title(title, fontsize=9)
    ax.grid(axis="x", alpha=0.3)
    ax.tick_params(axis="x", labelsize=8)


def _bars(plt: Any, plots: Path, env_id: str, rows: Sequence[Mapping[str, Any]]) -> list[Path]:
    """Each headline metric as an interval plot (point and CI per agent, sorted), not bars from zero."""
    from benchmarks.metrics import higher_is_better

    spec = metrics_for(env_id)
    metrics = list(spec.headline) if spec is not None else ["mean_return"]
    written = []
    for metric in metrics:
        sel = [r for r in rows if r["metric"] == metric and not math.isnan(float(r["value"]))]
        if not sel:
            continue
        fig, ax = plt.subplots(figsize=(6, 0.32 * len(sel) + 1.2))
        interval_panel(ax, sel, metric, higher_is_better(spec, metric), f"{env_id}: {metric} (IQM, 95 % CI)")
        ax.set_xlabel(metric)
        written.append(_save(plt, fig, plots / f"{_slug(env_id)}__{metric}.png"))
    return written


def interval_grid(rows: Sequence[Mapping[str, Any]], envs: Sequence[str], metric: str, description: str) -> bytes:
    """A grid of interval plots of ``metric``, one panel per env: the PNG's bytes, ``description`` in its text chunk."""
    import io

    from benchmarks.metrics import higher_is_better

    plt = _pyplot()
    columns = min(3, len(envs))
    lines = math.ceil(len(envs) / columns)
    agents = max(len({r["agent"] for r in rows if r["env"] == e and r["metric"] == metric}) for e in envs)
    fig, axes = plt.subplots(lines, columns, figsize=(4.2 * columns, (0.3 * agents + 1.0) * lines), squeeze=False)
    for ax, env in zip(axes.flat, envs, strict=False):
        env_rows = [r for r in rows if r["env"] == env]
        interval_panel(ax, env_rows, metric, higher_is_better(metrics_for(env), metric), env.split("/", 1)[-1])
    for ax in list(axes.flat)[len(envs) :]:
        ax.set_visible(False)
    fig.suptitle(
        f"{metric}: IQM over training seeds and its stratified-bootstrap 95 % CI, best at the top", fontsize=10
    )
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=100, metadata={"Software": None, "Description": description})
    plt.close(fig)
    return buffer.getvalue()


def _mode_usage(plt: Any, plots: Path, env_id: str, rows: Sequence[Mapping[str, Any]]) -> list[Path]:
    shares = [r for r in rows if str(r["metric"]).startswith("mode_share_")]
    if not shares:
        return []
    agents = list(dict.fromkeys(str(r["agent"]) for r in shares))
    modes = list(dict.fromkeys(str(r["metric"])[len("mode_share_") :] for r in shares))
    fig, ax = plt.subplots(figsize=(max(4.0, 1.2 * len(agents) + 2), 4))
    bottom = np.zeros(len(agents))
    for mode in modes:
        vals = np.array(
            [
                next(
                    (float(r["value"]) for r in shares if r["agent"] == a and r["metric"] == f"mode_share_{mode}"), 0.0
                )
                for a in agents
            ]
        )
        vals = np.nan_to_num(vals)
        ax.bar(agents, vals, bottom=bottom, label=mode)
        bottom += vals
    ax.set_ylabel("share of high-level decisions (IQM over seeds)")
    ax.set_title(f"{env_id}: mode usage")
    ax.legend(fontsize=8)
    return [_save(plt, fig, plots / f"{_slug(env_id)}__mode_usage.png")]
