"""Our env against stock ``intersection-v0``, in the same process.

The baseline is highway-env's ``intersection-v0`` configured as close to ours as it
goes: the same two cars (ego plus one challenger, no spawning), 10 Hz policy and
simulation, ``ContinuousAction`` (longitudinal) and a 2-vehicle ``Kinematics``
observation. Every scenario of the family (:mod:`nearaccident.family.perf`) is
timed beside them, each with its ratio to the same stock timing. All are made with
``gymnasium.make`` and driven by the same seeded random throttles; each repeat times
every env in turn (``drivebench perf nearaccident``; see :mod:`benchmarks.perf`).
"""

from __future__ import annotations

import argparse
import warnings

import gymnasium as gym
import numpy as np

from benchmarks.perf import PerfResult, Row, timed_repeats

ENV_ID = "nearaccident/Intersection-v0"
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


def measure(args: argparse.Namespace) -> PerfResult:
    """Steps/s of ours and of the stock configuration, interleaved, and their ratio."""
    import highway_env  # noqa: F401  (registers intersection-v0)

    import nearaccident  # noqa: F401
    from nearaccident.family import perf as family_perf

    ours = gym.make(ENV_ID)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "intersection-v0 is out of date": v0 is the one measured
        stock = gym.make("intersection-v0", config=STOCK_CONFIG)
    random_steps(ours, 50, 0), random_steps(stock, 50, 0)  # warm-up
    rates = timed_repeats(
        {
            "ours": lambda: random_steps(ours, args.steps, 1),
            "stock": lambda: random_steps(stock, max(args.steps // 5, 100), 1),
            **family_perf.works(args.steps),
        },
        args.repeats,
    )
    ours.close(), stock.close()
    unit = "env-steps/s"
    family_rows, family_ratios = family_perf.family_rows(rates)
    return PerfResult.build(
        title=("near-accident env speed: env-steps/s, seeded random throttles",),
        rows=(
            Row("ours", ENV_ID, unit, tuple(rates["ours"])),
            Row("stock", "intersection-v0 (2 cars, 10 Hz, Kinematics)", unit, tuple(rates["stock"])),
            *family_rows,
        ),
        ratios=(("ours_over_stock", "ratio (median of the per-repeat ratios)", "ours", "stock"), *family_ratios),
    )
