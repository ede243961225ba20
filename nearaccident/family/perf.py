"""Speed of every family scenario, timed beside stock ``intersection-v0`` by ``drivebench perf nearaccident``.

:func:`works` gives one timed workload per scenario, which :mod:`nearaccident.perf`
adds to its ``timed_repeats`` call beside Intersection-v0 and the stock
``intersection-v0`` workload, and :func:`family_rows` turns the rates into
:class:`benchmarks.perf.Row` rows plus one ratio per scenario against the stock row.
All are driven by the same seeded random throttles. The family's own costs are all in
it: occlusion tests, noise and the 5-frame history.
"""

from __future__ import annotations

from collections.abc import Callable

import gymnasium as gym

import nearaccident.family as family
from benchmarks.perf import Row
from nearaccident.perf import random_steps

UNIT = "env-steps/s"


def works(steps: int) -> dict[str, Callable[[], int]]:
    """``{env_id: work}`` for :func:`benchmarks.perf.timed_repeats`: each scenario made, warmed up, stepped ``steps`` times."""
    out = {}
    for env_id in family.FAMILY_ENV_IDS:
        env = gym.make(env_id)
        random_steps(env, 50, 0)  # warm-up
        out[env_id] = lambda e=env: random_steps(e, steps, 1)
    return out


def family_rows(
    rates: dict[str, list[float]], stock: str = "stock"
) -> tuple[list[Row], list[tuple[str, str, str, str]]]:
    """Rows of the scenarios in ``rates`` (from ``timed_repeats`` over :func:`works`) and their ratios to row ``stock``."""
    names = [env_id for env_id in family.FAMILY_ENV_IDS if env_id in rates]
    timed = [Row(env_id, env_id, UNIT, tuple(rates[env_id])) for env_id in names]
    ratios = [
        (f"{env_id.split('/')[-1]}_over_stock", "ratio (median of the per-repeat ratios)", env_id, stock)
        for env_id in names
    ]
    return timed, ratios
