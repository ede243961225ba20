"""Every near-accident env against stock ``intersection-v0``, in the same process.

The baseline is highway-env's ``intersection-v0`` configured as close to the seed scenario
as it goes: the same two cars (ego plus one challenger, no spawning), 10 Hz policy and
simulation, ``ContinuousAction`` (longitudinal) and a 2-vehicle ``Kinematics``
observation. Every near-accident env ID (:data:`nearaccident.ENV_IDS`, one workload list:
the seed scenario as row ``ours``, each other scenario under its env ID) is timed beside
it, each with its ratio to the same stock timing; a scenario's own costs (occlusion tests,
noise, the 5-frame history) are all in its row. All are made with ``gymnasium.make`` and
driven by the same seeded random throttles; each repeat times every env in turn
(``drivebench perf nearaccident``; see :mod:`benchmarks.perf`).
"""

from __future__ import annotations

import argparse
import warnings
from collections.abc import Callable

import gymnasium as gym
import numpy as np

from benchmarks.perf import PerfResult, Row, timed_repeats

ENV_ID = "nearaccident/Intersection-v0"
UNIT = "env-steps/s"
RATIO = "ratio (median of the per-repeat ratios)"
STOCK_CONFIG = {
    "initial_vehicle_count": 1,  # stock spawner: 0 random cars + the challenger
    "spawn_probability": 0.0,
    "simulation_frequency": 10,
    "policy_frequency": 10,
    "duration": 20,
    "action": {"type": "ContinuousAction", "longitudinal": True, "lateral": False},
    "observation": {"type": "Kinematics", "vehicles_count": 2},
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """CLI options of this benchmark."""
    parser.add_argument(
        "--steps",
        type=int,
        default=2000,
        help="env steps of ours per timing (default 2000; the stock env runs a fifth)",
    )
    parser.add_argument("--repeats", type=int, default=5, help="interleaved timings per env; the median is reported")


def random_steps(env: gym.Env, steps: int, seed: int) -> int:
    """Step ``env`` ``steps`` times with seeded random throttles, resetting as episodes end; returns ``steps``."""
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-1, 1, size=(steps, 1)).astype(np.float32)
    env.reset(seed=seed)
    for i in range(steps):
        _, _, terminated, truncated, _ = env.step(actions[i])
        if terminated or truncated:
            env.reset()
    return steps


def row_name(env_id: str) -> str:
    """The perf row of ``env_id``: ``ours`` for the seed scenario, the env ID for the others."""
    return "ours" if env_id == ENV_ID else env_id


def measure(args: argparse.Namespace) -> PerfResult:
    """Steps/s of every near-accident env and of the stock configuration, interleaved, and their ratios."""
    import highway_env  # noqa: F401  (registers intersection-v0)

    from nearaccident import ENV_IDS

    made = {env_id: gym.make(env_id) for env_id in ENV_IDS}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "intersection-v0 is out of date": v0 is the one measured
        stock = gym.make("intersection-v0", config=STOCK_CONFIG)
    works: dict[str, Callable[[], int]] = {}
    for env_id, env in made.items():
        random_steps(env, 50, 0)  # warm-up
        works[row_name(env_id)] = lambda e=env: random_steps(e, args.steps, 1)
        if env_id == ENV_ID:
            random_steps(stock, 50, 0)
            works["stock"] = lambda: random_steps(stock, max(args.steps // 5, 100), 1)
    rates = timed_repeats(works, args.repeats)
    for env in (*made.values(), stock):
        env.close()
    rows, ratios = [], []
    for env_id in ENV_IDS:
        name = row_name(env_id)
        rows.append(Row(name, env_id, UNIT, tuple(rates[name])))
        ratios.append((f"{'ours' if name == 'ours' else env_id.split('/')[-1]}_over_stock", RATIO, name, "stock"))
        if env_id == ENV_ID:
            rows.append(Row("stock", "intersection-v0 (2 cars, 10 Hz, Kinematics)", UNIT, tuple(rates["stock"])))
    return PerfResult.build(
        title=("near-accident env speed: env-steps/s, seeded random throttles",), rows=tuple(rows), ratios=tuple(ratios)
    )
