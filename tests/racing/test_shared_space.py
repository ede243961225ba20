"""Several races in one pymunk space (racing.shared_space): isolated, batched, and the per-race vec_env's outputs."""

import math

import numpy as np
import pytest

import racing
from benchmarks.errors import ConfigError
from racing.heuristic import HeuristicDriver
from racing.physics import Contact, World
from racing.protocol import evaluate
from racing.sensors import lidar, lidar_races
from racing.shared_world import MAX_RACES, SharedWorld
from racing.track import load_track
from racing.trackgen import TRAIN_TRACK_SEEDS, generate_track

OVAL = load_track("oval")


def _per_body(world) -> np.ndarray:
    return np.array([(*b.position, b.angle, *b.velocity, b.angular_velocity) for b in world.bodies])


def _touching_pair(track, s: float) -> list[np.ndarray]:
    """Two poses 4.4 m apart on the centreline: boxes 4.5 m long, so the cars overlap and collide."""
    a = track.pose_at(s)
    b = a.copy()
    b[:2] += 4.4 * np.array([math.cos(a[2]), math.sin(a[2])])
    return [a, b]


def _alone(track, poses, steps, steer, throttle) -> World:
    world = World(track, len(poses))
    for i, pose in enumerate(poses):
        world.place(i, pose)
    for _ in range(steps):
        world.step(steer, throttle)
    return world


@pytest.mark.parametrize("spacing", [0.0, 2000.0])
def test_a_race_never_touches_another_race_sharing_its_space(spacing):
    # Race 0: two cars overlapping (they collide). Race 1: one car on exactly race 0's first car, the other
    # far away. In one space with no spacing the boxes of the two races overlap: they must still not touch.
    poses0 = _touching_pair(OVAL, 40.0)
    poses1 = [poses0[0], OVAL.pose_at(300.0)]
    shared = SharedWorld([OVAL, OVAL], 2, spacing=spacing)
    for g, pose in enumerate(poses0 + poses1):
        shared.place(g, pose)
    steer, throttle = np.array([0.1, -0.1]), np.array([0.6, 0.2])
    for _ in range(40):
        shared.step(np.tile(steer, 2), np.tile(throttle, 2))
    lone0 = _alone(OVAL, poses0, 40, steer, throttle)
    lone1 = _alone(OVAL, poses1, 40, steer, throttle)
    state = shared.state()
    assert lone0.contact_begins[:, Contact.CAR].tolist() == [1, 1]  # the pair did collide
    assert lone1.contact_begins[:, Contact.CAR].tolist() == [0, 0]
    assert np.array_equal(shared.contact_begins, np.concatenate([lone0.contact_begins, lone1.contact_begins]))
    if spacing == 0.0:  # every race in its own coordinates: the same floats as each race alone
        assert np.array_equal(state, np.concatenate([lone0.state(), lone1.state()]))
    else:  # moved far from the origin, the physics rounds differently; translated back, it is the same motion
        assert np.allclose(state, np.concatenate([lone0.state(), lone1.state()]), atol=1e-6)
        assert np.allclose(_per_body(shared)[2:, :2] - [spacing, 0.0], state[2:, :2])


def test_a_race_on_another_track_in_the_same_place_is_invisible_and_intangible():
    other = generate_track(TRAIN_TRACK_SEEDS[0])
    poses0 = [OVAL.pose_at(40.0), OVAL.pose_at(60.0)]
    poses1 = [other.grid_slots[0], other.grid_slots[1]]
    shared = SharedWorld([OVAL, other], 2)
    for g, pose in enumerate(poses0 + poses1):
        shared.place(g, pose)
    steer, throttle = np.array([0.3, -0.4]), np.array([1.0, 1.0])  # race 0 drives into its walls
    for _ in range(60):
        shared.step(np.tile(steer, 2), np.tile(throttle, 2))
    lone0, lone1 = _alone(OVAL, poses0, 60, steer, throttle), _alone(other, poses1, 60, steer, throttle)
    assert lone0.contact_begins[:, 1:].sum() > 0  # race 0 hit the oval's walls
    assert np.array_equal(shared.state(), np.concatenate([lone0.state(), lone1.state()]))
    assert np.array_equal(shared.contact_begins, np.concatenate([lone0.contact_begins, lone1.contact_begins]))
    assert np.array_equal(shared.contact_time, np.concatenate([lone0.contact_time, lone1.contact_time]))


def test_rays_of_a_race_see_its_own_cars_and_walls_only():
    poses = np.array([*_touching_pair(OVAL, 40.0), OVAL.pose_at(70.0)])
    other = generate_track(TRAIN_TRACK_SEEDS[1])
    seg0, seg1 = OVAL.static_segments()[0], other.static_segments()[0]
    active = np.ones(6, dtype=bool)
    # Race 1's cars are race 0's, shifted 3 m: right next to race 0's, on another track.
    both = np.concatenate([poses, poses + [3.0, 0.0, 0.0]])
    segments = np.concatenate([seg0, seg1])
    rays = lidar_races(both, segments, np.array([0, len(seg0)]), np.array([len(seg0), len(segments)]), 4.5, 1.9, active, 60.0, 40.0, 3)  # fmt: skip
    assert np.array_equal(rays[:3], lidar(poses, seg0, 4.5, 1.9, active[:3], 60.0, 40.0))
    assert np.array_equal(rays[3:], lidar(both[3:], seg1, 4.5, 1.9, active[3:], 60.0, 40.0))
    same_track = lidar_races(both, seg0, np.zeros(2, np.int64), np.full(2, len(seg0)), 4.5, 1.9, active, 60.0, 40.0, 3)
    assert np.array_equal(same_track[3:], lidar(both[3:], seg0, 4.5, 1.9, active[3:], 60.0, 40.0))
    assert (rays[0, 17:] < 1.0).any()  # race 0's car 0 sees its neighbour...
    assert not np.array_equal(
        rays[0], lidar(both[[0, 3]], seg0, 4.5, 1.9, active[:2], 60.0, 40.0)[0]
    )  # ...not race 1's


@pytest.mark.parametrize("park", [(), (1,), (0, 5, 7)])
def test_batched_state_equals_per_body_state_after_random_steps(park):
    world = SharedWorld([OVAL] * 3, 3)
    rng = np.random.default_rng(len(park))
    for g in range(9):
        world.place(g, OVAL.grid_slots[g % 3])
    for k in range(120):
        if k == 60:
            for g in park:
                world.park(g)
        world.step(rng.uniform(-1, 1, 9), rng.uniform(-0.2, 1, 9))
    assert np.array_equal(world.state(), _per_body(world))
    live = [g for g in range(9) if g not in park]
    moved = np.linalg.norm(world.state()[live, :2] - OVAL.grid_slots[[g % 3 for g in live], :2], axis=1)
    assert (moved > 1.0).all()
    world.reset_race(1)  # a fresh race 1: out of the space, counters at zero, then back on the grid
    assert not world.active[3:6].any() and not world.contact_begins[3:6].any() and world.times[1] == 0.0
    for g in range(3, 6):
        world.enter(g, OVAL.grid_slots[g - 3])
    world.step(np.zeros(9), np.ones(9))
    assert np.array_equal(world.state(), _per_body(world))


def test_too_many_races_for_one_space_and_bad_shared_space_values():
    with pytest.raises(ConfigError, match="shared_space=False"):
        SharedWorld([OVAL] * (MAX_RACES + 1), 1)
    with pytest.raises(ConfigError, match="shared_space"):
        racing.vec_env(num_races=1, shared_space="yes")
    with pytest.raises(ConfigError, match="lidar_backend"):
        racing.vec_env(num_races=1, shared_space=True, lidar_backend="pymunk")
    assert racing.vec_env(num_races=1, lidar_backend="pymunk").shared is None  # automatic: one world per race
    assert racing.vec_env(num_races=2).shared is not None


def _rollout(shared: bool, steps: int, noise: float = 0.3, seed: int = 5, **kwargs):
    venv = racing.vec_env(shared_space=shared, **kwargs)
    venv.seed(seed)
    obs = venv.reset()
    driver, rng = HeuristicDriver(), np.random.default_rng(seed)
    out = [(obs, None, None, venv.reset_infos)]
    for _ in range(steps):
        obs, rewards, dones, infos = venv.step(driver.predict(obs)[0] + rng.normal(0.0, noise, (venv.num_envs, 2)))
        out.append((obs, rewards, dones, infos))
    return out, venv


def _same(a, b) -> bool:
    (oa, ra, da, ia), (ob, rb, db, ib) = a, b
    if not np.array_equal(oa, ob) or (ra is not None and not (np.array_equal(ra, rb) and np.array_equal(da, db))):
        return False
    return all(list(x) == list(y) and all(np.array_equal(x[k], y[k]) for k in x) for x, y in zip(ia, ib, strict=True))


def test_same_seed_same_rollout_and_the_per_race_outputs_bit_for_bit():
    kwargs = {"num_races": 4, "laps": 1, "max_steps": 250, "start_jitter": 0.5, "ray_noise_std": 0.01}
    a, venv = _rollout(True, 320, **kwargs)
    b, _ = _rollout(True, 320, **kwargs)
    c, _ = _rollout(False, 320, **kwargs)
    assert venv.shared is not None
    assert all(_same(x, y) for x, y in zip(a, b, strict=True))  # within the shared space
    # Against one world per race: every observation, reward, done and info is the same, races reset at
    # max_steps included. (Each race's floats are those of a race alone as long as Chipmunk orders each
    # race's contact pairs as it would alone; a car-car contact can break that: see the next test.)
    assert all(_same(x, y) for x, y in zip(a, c, strict=True))
    assert sum(bool(d.any()) for _, _, d, _ in a[1:]) >= 1  # a race ended and restarted on the way


def test_after_a_car_car_contact_the_two_implementations_may_part_by_rounding():
    # This circuit rollout (found by search) is bit-identical for 468 steps, then two cars of race 0 touch and
    # Chipmunk solves their contact with the pair in the other order: the states part by about 1e-15 m and
    # then, the driving being chaotic, race by race. The heuristic still finishes its laps in both.
    kwargs = {"num_races": 4, "track": "circuit", "laps": 2, "max_steps": 400, "ray_noise_std": 0.02}
    a, _ = _rollout(True, 520, noise=0.6, seed=3, rewards={"progress_per_m": 0.05}, **kwargs)
    b, _ = _rollout(False, 520, noise=0.6, seed=3, rewards={"progress_per_m": 0.05}, **kwargs)
    assert all(_same(x, y) for x, y in zip(a[:400], b[:400], strict=True))
    close = [np.allclose(x[0], y[0], atol=1e-4) for x, y in zip(a, b, strict=True)]
    assert all(close[:470])


@pytest.mark.parametrize("spacing", [0.0, 1000.0])
def test_heuristic_race_times_in_the_shared_space_match_the_single_race(spacing):
    # park mode races each car to its finish, as the protocol's race does; 4 races of 5 cars, one lap. With the
    # races 1 km apart, the checkpoints and observations are translated back into each track's coordinates.
    venv = racing.vec_env(num_races=4, on_finish="park", laps=1, max_steps=1500, start_jitter=0.5, spacing=spacing)
    venv.seed(11)
    obs, driver = venv.reset(), HeuristicDriver()
    times: list[float] = []
    for _ in range(1500):
        obs, _, dones, infos = venv.step(driver.predict(obs)[0])
        times += [i["race_time"] for i, d in zip(infos, dones, strict=True) if d and "race_time" in i]
        if len(times) >= 20:
            break
    assert len(times) == 20  # every car of every race finished
    single = [r["race_time_s"] for r in evaluate(HeuristicDriver(), "oval", races=4, laps=1, seed=11)]
    assert abs(np.mean(times) - np.mean(single)) < 1.0, (np.mean(times), np.mean(single))
    assert np.std(times) < 3.0


def test_pit_resets_and_finishing_hold_in_the_shared_space():
    venv = racing.vec_env(num_races=3, laps=1, on_finish="park", max_steps=10**6)
    venv.seed(2)
    venv.reset()
    race = venv.races[1]
    race.world.bodies[2].angular_velocity = 12.0  # car 2 of race 1 spins out...
    before = [r.world.state().copy() for r in venv.races]
    for _ in range(int(race.config.spin_time * race.config.control_hz) + 2):
        race.world.bodies[2].angular_velocity = 12.0
        _, rewards, _, infos = venv.step(np.zeros((15, 2)))
        if race.resets[2]:
            break
    assert race.resets.tolist() == [0, 0, 1, 0, 0] and infos[7]["resets"] == 1 and infos[7]["rewards"]["reset"] == -5.0
    assert not venv.races[0].resets.any() and not venv.races[2].resets.any()
    state = race.world.state()
    pit = race.track.pit_slots[race.pit_order[2]]
    assert np.allclose(state[2, :3], pit, atol=0.05) and np.allclose(state[2, 3:], 0.0, atol=0.5)
    assert np.array_equal(venv.shared.world.state(), _per_body(venv.shared.world))
    assert np.allclose(venv.races[0].world.state()[:, :2], before[0][:, :2], atol=1.0)  # the others stood still
    # Stuck: pinned against the outer wall at rest for stuck_time, a car goes back to its pit slot too.
    world = venv.races[2].world
    s = 120.0
    x, y, h = race.track.pose_at(s, -(race.track.half_width[0] + 2.5))
    for _ in range(int(race.config.stuck_time * race.config.control_hz) + 5):
        world.place(0, np.array([x, y, h + math.pi / 2]))
        venv.step(np.zeros((15, 2)))
        if venv.races[2].resets[0]:
            break
    assert venv.races[2].resets[0] == 1


def test_reset_race_restarts_only_the_finished_race():
    venv = racing.vec_env(num_races=2, laps=1)
    venv.reset()
    race = venv.races[0]
    from tests.racing.helpers import launch

    cps = race.track.checkpoints
    steps_before = venv.races[1].steps
    for s in [-4.0] + [cp.s - 4.0 for cp in cps[1:]] + [-4.0]:
        launch(race, 0, s)
        for _ in range(3):
            _, _, dones, infos = venv.step(np.zeros((10, 2)))
            if dones[0]:
                break
    assert dones[:5].all() and not dones[5:].any()
    assert infos[0]["TimeLimit.truncated"] is False and "race_time" in infos[0]
    assert race.steps == 0 and not race.finished.any() and not race.world.contact_begins.any()
    assert venv.races[1].steps > steps_before and venv.races[1].steps >= 3
    assert np.allclose(race.world.state()[:, 3:], 0.0)  # back on the grid at rest


def test_procedural_races_in_the_shared_space_draw_their_tracks_as_the_per_race_envs_do():
    kwargs = {"num_races": 3, "track_seeds": "train", "max_steps": 40}
    a, venv = _rollout(True, 130, **kwargs)
    b, per_race = _rollout(False, 130, **kwargs)
    assert venv.shared is not None and not venv.shared.same_track  # three races, three generated tracks
    assert [r.track_seed for r in venv.races] == [r.track_seed for r in per_race.races]
    assert [r.track.name for r in venv.races] == [f"gen-{r.track_seed}" for r in venv.races]
    assert all(_same(x, y) for x, y in zip(a, b, strict=True))
    first = [info["track_seed"] for info in a[0][3]]  # the reset infos name each race's track
    assert len(set(first)) == 3 and first == [s for s in first[::5] for _ in range(5)]
