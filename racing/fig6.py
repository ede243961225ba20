"""The racing paper's Fig. 6 from published models' training curves: return, episode length and laps.

    python -m racing.fig6 [--models docs/results/racing/models] [--out docs/results/racing]

One curve per model (every ``<agent>_s<seed>/training_curve.csv`` under ``--models``), the
mean over its seeds on the steps every seed covers; a panel per algorithm (the agent name's
first part, ``ppo`` or ``sac``: their budgets differ about 7x). Writes ``fig6_return.png``,
``fig6_episode_length.png`` and ``fig6_laps.png`` (laps per car-episode, since training
races have a fixed length) into ``--out``.
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from benchmarks.errors import ConfigError
from benchmarks.io import read_csv

PANELS = (
    ("mean_return", "fig6_return.png"),
    ("mean_episode_length", "fig6_episode_length.png"),
    ("mean_laps", "fig6_laps.png"),
)
"""(training-curve column, file name) of each figure."""


def curves(models: str | Path) -> dict[str, list[list[dict[str, str]]]]:
    """Per agent, the rows of each seed's ``training_curve.csv`` under ``models``, agents in name order.

    Raises:
        ConfigError: ``models`` holds no ``<agent>_s<seed>/training_curve.csv``.
    """
    out: dict[str, list[list[dict[str, str]]]] = {}
    for f in sorted(Path(models).glob("*_s*/training_curve.csv")):
        agent = f.parent.name.rpartition("_s")[0]
        out.setdefault(agent, []).append(read_csv(f))
    if not out:
        raise ConfigError(
            f"{models} holds no <agent>_s<seed>/training_curve.csv; pass --models a published models directory"
        )
    return out


def mean_curve(
    runs: Sequence[Sequence[Mapping[str, str]]], column: str, points: int = 100
) -> tuple[np.ndarray, np.ndarray]:
    """The mean over ``runs`` of ``column`` against ``timesteps``, interpolated on the steps every run covers.

    Rows whose ``column`` is empty or NaN are skipped; a run without any is left out. Empty arrays if none is left.
    """
    pairs = []
    for rows in runs:
        kept = [r for r in rows if r.get(column) not in (None, "", "nan")]
        if kept:
            pairs.append((np.array([float(r["timesteps"]) for r in kept]), np.array([float(r[column]) for r in kept])))
    if not pairs:
        return np.empty(0), np.empty(0)
    grid = np.linspace(0, min(t.max() for t, _ in pairs), points)
    return grid, np.mean([np.interp(grid, t, y) for t, y in pairs], axis=0)


def draw(models: str | Path, out: str | Path) -> list[Path]:
    """Draw the three figures of ``models``' curves into ``out``; the paths written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    found = curves(models)
    families = sorted({a.split("-")[0] for a in found})
    written = []
    for column, name in PANELS:
        fig, axes = plt.subplots(1, len(families), figsize=(5 * len(families), 4), squeeze=False)
        for ax, family in zip(axes[0], families, strict=True):
            for agent, runs in found.items():
                if agent.split("-")[0] != family:
                    continue
                x, y = mean_curve(runs, column)
                if len(x):
                    ax.plot(x, y, label=f"{agent} ({len(runs)} seeds)")
            ax.set_title(family)
            ax.set_xlabel("training steps (agent transitions)")
            ax.set_ylabel(column.replace("_", " ") + " per car-episode")
            ax.legend(fontsize=7)
        fig.tight_layout()
        path = Path(out) / name
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=100)
        plt.close(fig)
        written.append(path)
    return written


def main(argv: list[str] | None = None) -> None:
    """``python -m racing.fig6 [--models DIR] [--out DIR]``."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--models", default="docs/results/racing/models", help="published models: <agent>_s<seed>/")
    p.add_argument("--out", default="docs/results/racing", help="where the three PNGs go")
    a = p.parse_args(argv)
    for path in draw(a.models, a.out):
        print(path)


if __name__ == "__main__":
    main()
