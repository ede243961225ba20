"""Comparisons and verdicts on the seed scenario's runs (``runs.csv`` rows of ``nearaccident/Intersection-v0``).

Each function takes run rows as the runner writes them (one dict of strings per run)
and returns numbers or a verdict; ``nearaccident.report.seed`` places them in a page.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from benchmarks.report import by_agent, number

Rows = Sequence[Mapping[str, str]]

OUTCOME_METRICS = ("success_rate", "collision_rate", "timeout_rate", "mean_time_s", "mean_return")
"""The metrics two agents must share on every seed to be called identical."""

HRL_TIME_RATIO_TARGET = 1.25
"""The project's target for ``hrl``: at most 1.25x the oracle's mean time on every seed, with no collision."""


def same_runs(a: Rows, b: Rows, metrics: Sequence[str] = OUTCOME_METRICS) -> bool:
    """Whether two agents' runs (each sorted by seed) have the same seeds and the same ``metrics`` on each."""
    return len(a) == len(b) and all(
        ra["seed"] == rb["seed"] and all(number(ra[m]) == number(rb[m]) for m in metrics)
        for ra, rb in zip(a, b, strict=True)
    )


def same_outcome_seeds(a: Rows, b: Rows) -> int:
    """On how many seeds (pairing the runs in order) two agents have the same success and collision rates."""
    return sum(
        number(x["success_rate"]) == number(y["success_rate"])
        and number(x["collision_rate"]) == number(y["collision_rate"])
        for x, y in zip(a, b, strict=True)
    )


@dataclass(frozen=True)
class Counts:
    """Episode outcomes pooled over runs."""

    episodes: int
    successes: int
    collisions: int
    timeouts: int


def counts(rows: Rows) -> Counts:
    """Pooled episode outcomes over ``rows`` (each rate times its run's episodes, rounded)."""
    n = s = c = t = 0
    for r in rows:
        e = int(r["episodes"])
        n += e
        s += round(number(r["success_rate"]) * e)
        c += round(number(r["collision_rate"]) * e)
        t += round(number(r["timeout_rate"]) * e)
    return Counts(n, s, c, t)


def time_ratios(rows: Rows, agent: str) -> list[float]:
    """Per seed, ``agent``'s mean time over the oracle's (same seed, so the same start states); NaN without one."""
    oracle = {r["seed"]: number(r["mean_time_s"]) for r in by_agent(rows, "oracle")}
    return [number(r["mean_time_s"]) / oracle.get(r["seed"], math.nan) for r in by_agent(rows, agent)]


def collision_upper_bound(collisions: int, episodes: int, confidence: float = 0.95) -> float:
    """One-sided Clopper-Pearson upper bound on a collision rate from ``collisions`` of ``episodes``."""
    from scipy import stats

    if collisions >= episodes:
        return 1.0
    return float(stats.beta.ppf(confidence, collisions + 1, episodes - collisions))


@dataclass(frozen=True)
class HrlTarget:
    """``hrl`` against its target on the seed scenario."""

    met: bool
    """No collision on any seed, and every seed's time ratio to the oracle at most the target."""
    counts: Counts
    """``hrl``'s pooled outcomes."""
    ratios: list[float]
    """Per seed, ``hrl``'s mean time over the oracle's."""
    collision_bound: float
    """One-sided Clopper-Pearson 95 % upper bound on the pooled collision rate."""


def hrl_target(rows: Rows) -> HrlTarget:
    """``hrl``'s verdict against :data:`HRL_TIME_RATIO_TARGET` and no collision, from one env's run rows."""
    hrl = by_agent(rows, "hrl")
    pooled = counts(hrl)
    ratios = time_ratios(rows, "hrl")
    met = all(number(r["collision_rate"]) == 0 for r in hrl) and all(x <= HRL_TIME_RATIO_TARGET for x in ratios)
    return HrlTarget(met, pooled, ratios, collision_upper_bound(pooled.collisions, pooled.episodes))
