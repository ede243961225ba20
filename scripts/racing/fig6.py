"""Redraw the racing paper's Fig. 6 from the published models' training curves, and nothing else.

    .venv/bin/python scripts/racing/fig6.py [--models docs/results/racing/models] [--out docs/results/racing]

``python -m racing.experiments`` draws the same plots (``racing.experiments.fig6``) at the end of a full
train-and-race run; this draws them alone, for models published another way (the GAIL/BC models of the
imitation retrain, published by ``scripts/racing/publish_imitation.py``). One curve per model in the
standard suite's racing agents, the mean over the seeds found: ``fig6_return.png``,
``fig6_episode_length.png`` and ``fig6_laps.png`` in ``--out``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def published_agents() -> list[str]:
    """The agents of the standard suite's racing/Oval-v0 cells that are evaluated from published models."""
    from benchmarks.runner.suites import load_suite

    (entry,) = [e for e in load_suite("standard").envs if e.env_id == "racing/Oval-v0"]
    return [a.name for a in entry.agents if a.name not in ("heuristic", "random")]


def main(argv: list[str] | None = None) -> None:
    from racing.experiments import fig6

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--models", default=str(ROOT / "docs/results/racing/models"))
    p.add_argument("--out", default=str(ROOT / "docs/results/racing"))
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    a = p.parse_args(argv)
    for path in fig6(published_agents(), a.seeds, a.models, Path(a.out)):
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
