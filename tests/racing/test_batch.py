"""Batched body state (racing.batch, pymunk.batch) against each body's own properties."""

import math
import re
from typing import Any

import numpy as np
import pymunk
import pytest
from pymunk import batch

import racing
from racing.batch import BodyBatch
from racing.physics import CarParams, World, pack_params, tyre_kernel, tyre_rows
from racing.track import load_track

F = batch.BodyFields


def _per_body(world: World) -> np.ndarray:
    return np.array([(*b.position, b.angle, *b.velocity, b.angular_velocity) for b in world.bodies])


def _random_world(seed: int, steps: int, park: tuple[int, ...] = ()) -> World:
    track = load_track("oval")
    world = World(track, 5)
    for i in range(5):
        world.place(i, track.grid_slots[i])
    rng = np.random.default_rng(seed)
    for k in range(steps):
        if k == steps // 2:
            for i in park:
                world.park(i)
        world.step(rng.uniform(-1, 1, 5), rng.uniform(-0.2, 1, 5))
    return world


@pytest.mark.parametrize("park", [(), (1,), (0, 3), (4, 2, 0)])
def test_batched_state_equals_per_body_state_after_random_steps(park):
    world = _random_world(seed=len(park), steps=120, park=park)
    assert np.array_equal(world.state(), _per_body(world))  # exactly, every car, parked or not
    moved = np.linalg.norm(world.state()[:, :2] - np.array([s[:2] for s in world.track.grid_slots[:5]]), axis=1)
    assert (moved[list(set(range(5)) - set(park))] > 1.0).all()  # the live cars did drive


def test_rows_follow_the_space_order_mapped_by_body_id():
    space = pymunk.Space()
    bodies = [pymunk.Body(1.0, 1.0) for _ in range(4)]
    for k, b in enumerate(bodies):
        b.position, b.angle, b.velocity, b.angular_velocity = (k, -k), 0.1 * k, (2.0 * k, 3.0), -float(k)
        space.add(b, pymunk.Circle(b, 1.0))
    reader = BodyBatch(space, F.BODY_ID | F.POSITION | F.VELOCITY, F.VELOCITY, capacity=5)
    space.remove(bodies[1], *bodies[1].shapes)  # changes the internal order
    rows = reader.read().reshape(-1, 4)
    by_id = dict(zip(reader.ids().tolist(), rows.tolist(), strict=True))
    for b in (bodies[0], bodies[2], bodies[3]):
        assert by_id[b.id] == [*b.position, *b.velocity]
    assert bodies[1].id not in by_id


def test_batched_write_sets_every_body_in_row_order():
    space = pymunk.Space()
    bodies = [pymunk.Body(1.0, 1.0) for _ in range(3)]
    for b in bodies:
        space.add(b, pymunk.Circle(b, 1.0))
    io = BodyBatch(space, F.BODY_ID | F.ANGLE, F.VELOCITY | F.ANGULAR_VELOCITY, capacity=4)
    io.read()
    ids = io.ids().tolist()
    n = len(ids)
    io.out[: 3 * n] = np.arange(3 * n, dtype=float) + 0.5
    io.write()
    for r, body_id in enumerate(ids):
        body = next((b for b in bodies if b.id == body_id), None)
        if body is not None:
            assert (*body.velocity, body.angular_velocity) == (3 * r + 0.5, 3 * r + 1.5, 3 * r + 2.5)


def test_a_body_batch_without_body_id_refuses_ids():
    reader = BodyBatch(pymunk.Space(), F.POSITION, F.VELOCITY, capacity=2)
    reader.read()
    with pytest.raises(ValueError, match="BODY_ID"):
        reader.ids()


def test_tyre_rows_equals_tyre_kernel_and_copies_non_cars():
    rng = np.random.default_rng(0)
    p = pack_params(CarParams())
    state = rng.normal(0, 5, 4 * 5)
    steer, throttle = rng.uniform(-1, 1, 5), rng.uniform(-1, 1, 5)
    want = tyre_kernel(state, steer, throttle, p, 1 / 60)
    order = np.array([3, -1, 0, 4, 1, 2])  # shuffled rows, with a static body
    rows = np.concatenate([state[4 * i : 4 * i + 4] if i >= 0 else [0.0, 7.0, 8.0, 9.0] for i in order])
    out = np.empty(3 * len(order))
    tyre_rows(rows, order, steer, throttle, p, 1 / 60, out)
    for r, i in enumerate(order):
        expected = want[3 * i : 3 * i + 3] if i >= 0 else [7.0, 8.0, 9.0]
        assert np.array_equal(out[3 * r : 3 * r + 3], expected)


def test_pit_reset_and_parking_hold_under_batching():
    """A spinning car goes back to its pit slot at rest; a finished car is parked and frozen."""
    env = racing.parallel_env(track="oval", max_steps=10**6, laps=1)
    env.reset(seed=0, options={"pit_order": [4, 3, 2, 1, 0]})
    actions = {a: np.array([0.0, 0.0], dtype=np.float32) for a in env.agents}
    for _ in range(int(env.config.spin_time * env.config.control_hz) + 2):
        env.world.bodies[0].angular_velocity = 12.0
        env.step(actions)
        if env.resets[0]:
            break
    assert env.resets[0] == 1
    pit = env.track.pit_slots[4]
    state = env.world.state()
    assert np.allclose(state[0, :3], pit, atol=0.05) and np.allclose(state[0, 3:], 0.0, atol=0.5)
    assert np.array_equal(state, _per_body(env.world))
    env.world.park(2)  # as a finished car is
    before = env.world.state()
    for _ in range(10):
        env.step({a: np.array([0.0, 1.0], dtype=np.float32) for a in env.agents})
    after = env.world.state()
    assert np.array_equal(after[2], before[2]) and np.array_equal(after, _per_body(env.world))
    assert math.dist(after[1, :2], before[1, :2]) > 0.3  # the others drove on


def _twins(seed: int) -> tuple[World, World]:
    """Two identical worlds of 5 cars on the grid (one steps compiled, one through pymunk's Python API)."""
    track = load_track("oval")
    worlds = (World(track, 5), World(track, 5))
    rng = np.random.default_rng(seed)
    poses = [track.grid_slots[i] + (*rng.normal(0, 0.5, 2), 0.0) for i in range(5)]
    for w in worlds:
        for i, pose in enumerate(poses):
            w.place(i, pose)
    return worlds


def _record(world: World) -> tuple[Any, ...]:
    """Everything a step changes that the env reads: body state, contact counters, zone counts, events, clock."""
    return (
        world.state().tobytes(), world.contact_begins.tobytes(), world.contact_active.tobytes(),
        world.contact_time.tobytes(), world.infield_count.tobytes(), world.pit_count.tobytes(),
        list(world.events), world.time, world.n_touching, world.n_begins,
    )  # fmt: skip


@pytest.mark.parametrize("seed", [0, 1])
def test_compiled_substeps_equal_the_python_api_bit_for_bit(seed):
    """World.step (one compiled call: batch read, tyres, write, cpSpaceStep) against the same calls from Python."""
    compiled, python = _twins(seed)
    rng = np.random.default_rng(seed + 10)
    happened = {"contacts": 0, "events": 0, "infield": 0}
    for k in range(400):  # random driving, held for a second at a time: wall and car contacts, checkpoints, the infield
        if k % 20 == 0:
            steer, throttle = rng.uniform(-1, 1, 5), rng.uniform(-0.3, 1, 5)
        if k == 200:
            for w in (compiled, python):
                w.park(3)  # the rows change: both remap
        for w in (compiled, python):
            w.events.clear()
        compiled.step(steer, throttle)
        if python._rows_changed:  # as World.step does before either path
            python._map_rows()
        python._step_python(steer, throttle)
        assert _record(compiled) == _record(python), f"step {k}"
        happened["contacts"] += int(compiled.n_touching > 0)
        happened["events"] += len(compiled.events)
        happened["infield"] += int(compiled.infield_count.any())
    assert all(v > 0 for v in happened.values()), happened  # the comparison covered every kind of callback


def test_compiled_substeps_refuse_rows_that_were_not_mapped():
    world = _twins(0)[0]
    world.step(np.zeros(5), np.zeros(5))
    intruder = pymunk.Body(1.0, 1.0)
    world.space.add(intruder, pymunk.Circle(intruder, 0.5))  # behind the world's back: no remap
    world.step(np.zeros(5), np.zeros(5))  # pymunk checks the new body first: the Python path
    with pytest.raises(RuntimeError, match="rows were mapped"):
        world.step(np.zeros(5), np.zeros(5))
    assert not world.space._locked  # the space is usable again
    with pytest.raises(RuntimeError, match="rows were mapped"):
        world.state()  # the compiled state read checks its rows too


def test_the_race_profile_names_the_compiled_step_and_splits_a_step():
    from racing.perf import profile_race

    text = profile_race("oval", 60, top=40)
    assert "racing/physics.py" in text and "(substeps)" in text and "(_observe_races)" in text
    rows = [re.match(r"\s+([\d.]+) us\s+[\d.]+ %\s+(.+)", line) for line in text.splitlines()]
    split = {m.group(2): float(m.group(1)) for m in rows if m}
    parts = [us for label, us in split.items() if not label.startswith("env.step")]
    assert len(parts) == 6 and all(
        us > 0.0 for us in parts[:5]
    )  # kernel, its wrapper, state read, advance, observation: each took time
    # the parts add up to the step, up to the printed rounding (0.1 us each, 7 numbers)
    assert sum(parts) == pytest.approx(split["env.step, all of it"], abs=0.05 * (len(parts) + 1))
    chipmunk, kernel = (float(w) for w in re.findall(r"([\d.]+) us", text.splitlines()[-1]))
    assert 0.0 < chipmunk and 0.0 < kernel
