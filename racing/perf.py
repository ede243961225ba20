"""The race with batched numba lidar against one pymunk query per ray, in the same process.

Both runs are the same PettingZoo race (5 cars, both sensors, 20 Hz control, 3
physics substeps, seeded random actions) in the same process; only the lidar
differs: ``lidar_backend="numba"`` (all rays of all cars in one compiled call) or
``"pymunk"`` (one ``segment_query_first`` per ray, 170 a step, with ``ShapeFilter``
masks). The two give the same observations (``tests/racing/test_sensors.py``). It
also times the sensors alone on the same poses, and the physics alone. Each repeat
times every variant in turn (``drivebench perf racing``; see :mod:`benchmarks.perf`).
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from benchmarks.perf import PerfResult, Row, timed_repeats

UNIT = "agent-steps/s"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """CLI options of this benchmark."""
    parser.add_argument(
        "--steps",
        type=int,
        default=2000,
        help="env steps of ours per timing (default 2000; the per-ray variants run a quarter)",
    )
    parser.add_argument(
        "--repeats", type=int, default=5, help="interleaved timings per variant; the median is reported"
    )
    parser.add_argument("--track", default="oval", choices=("oval", "circuit"))


def _race_stepper(env: Any, steps: int, seed: int) -> int:
    """Step ``env`` with seeded random actions; returns agent-steps."""
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-1, 1, size=(steps, env.max_num_agents, 2)).astype(np.float32)
    index = {a: i for i, a in enumerate(env.possible_agents)}
    env.reset(seed=seed)
    agent_steps = 0
    for k in range(steps):
        if not env.agents:
            env.reset()
        agent_steps += len(env.agents)
        env.step({a: actions[k, index[a]] for a in env.agents})
    return agent_steps


def measure(args: argparse.Namespace) -> PerfResult:
    """Agent-steps/s of each variant, interleaved, and the two ratios."""
    import pymunk

    import racing
    from racing.physics import CAR_MASK, OBSTACLE_MASK
    from racing.sensors import lidar, pymunk_lidar

    steps, short = args.steps, max(args.steps // 4, 100)
    ours = racing.parallel_env(track=args.track, max_steps=10**9)
    per_ray = racing.parallel_env(track=args.track, max_steps=10**9, lidar_backend="pymunk")
    _race_stepper(ours, 50, 0), _race_stepper(per_ray, 50, 0)  # warm-up (numba compiles)

    # Sensors alone, on the poses of a race in progress (a third race, so the two
    # timed above keep their own state).
    posed = racing.parallel_env(track=args.track, max_steps=10**9)
    _race_stepper(posed, 200, 2)
    world, n = posed.world, posed.max_num_agents
    poses = world.state()[:, :3]
    segs = posed.track.static_segments()[0]
    active = world.active.copy()
    obstacle_filter = pymunk.ShapeFilter(mask=OBSTACLE_MASK)
    car_filters = [pymunk.ShapeFilter(group=i + 1, mask=CAR_MASK) for i in range(n)]

    def numba_rays() -> int:
        for _ in range(steps):
            lidar(poses, segs, posed.car.length, posed.car.width, active, 60.0, 40.0)
        return steps * n

    def pymunk_rays() -> int:
        for _ in range(short):
            pymunk_lidar(world.space, poses, active, 60.0, 40.0, obstacle_filter, car_filters)
        return short * n

    # Physics alone: a fourth race's world, no rays, no race logic.
    bare = racing.parallel_env(track=args.track, max_steps=10**9)
    bare.reset(seed=3)
    steer, throttle = np.zeros(n), np.full(n, 0.3)

    def physics() -> int:
        for _ in range(steps):
            bare.world.step(steer, throttle)
        bare.world.events.clear()
        return steps * n

    rates = timed_repeats(
        {
            "race_numba": lambda: _race_stepper(ours, steps, 1),
            "race_pymunk": lambda: _race_stepper(per_ray, short, 1),
            "rays_numba": numba_rays,
            "rays_pymunk": pymunk_rays,
            "physics": physics,
        },
        args.repeats,
    )
    labels = {
        "race_numba": "race, numba lidar (ours)",
        "race_pymunk": "race, one pymunk query per ray",
        "rays_numba": "sensors alone, numba",
        "rays_pymunk": "sensors alone, one query per ray",
        "physics": "physics alone (no rays, no race logic)",
    }
    return PerfResult.build(
        title=(
            f"racing speed on {args.track!r}: 5 cars x (17 + 17) rays, 20 Hz control, "
            "3 substeps (60 Hz physics), random actions",
            "agent-steps/s = env-steps/s x live cars",
        ),
        rows=tuple(Row(name, labels[name], UNIT, tuple(rates[name])) for name in labels),
        ratios=(
            ("race_numba_over_pymunk", "race: ratio (median of the per-repeat ratios)", "race_numba", "race_pymunk"),
            ("rays_numba_over_pymunk", "sensors alone: ratio", "rays_numba", "rays_pymunk"),
        ),
    )
