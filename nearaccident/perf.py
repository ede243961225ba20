"""``drivebench perf nearaccident``: our env against stock ``intersection-v0``, same process.

The baseline is highway-env's ``intersection-v0`` configured as close to ours as it
goes: the same two cars (ego plus one challenger, no spawning), 10 Hz policy and
simulation, ``ContinuousAction`` (longitudinal) and a 2-vehicle ``Kinematics``
observation. Both are made with ``gymnasium.make`` and driven by the same seeded
random throttles.
"""

from __future__ import annotations

import argparse
import warnings

import gymnasium as gym
import numpy as np

from benchmarks.perf import median_rate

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
    parser.add_argument("--steps", type=int, default=2000, help="env steps per timing (default 2000)")
    parser.add_argument("--repeats", type=int, default=5, help="timings per env; the median is reported")


def _stepper(env: gym.Env, steps: int, seed: int) -> int:
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-1, 1, size=(steps, 1)).astype(np.float32)
    env.reset(seed=seed)
    for i in range(steps):
        _, _, terminated, truncated, _ = env.step(actions[i])
        if terminated or truncated:
            env.reset()
    return steps


def measure(steps: int, repeats: int) -> dict[str, float]:
    """Median steps/s of ours and of the stock configuration, and their ratio."""
    import highway_env  # noqa: F401  (registers intersection-v0)

    import nearaccident  # noqa: F401

    ours = gym.make("nearaccident/Intersection-v0")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "intersection-v0 is out of date": v0 is the one measured
        stock = gym.make("intersection-v0", config=STOCK_CONFIG)
    _stepper(ours, 50, 0), _stepper(stock, 50, 0)  # warm-up
    ours_rate, _ = median_rate(lambda: _stepper(ours, steps, 1), repeats)
    stock_rate, _ = median_rate(lambda: _stepper(stock, max(steps // 5, 100), 1), repeats)
    return {"ours": ours_rate, "stock": stock_rate, "ratio": ours_rate / stock_rate}


def run(args: argparse.Namespace) -> int:
    """Print both rates and the ratio."""
    result = measure(args.steps, args.repeats)
    print(f"near-accident env speed (median of {args.repeats} timings, env-steps/s, one process)")
    print(f"  nearaccident/Intersection-v0             {result['ours']:10.0f}")
    print(f"  intersection-v0 (2 cars, 10 Hz, Kinem.)  {result['stock']:10.0f}")
    print(f"  ratio                                    {result['ratio']:10.1f}x")
    return 0
