"""Speed of every family scenario against stock ``intersection-v0``, in the same process.

:func:`works` gives one timed workload per scenario, to add to the suite's
``timed_repeats`` call beside its stock ``intersection-v0`` workload, and
:func:`family_rows` turns the rates into :class:`benchmarks.perf.Row` rows plus one
ratio per scenario against the stock row, ready for ``PerfResult.build``. :func:`rows`
does both on its own, with its own stock timing (the caller's ``stock_config``:
``nearaccident.perf.STOCK_CONFIG``). All are driven by the same seeded random throttles. The family's own costs are all in it: occlusion tests, noise and
the 5-frame history.

    .venv/bin/python -m nearaccident.family.perf --steps 2000 --repeats 5
"""

from __future__ import annotations

import argparse
import warnings
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

import nearaccident.family as family
from benchmarks.perf import PerfResult, Row, timed_repeats

UNIT = "env-steps/s"


def _stepper(env: gym.Env, steps: int, seed: int) -> int:
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-1, 1, size=(steps, 1)).astype(np.float32)
    env.reset(seed=seed)
    for i in range(steps):
        _, _, terminated, truncated, _ = env.step(actions[i])
        if terminated or truncated:
            env.reset()
    return steps


def works(steps: int) -> dict[str, Callable[[], int]]:
    """``{env_id: work}`` for :func:`benchmarks.perf.timed_repeats`: each scenario made, warmed up, stepped ``steps`` times."""
    out = {}
    for env_id in family.FAMILY_ENV_IDS:
        env = gym.make(env_id)
        _stepper(env, 50, 0)  # warm-up
        out[env_id] = lambda e=env: _stepper(e, steps, 1)
    return out


def family_rows(rates: dict[str, list[float]], stock: str = "stock") -> tuple[list[Row], list[tuple[str, str, str, str]]]:
    """Rows of the scenarios in ``rates`` (from ``timed_repeats`` over :func:`works`) and their ratios to row ``stock``."""
    names = [env_id for env_id in family.FAMILY_ENV_IDS if env_id in rates]
    timed = [Row(env_id, env_id, UNIT, tuple(rates[env_id])) for env_id in names]
    ratios = [(f"{env_id.split('/')[-1]}_over_stock", "ratio (median of the per-repeat ratios)", env_id, stock) for env_id in names]
    return timed, ratios


def rows(stock_config: dict[str, Any], steps: int = 2000, repeats: int = 5) -> tuple[list[Row], list[tuple[str, str, str, str]]]:
    """Time the stock env and every scenario, interleaved; rows (``stock`` first) and ratios."""
    import highway_env  # noqa: F401  (registers intersection-v0)

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "intersection-v0 is out of date": v0 is the one measured
        stock = gym.make("intersection-v0", config=stock_config)
    _stepper(stock, 50, 0)
    all_works = {"stock": lambda: _stepper(stock, max(steps // 5, 100), 1), **works(steps)}
    rates = timed_repeats(all_works, repeats)
    stock.close()
    timed, ratios = family_rows(rates)
    return [Row("stock", "intersection-v0 (2 cars, 10 Hz, Kinematics)", UNIT, tuple(rates["stock"])), *timed], ratios


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    from nearaccident.perf import STOCK_CONFIG

    timed, ratios = rows(STOCK_CONFIG, args.steps, args.repeats)
    result = PerfResult.build(title=("near-accident family speed: env-steps/s, seeded random throttles",),
                              rows=timed, ratios=ratios)
    print(result.table())


if __name__ == "__main__":
    main()
