"""``drivebench perf racing``: the race with batched numba lidar against one pymunk query per ray.

Both runs are the same PettingZoo race (5 cars, both sensors, 20 Hz control, 3
physics substeps, seeded random actions) in the same process; only the lidar
differs: ``lidar_backend="numba"`` (all rays of all cars in one compiled call) or
``"pymunk"`` (one ``segment_query_first`` per ray, 170 a step, with ``ShapeFilter``
masks). The two give the same observations (``tests/racing/test_sensors.py``). It
also times the sensors alone on the same poses, and the physics alone.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from benchmarks.perf import median_rate


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """CLI options of this benchmark."""
    parser.add_argument("--steps", type=int, default=2000, help="env steps per timing (default 2000)")
    parser.add_argument("--repeats", type=int, default=5, help="timings per variant; the median is reported")
    parser.add_argument("--track", default="oval", choices=("oval", "circuit"))


def _race_stepper(env, steps: int, seed: int) -> int:  # noqa: ANN001
    """Step ``env`` with seeded random actions; returns agent-steps."""
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-1, 1, size=(steps, env.max_num_agents, 2)).astype(np.float32)
    env.reset(seed=seed)
    agent_steps = 0
    for k in range(steps):
        if not env.agents:
            env.reset()
        agent_steps += len(env.agents)
        env.step({a: actions[k, env._index[a]] for a in env.agents})
    return agent_steps


def measure(steps: int, repeats: int, track: str = "oval") -> dict[str, float]:
    """Median agent-steps/s of each variant, and the ratios."""
    import pymunk

    import racing
    from racing.physics import CAR_MASK, OBSTACLE_MASK
    from racing.sensors import lidar, pymunk_lidar

    ours = racing.parallel_env(track=track, max_steps=10**9)
    per_ray = racing.parallel_env(track=track, max_steps=10**9, lidar_backend="pymunk")
    _race_stepper(ours, 50, 0), _race_stepper(per_ray, 50, 0)  # warm-up (numba compiles)
    out: dict[str, float] = {}
    # Interleaved: each repeat times ours then the per-ray race, so a load change on
    # the shared machine hits both; the ratio is the median of the per-repeat ratios.
    ours_rates, ray_rates = [], []
    for _ in range(repeats):
        ours_rates.append(median_rate(lambda: _race_stepper(ours, steps, 1), 1)[0])
        ray_rates.append(median_rate(lambda: _race_stepper(per_ray, max(steps // 4, 100), 1), 1)[0])
    out["env_numba"] = statistics.median(ours_rates)
    out["env_pymunk"] = statistics.median(ray_rates)
    out["ratio_env"] = statistics.median([a / b for a, b in zip(ours_rates, ray_rates, strict=True)])

    # Sensors alone, on the poses of a race in progress.
    _race_stepper(ours, 200, 2)
    world, n = ours.world, ours.max_num_agents
    poses = world.state()[:, :3]
    segs = ours.track.static_segments()[0]
    active = world.active.copy()
    obstacle_filter = pymunk.ShapeFilter(mask=OBSTACLE_MASK)
    car_filters = [pymunk.ShapeFilter(group=i + 1, mask=CAR_MASK) for i in range(n)]

    def numba_rays() -> int:
        for _ in range(steps):
            lidar(poses, segs, ours.car.length, ours.car.width, active, 60.0, 40.0)
        return steps * n

    def pymunk_rays() -> int:
        k = max(steps // 4, 100)
        for _ in range(k):
            pymunk_lidar(world.space, poses, active, 60.0, 40.0, obstacle_filter, car_filters)
        return k * n

    out["rays_numba"], _ = median_rate(numba_rays, repeats)
    out["rays_pymunk"], _ = median_rate(pymunk_rays, repeats)

    # Physics alone (the same world, no rays, no race logic).
    steer, throttle = np.zeros(n), np.full(n, 0.3)

    def physics() -> int:
        for _ in range(steps):
            world.step(steer, throttle)
        world.events.clear()
        return steps * n

    out["physics"], _ = median_rate(physics, repeats)
    out["ratio_rays"] = out["rays_numba"] / out["rays_pymunk"]
    return out


def run(args: argparse.Namespace) -> int:
    """Print every rate and the ratios."""
    start = time.perf_counter()
    r = measure(args.steps, args.repeats, args.track)
    print(f"racing speed on {args.track!r}: 5 cars x (17 + 17) rays, 20 Hz control, 3 substeps (60 Hz physics), random actions")
    print(f"(median of {args.repeats} interleaved timings, agent-steps/s = env-steps/s x live cars, one process)")
    print(f"  race, numba lidar (ours)               {r['env_numba']:10.0f}")
    print(f"  race, one pymunk query per ray         {r['env_pymunk']:10.0f}")
    print(f"  ratio (median of the per-repeat ratios) {r['ratio_env']:9.1f}x")
    print(f"  sensors alone, numba                   {r['rays_numba']:10.0f}")
    print(f"  sensors alone, one query per ray       {r['rays_pymunk']:10.0f}")
    print(f"  ratio                                  {r['ratio_rays']:10.1f}x")
    print(f"  physics alone (no rays, no race logic) {r['physics']:10.0f}")
    print(f"  (took {time.perf_counter() - start:.0f} s)")
    return 0
