import math

import numpy as np
import pymunk
import pytest

from racing.physics import CAR_MASK, CATEGORIES, OBSTACLE_MASK, CollisionType, World
from racing.sensors import CAR_RAY_ANGLES, OBSTACLE_RAY_ANGLES, cast_rays, lidar, pymunk_lidar
from racing.track import load_track

L, W = 4.5, 1.9


def test_ray_layout_matches_ml_agents():
    assert len(OBSTACLE_RAY_ANGLES) == len(CAR_RAY_ANGLES) == 17
    assert np.degrees(np.abs(CAR_RAY_ANGLES)).max() == pytest.approx(140.0)
    assert np.degrees(CAR_RAY_ANGLES[1]) == pytest.approx(17.5)
    obstacle = np.sort(np.degrees(OBSTACLE_RAY_ANGLES) % 360)
    assert np.allclose(np.diff(obstacle), 360 / 17)  # evenly round the full circle


def test_lidar_golden_distances_on_a_hand_built_world():
    # A wall at x = 10 (y in [-5, 5]) and a wall at y = -4 (x in [-20, 20]); car at the origin facing +x.
    segs = np.array([[10.0, -5.0, 10.0, 5.0], [-20.0, -4.0, 20.0, -4.0]])
    poses = np.array([[0.0, 0.0, 0.0]])
    out = lidar(poses, segs, L, W, np.ones(1, bool), obstacle_range=50.0, car_range=40.0)[0]
    angles = OBSTACLE_RAY_ANGLES
    expected = []
    for a in angles:
        dx, dy = math.cos(a), math.sin(a)
        hits = []
        if dx > 0 and abs(10.0 / dx * dy) <= 5.0:
            hits.append(10.0 / dx)
        if dy < 0 and abs(-4.0 / dy * dx) <= 20.0:
            hits.append(-4.0 / dy)
        expected.append(min([h for h in hits if h <= 50.0], default=50.0) / 50.0)
    assert out[:17] == pytest.approx(np.array(expected, dtype=np.float32), abs=1e-6)
    assert out[0] == pytest.approx(10.0 / 50.0)  # straight ahead: the wall 10 m away
    step = math.radians(360 / 17)
    assert out[2] == pytest.approx(10.0 / math.cos(step) / 50.0, abs=1e-6)  # first ray right: the front wall, 10.72 m
    assert out[4] == pytest.approx(4.0 / math.sin(2 * step) / 50.0, abs=1e-6)  # second ray right: the floor, 5.94 m
    assert out[1] == pytest.approx(
        10.0 / math.cos(step) / 50.0, abs=1e-6
    )  # first ray left: symmetric on the front wall
    assert np.all(out[17:] == 1.0)  # no other car: the car sensor reads "nothing in range"


def test_car_sensor_sees_cars_as_boxes_and_not_itself():
    poses = np.array([[0.0, 0.0, 0.0], [20.0, 0.0, math.pi / 2]])  # car 1 is 20 m ahead, sideways
    out = lidar(poses, np.zeros((0, 4)), L, W, np.ones(2, bool), 60.0, 40.0)
    assert out[0, 17] == pytest.approx((20.0 - W / 2) / 40.0)  # hits car 1's near side
    assert out[1, 17] == 1.0  # car 1 looks along +y: nothing there
    assert np.all(out[:, :17] == 1.0)  # no walls: obstacle sensor sees nothing (cars are invisible to it)
    parked = lidar(poses, np.zeros((0, 4)), L, W, np.array([True, False]), 60.0, 40.0)
    assert np.all(parked == 1.0)  # a parked car is invisible, and sees nothing


def test_obstacle_sensor_sees_walls_through_cars_and_car_sensor_sees_cars_through_walls():
    segs = np.array([[10.0, -5.0, 10.0, 5.0]])  # wall 10 m ahead
    poses = np.array([[0.0, 0.0, 0.0], [5.0, 0.0, 0.0], [16.0, 0.0, 0.0]])  # one car before, one behind the wall
    out = lidar(poses, segs, L, W, np.ones(3, bool), 60.0, 40.0)
    assert out[0, 0] == pytest.approx(10.0 / 60.0)  # through car 1, onto the wall
    assert out[0, 17] == pytest.approx((5.0 - L / 2) / 40.0)  # the nearest car
    out2 = lidar(poses[[0, 2]], segs, L, W, np.ones(2, bool), 60.0, 40.0)
    assert out2[0, 17] == pytest.approx((16.0 - L / 2) / 40.0)  # car behind the wall, through the wall


def test_cast_rays_culls_nothing_it_should_hit():
    rng = np.random.default_rng(0)
    segs = rng.uniform(-30, 30, size=(200, 4))
    origins = rng.uniform(-10, 10, size=(5, 2))
    headings = rng.uniform(-np.pi, np.pi, size=5)
    angles = np.linspace(-np.pi, np.pi, 33)
    got = cast_rays(origins, headings, angles, segs, np.full(200, -1), 25.0, np.zeros(5, bool))
    # Brute force over every ray x segment pair in numpy.
    a = headings[:, None] + angles[None, :]
    d = np.stack([np.cos(a), np.sin(a)], -1)[:, :, None, :]
    p0 = segs[None, None, :, :2] - origins[:, None, None, :]
    e = segs[None, None, :, 2:] - segs[None, None, :, :2]
    den = d[..., 0] * e[..., 1] - d[..., 1] * e[..., 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (p0[..., 0] * e[..., 1] - p0[..., 1] * e[..., 0]) / den
        u = (p0[..., 0] * d[..., 1] - p0[..., 1] * d[..., 0]) / den
    t = np.where((u >= 0) & (u <= 1) & (t >= 0) & (t < 25.0), t, 25.0)
    assert got == pytest.approx(t.min(axis=2), abs=1e-9)


def test_rays_ignore_trigger_zones_and_agree_with_pymunk_queries():
    track = load_track("oval")
    w = World(track, 5)
    for i in range(5):
        w.place(i, track.grid_slots[i])
    for _ in range(40):
        w.step(np.linspace(-0.2, 0.2, 5), np.full(5, 0.6))
    poses = w.state()[:, :3]
    active = np.ones(5, bool)
    ours = lidar(poses, track.static_segments()[0], L, W, active, 60.0, 40.0)
    obstacle_filter = pymunk.ShapeFilter(mask=OBSTACLE_MASK)
    car_filters = [pymunk.ShapeFilter(group=i + 1, mask=CAR_MASK) for i in range(5)]
    theirs = pymunk_lidar(w.space, poses, active, 60.0, 40.0, obstacle_filter, car_filters)
    assert ours == pytest.approx(theirs, abs=1e-5)
    # The zones are in the space and pymunk 7 queries do hit sensors: without the mask a ray stops at one.
    zone_bits = sum(CATEGORIES[t] for t in (CollisionType.CHECKPOINT, CollisionType.INFIELD, CollisionType.PIT))
    unmasked = pymunk.ShapeFilter(mask=OBSTACLE_MASK | zone_bits)
    hit_zone = pymunk_lidar(w.space, poses, active, 60.0, 40.0, unmasked, car_filters)
    assert (hit_zone[:, :17] < ours[:, :17] - 1e-3).any()


def test_noise_is_seeded_and_bounded():
    segs = np.array([[10.0, -5.0, 10.0, 5.0]])
    poses = np.array([[0.0, 0.0, 0.0]])
    a = lidar(poses, segs, L, W, np.ones(1, bool), 60.0, 40.0, np.random.default_rng(1), 0.05)
    b = lidar(poses, segs, L, W, np.ones(1, bool), 60.0, 40.0, np.random.default_rng(1), 0.05)
    assert np.array_equal(a, b) and a.min() >= 0.0 and a.max() <= 1.0


def test_numba_and_per_ray_pymunk_backends_give_the_same_race():
    import racing

    def rollout(backend):
        env = racing.parallel_env(max_steps=120, lidar_backend=backend)
        obs, _ = env.reset(seed=2)
        rng = np.random.default_rng(0)
        trace = []
        while env.agents:
            obs, *_ = env.step({a: rng.uniform(-1, 1, 2) for a in env.agents})
            trace.append(np.stack([obs[a] for a in sorted(obs)]))
        return np.array(trace)

    assert rollout("numba") == pytest.approx(rollout("pymunk"), abs=1e-5)


def _reference_rays(ox, oy, heading, angles, segments, max_range):
    """cast_rays for one car in plain Python floats: the cull, then every survivor, in the kernel's formulas."""
    near = []
    for x0, y0, x1, y1 in segments:
        ex, ey = x1 - x0, y1 - y0
        ll = ex * ex + ey * ey
        ax, ay = x0 - ox, y0 - oy
        t = -(ax * ex + ay * ey) / ll if ll > 0.0 else 0.0
        t = min(max(t, 0.0), 1.0)
        qx, qy = ax + t * ex, ay + t * ey
        if qx * qx + qy * qy <= max_range * max_range:
            near.append((ax, ay, ex, ey))
    out = []
    for a in angles:
        dx, dy = math.cos(heading + a), math.sin(heading + a)
        best = max_range
        for ax, ay, ex, ey in near:
            denom = dx * ey - dy * ex
            if denom == 0.0:
                continue
            t = (ax * ey - ay * ex) / denom
            u = (ax * dy - ay * dx) / denom
            if 0.0 <= u <= 1.0 and 0.0 <= t < best:
                best = t
        out.append(best)
    return out


def test_cast_rays_equal_a_plain_python_reference_bit_for_bit_at_degenerate_segments():
    """Rays parallel to segments, zero-length segments, segments through the origin or ending on a ray."""
    rng = np.random.default_rng(3)
    angles = np.array([0.0, math.pi / 2, math.pi, -math.pi / 2, math.pi / 4, 0.3])
    degenerate = [
        [5.0, 0.0, 9.0, 0.0],  # along the ray at angle 0 (denominator 0)
        [5.0, 1e-300, 9.0, 1e-300],  # nearly along it
        [3.0, 3.0, 3.0, 3.0],  # zero length
        [-2.0, 0.0, 2.0, 0.0],  # through the origin
        [0.0, -4.0, 0.0, 4.0],  # through the origin, across
        [2.0, 2.0, 6.0, 6.0],  # along the ray at pi/4
        [4.0, -1.0, 4.0, 0.0],  # ending on the ray at angle 0
    ]
    background = rng.uniform(-30, 30, size=(40, 4)).tolist()
    hits = 0
    for extra in [[d] for d in degenerate] + [background, degenerate[:3] + degenerate[5:] + background]:
        segs = np.array(extra)  # each alone, so that nothing nearer masks its hit (one through the origin masks all)
        owners = np.full(len(segs), -1)
        for heading in (0.0, 1e-17, -math.pi / 4, 2.0):
            got = cast_rays(np.zeros((1, 2)), np.array([heading]), angles, segs, owners, 25.0, np.zeros(1, bool))
            want = _reference_rays(0.0, 0.0, heading, angles, segs.tolist(), 25.0)
            assert got[0].tolist() == want, (extra, heading)
            hits += sum(w < 25.0 for w in want)
    assert hits > 40  # the rays did hit things
