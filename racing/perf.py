"""How fast a race runs, against the naive racer and against Chipmunk alone, in one process.

Every variant is the same 5-car race on the same track (both sensors, 20 Hz control,
3 physics substeps, seeded random actions) unless said otherwise; each repeat times
every variant in turn (``drivebench perf racing``; see :mod:`benchmarks.perf`):

- ``race_pymunk``, the **naive racer**: the race with one pymunk
  ``segment_query_first`` per ray (``lidar_backend="pymunk"``, 170 a step, the same
  readings as ours: ``tests/racing/test_sensors.py``);
- ``chipmunk``, **Chipmunk alone**: ``space.step`` of a world with the same bodies
  and shapes, 3 substeps a control step, no collision handlers and no Python work
  per body (the cars are placed on the grid, as a race starts, and get no forces);
- ``physics``: our physics without rays or race logic (:meth:`racing.physics.World.step`:
  tyre forces in numba, body state through :mod:`racing.batch`);
- ``race_numba``, **our single race** (the PettingZoo env);
- ``vec8``: ``racing.vec_env(num_races=8)``, 40 cars, random actions, the races in one shared
  pymunk space (:mod:`racing.shared_space`, the default);
- ``vec8_at_ends``: the same with ``infos="at_ends"`` (race infos only for the slots that are
  done, as SB3's learners read them): what the per-car info dicts cost;
- ``vec8_per_race`` (with ``--vec-per-race``): the same with one world per race
  (``shared_space=False``), the implementation before the shared space;
- ``rays_numba`` / ``rays_pymunk``: the two sensors alone on the poses of a race;
- ``floor_numba`` / ``floor_pymunk``, the **floors**: the compiled work of a race step alone
  (the physics step, the body-state read and the sensor: numba lidar for ours, one pymunk
  query per ray for the naive racer) on a world driven by seeded random actions (its cars put
  back on the grid every 60 steps, as the race's 3 s stuck rule keeps them off the walls), with no
  race logic, observation assembly or Python API. A race whose own Python cost nothing
  would run at its floor, so the floors' ratio is the most our race could gain over the
  naive racer, and Chipmunk alone over our floor the least the at-most-2 target could be;
- ``selfplay_gym`` / ``selfplay_protocol``: a self-play race of a published model
  (``--selfplay-model``; every car driven by it, 0.5 m start jitter): through the
  gym view as the leaderboard evaluates it (one ``predict`` per car per step) and
  through :func:`racing.protocol.run_race` (one ``predict`` per step for all cars),
  both cut at the same number of steps (before any car finishes), torch on one thread;
- ``predict_batch`` / ``predict_each``: that model's ``predict`` alone on one step's 5
  observations, in one call (the protocol's) and in one call per car (the gym view's):
  their ratio is what batching gains where the env step costs nothing.

All rates are agent-steps/s (env-steps/s x live cars).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.perf import PerfResult, Row, timed_repeats

UNIT = "agent-steps/s"
DEFAULT_MODEL = Path(__file__).resolve().parents[1] / "docs" / "results" / "racing" / "models" / "sac_s0"
"""The published model raced by the self-play rows (``--selfplay-model``)."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """CLI options of this benchmark."""
    parser.add_argument(
        "--steps",
        type=int,
        default=2000,
        help="env steps of ours per timing (default 2000; the naive racer, vec_env and self-play run fewer)",
    )
    parser.add_argument(
        "--repeats", type=int, default=5, help="interleaved timings per variant; the median is reported"
    )
    parser.add_argument("--track", default="oval", choices=("oval", "circuit"))
    parser.add_argument(
        "--vec-per-race",
        action="store_true",
        help="also time vec_env(num_races=8, shared_space=False), one world per race, beside the shared space",
    )
    parser.add_argument(
        "--profile",
        type=int,
        default=0,
        metavar="STEPS",
        help="first print where a single race's step goes: cProfile of STEPS steps and the split of one step (0: none)",
    )
    parser.add_argument(
        "--selfplay-model",
        default=str(DEFAULT_MODEL),
        help="SAC model directory raced by the self-play rows (default: the published sac_s0); '' leaves them out",
    )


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


def _vec_stepper(venv: Any, steps: int, seed: int) -> int:
    """Step a VecEnv with seeded random actions; returns agent-steps (every slot steps)."""
    rng = np.random.default_rng(seed)
    venv.seed(seed)
    venv.reset()
    for _ in range(steps):
        venv.step(rng.uniform(-1, 1, size=(venv.num_envs, 2)).astype(np.float32))
    return steps * venv.num_envs


def _chipmunk_world(track: str) -> Any:
    """A world with the race's bodies and shapes but no collision handlers, its cars on the grid."""
    from racing.physics import World
    from racing.track import load_track

    class BareWorld(World):
        def _register_handlers(self) -> None:  # Chipmunk alone: no Python callbacks
            pass

    t = load_track(track)
    world = BareWorld(t, 5)
    for i in range(5):
        world.place(i, t.grid_slots[i])
    return world


def _selfplay_works(model: str, track: str, steps: int) -> dict[str, Any]:
    """The two self-play variants of one published model: the gym view's per-car calls and the protocol's batch."""
    import gymnasium as gym
    import torch

    from racing.catalogue import env_id
    from racing.protocol import START_JITTER, run_race
    from racing.reproducibility import make_agent

    torch.set_num_threads(1)  # as benchmarks.evaluate and the protocol CLI run it
    agent = make_agent("sac", track, Path(model), seed=0)
    env = gym.make(env_id(track), opponents="self", laps=5, start_jitter=START_JITTER, max_steps=steps)
    env.unwrapped.bind_agent(agent)

    def gym_view() -> int:  # benchmarks.evaluate's loop: car 0 asks the agent, the env asks it for each other car
        obs, _ = env.reset(seed=7)
        done = False
        while not done:
            obs, _, terminated, truncated, _ = env.step(agent.predict(obs, deterministic=True)[0])
            done = terminated or truncated
        race = env.unwrapped.race
        assert race.steps == steps and not race.finished.any()  # cut before any car finished: all 5 ran every step
        return race.steps * race.config.num_agents

    def protocol() -> int:
        row = run_race(agent, track, 7, laps=5, max_steps=steps)
        assert row["steps"] == steps and row["cars_finished"] == 0
        return int(row["steps"]) * 5

    import racing

    race = racing.parallel_env(track=track, start_jitter=START_JITTER)
    first, _ = race.reset(seed=7)
    batch = np.stack([first[a] for a in race.possible_agents])

    def predict_batch() -> int:  # the protocol's model work: one call for all cars
        for _ in range(steps):
            agent.predict(batch, deterministic=True)
        return steps * len(batch)

    def predict_each() -> int:  # the gym view's model work: one call per car
        for _ in range(steps):
            for row in batch:
                agent.predict(row, deterministic=True)
        return steps * len(batch)

    return {
        "selfplay_gym": gym_view,
        "selfplay_protocol": protocol,
        "predict_batch": predict_batch,
        "predict_each": predict_each,
    }


def profile_race(track: str, steps: int, top: int = 16) -> str:
    """Where a single race's step goes (``--profile``): cProfile of ``steps`` seeded random steps, then a split.

    The split steps the race ``steps`` more steps (no profiler) with the physics step
    (:meth:`racing.physics.World.step`), its compiled kernel (:func:`racing.physics.substeps`,
    which includes the Python collision callbacks Chipmunk calls), the body-state read and
    the lidar wrapped in clocks; what is left of ``env.step`` is the env's Python (actions,
    race logic, observation and info assembly). Then, on the race's last state, the
    kernel against its ``cpSpaceStep`` calls alone (from compiled code, as the kernel
    makes them), alternated for 15 rounds (fastest each): Chipmunk's part of the kernel.
    """
    import cProfile
    import io
    import pstats

    from numba import njit

    import racing
    import racing.physics
    from racing import _native

    @njit
    def chipmunk_only(calls: np.ndarray, n: int, h: float) -> None:
        for _ in range(n):
            _native.space_step(calls[0], calls[4], h)

    env = racing.parallel_env(track=track, max_steps=10**9)
    _race_stepper(env, 200, 0)
    prof = cProfile.Profile()
    prof.enable()
    _race_stepper(env, steps, 1)
    prof.disable()
    stats = pstats.Stats(prof, stream=io.StringIO())
    rows = sorted(stats.stats.items(), key=lambda kv: -kv[1][2])
    rows = [row for row in rows if row[0][2] != "_race_stepper"][:top]  # by own time, the driver loop left out
    lines = [f"cProfile of {steps} steps of our single race on {track!r} (seeded random actions), by own time:"]
    lines.append(f"  {'calls':>7} {'own us/call':>11} {'cum us/call':>11} {'own %':>6}  function")
    total = sum(v[2] for v in stats.stats.values())
    for (file, line, name), (_, calls, own, cum, _) in rows:
        where = f"{Path(file).parent.name}/{Path(file).name}:{line}({name})" if line else name
        lines.append(
            f"  {calls:>7} {own / calls * 1e6:>11.1f} {cum / calls * 1e6:>11.1f} {100 * own / total:>6.1f}  {where}"
        )

    spent = {"kernel": 0.0, "physics": 0.0, "state": 0.0, "advance": 0.0, "observe": 0.0}

    def clocked(name: str, f: Any) -> Any:
        def run(*args: Any, **kwargs: Any) -> Any:
            start = time.perf_counter()
            try:
                return f(*args, **kwargs)
            finally:
                spent[name] += time.perf_counter() - start

        return run

    world, kernel = env.world, racing.physics.substeps
    world.step, world.state = clocked("physics", world.step), clocked("state", world.state)
    env._observer.observe = clocked("observe", env._observer.observe)
    env.race_state.advance = clocked("advance", env.race_state.advance)
    racing.physics.substeps = clocked("kernel", kernel)
    try:
        start = time.perf_counter()
        _race_stepper_on(env, steps, 2)
        whole = (time.perf_counter() - start) / steps * 1e6
    finally:
        racing.physics.substeps = kernel
        del world.step, world.state, env._observer.observe, env.race_state.advance
    us = {k: v / steps * 1e6 for k, v in spent.items()}
    lines.append(f"One step, split ({steps} more steps, no profiler; us per step):")
    for label, value in (
        ("physics kernel (physics.substeps: batch, tyres, Chipmunk, its callbacks)", us["kernel"]),
        ("World.step's Python around the kernel", us["physics"] - us["kernel"]),
        ("body state read (World.state)", us["state"]),
        ("projection, progress term and timers (RaceState.advance, one compiled call)", us["advance"]),
        ("observation: lidar, 5 cars x 34 rays, and values 34-43 (Observer.observe, one compiled call)", us["observe"]),
        (
            "the rest: actions, events, contacts, pit resets, race order and the PettingZoo dicts",
            whole - sum(us.values()) + us["kernel"],
        ),
        ("env.step, all of it", whole),
    ):
        lines.append(f"  {value:7.1f} us  {100 * value / whole:5.1f} %  {label}")
    # Chipmunk's part of the kernel: the kernel against its cpSpaceStep calls alone, alternated on the race's last state.
    rd, wr = world._tyre_batch.reader, world._tyre_batch.writer
    n = env.max_num_agents
    args = (world._calls, rd.float_view, rd.float_count, wr.float_view, wr.float_count, world._car_of_row,
            np.zeros(n), np.full(n, 0.05), world._params, world.h, world.substeps, world.times, world.contact_active,
            world.contact_time)  # fmt: skip
    works = {"chipmunk": lambda: chipmunk_only(world._calls, world.substeps, world.h), "kernel": lambda: kernel(*args)}
    best = dict.fromkeys(works, float("inf"))
    for _ in range(15):
        for name, work in works.items():
            start = time.perf_counter()
            for _ in range(100):
                work()
            best[name] = min(best[name], (time.perf_counter() - start) / 100 * 1e6)
    lines.append(
        f"Chipmunk's part of the kernel (its last state, alternated, fastest of 15 x 100): {world.substeps} x "
        f"cpSpaceStep alone {best['chipmunk']:.1f} us of the kernel's {best['kernel']:.1f} us"
    )
    return "\n".join(lines)


def _race_stepper_on(env: Any, steps: int, seed: int) -> int:
    """:func:`_race_stepper` without its first reset: the race goes on."""
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-1, 1, size=(steps, env.max_num_agents, 2)).astype(np.float32)
    index = {a: i for i, a in enumerate(env.possible_agents)}
    for k in range(steps):
        if not env.agents:
            env.reset()
        env.step({a: actions[k, index[a]] for a in env.agents})
    return steps


def measure(args: argparse.Namespace) -> PerfResult:
    """Agent-steps/s of each variant, interleaved, and the ratios of their targets."""
    import pymunk

    import racing
    from racing.physics import CAR_MASK, OBSTACLE_MASK
    from racing.sensors import lidar, pymunk_lidar

    steps, short = args.steps, max(args.steps // 8, 50)
    if getattr(args, "profile", 0):
        print(profile_race(args.track, args.profile))
    ours = racing.parallel_env(track=args.track, max_steps=10**9)
    per_ray = racing.parallel_env(track=args.track, max_steps=10**9, lidar_backend="pymunk")
    vec = racing.vec_env(num_races=8, track=args.track, max_steps=10**9, shared_space=True)
    lean = racing.vec_env(num_races=8, track=args.track, max_steps=10**9, shared_space=True, infos="at_ends")
    (
        _race_stepper(ours, 50, 0),
        _race_stepper(per_ray, 50, 0),
        _vec_stepper(vec, 5, 0),
        _vec_stepper(lean, 5, 0),
    )  # warm-up (numba compiles)
    per_race = getattr(args, "vec_per_race", False)
    if per_race:
        vec_apart = racing.vec_env(num_races=8, track=args.track, max_steps=10**9, shared_space=False)
        _vec_stepper(vec_apart, 5, 0)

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

    # The floors: what a race step costs in compiled physics and sensing alone (physics step,
    # body-state read, the sensor), with no race logic and no Python API. A race whose Python
    # cost nothing would run at these rates, so their ratio bounds race / naive racer.
    floors = {name: racing.parallel_env(track=args.track, max_steps=10**9) for name in ("numba", "pymunk")}
    for env in floors.values():
        env.reset(seed=4)
    floor_actions = np.random.default_rng(4).uniform(-1, 1, size=(max(steps, short), n, 2))

    def floor(backend: str, count: int) -> int:
        env = floors[backend]
        w = env.world
        for k in range(count):
            if k % 60 == 0:  # back on the grid every 3 s, as the race's stuck rule keeps cars off the walls
                for i in range(n):
                    w.place(i, env.track.grid_slots[i])
            w.step(floor_actions[k, :, 0], floor_actions[k, :, 1])
            w.events.clear()
            pose = w.state()[:, :3]
            if backend == "numba":
                lidar(pose, segs, env.car.length, env.car.width, w.active, 60.0, 40.0)
            else:
                pymunk_lidar(w.space, pose, w.active, 60.0, 40.0, obstacle_filter, car_filters)
        return count * n

    chip = _chipmunk_world(args.track)

    def chipmunk() -> int:
        space, h = chip.space, chip.h
        for _ in range(steps * chip.substeps):
            space.step(h)
        return steps * chip.n_cars

    works = {
        "race_pymunk": lambda: _race_stepper(per_ray, short, 1),
        "chipmunk": chipmunk,
        "physics": physics,
        "race_numba": lambda: _race_stepper(ours, steps, 1),
        "vec8": lambda: _vec_stepper(vec, short, 1),
        "vec8_at_ends": lambda: _vec_stepper(lean, short, 1),
        "rays_numba": numba_rays,
        "rays_pymunk": pymunk_rays,
        "floor_numba": lambda: floor("numba", steps),
        "floor_pymunk": lambda: floor("pymunk", short),
    }
    labels = {
        "race_pymunk": "naive racer: the race with one pymunk query per ray",
        "chipmunk": "Chipmunk alone: space.step on the same bodies and shapes",
        "physics": "our physics alone (tyre forces, no rays, no race logic)",
        "race_numba": "our single race (numba lidar, batched physics)",
        "vec8": "vec_env(num_races=8), 40 cars in one shared space",
        "vec8_at_ends": "vec_env(num_races=8, infos='at_ends'): race infos only for slots that are done",
        "rays_numba": "sensors alone, numba",
        "rays_pymunk": "sensors alone, one query per ray",
        "floor_numba": "floor of our race: physics step, state read and numba lidar only",
        "floor_pymunk": "floor of the naive racer: physics step, state read and one query per ray only",
    }
    ratios = [
        ("race_over_naive", "single race / naive racer (target: 15)", "race_numba", "race_pymunk"),
        ("chipmunk_over_race", "Chipmunk alone / single race (target: at most 2)", "chipmunk", "race_numba"),
        ("vec8_over_race", "vec_env(num_races=8) / single race, per agent-step (target: 2)", "vec8", "race_numba"),
        (
            "vec8_at_ends_over_race",
            "vec_env(num_races=8, infos='at_ends') / single race (which builds every info)",
            "vec8_at_ends",
            "race_numba",
        ),
        ("rays_numba_over_pymunk", "sensors alone: numba / one query per ray", "rays_numba", "rays_pymunk"),
        (
            "floor_over_naive_floor",
            "ceiling of single race / naive racer: the floors' ratio (no Python race logic in either)",
            "floor_numba",
            "floor_pymunk",
        ),
        (
            "chipmunk_over_floor",
            "Chipmunk alone / floor of our race (bounds the at-most-2 target)",
            "chipmunk",
            "floor_numba",
        ),
    ]
    if per_race:
        works["vec8_per_race"] = lambda: _vec_stepper(vec_apart, short, 1)
        labels["vec8_per_race"] = "vec_env(num_races=8, shared_space=False), one world per race"
        order = [*list(labels)[: list(labels).index("vec8") + 1], "vec8_per_race"]
        labels = {k: labels[k] for k in order + [k for k in labels if k not in order]}  # the table: beside vec8
        ratios.append(
            (
                "vec8_per_race_over_race",
                "vec_env(num_races=8), one world per race / single race",
                "vec8_per_race",
                "race_numba",
            )  # noqa: E501
        )
        ratios.append(
            ("shared_over_per_race", "vec_env(num_races=8): shared space / one world per race", "vec8", "vec8_per_race")
        )  # noqa: E501
    model = args.selfplay_model
    if model:
        works.update(_selfplay_works(model, args.track, min(short, 400)))  # 400 steps: before any car's 5th lap
        name = Path(model).name
        labels["selfplay_gym"] = f"self-play race of {name}, gym view (one predict per car per step)"
        labels["selfplay_protocol"] = f"self-play race of {name}, protocol (one predict per step)"
        ratios.append(
            ("protocol_over_gym", "self-play: protocol / gym view (target: 3)", "selfplay_protocol", "selfplay_gym")
        )
        labels["predict_batch"] = f"{name}'s predict alone: 5 cars in one call (the protocol's)"
        labels["predict_each"] = f"{name}'s predict alone: one call per car (the gym view's)"
        ratios.append(
            (
                "batch_over_each",
                "ceiling of protocol / gym view: the model's work alone, batched / per car",
                "predict_batch",
                "predict_each",
            )
        )
    rates = timed_repeats(works, args.repeats)
    return PerfResult.build(
        title=(
            f"racing speed on {args.track!r}: 5 cars x (17 + 17) rays, 20 Hz control, "
            "3 substeps (60 Hz physics), random actions",
            "agent-steps/s = env-steps/s x live cars; a ratio is the median of the per-repeat ratios",
        ),
        rows=tuple(Row(name, labels[name], UNIT, tuple(rates[name])) for name in labels),
        ratios=tuple(ratios),
    )
