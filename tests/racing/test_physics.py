import math

import numpy as np
import pytest

from racing.physics import CONTACT_COLUMNS, CarParams, Contact, World
from racing.track import load_track


@pytest.fixture(scope="module")
def oval():
    return load_track("oval")


def _world(track, n=1):
    return World(track, n)


def test_car_accelerates_to_a_bounded_top_speed(oval):
    w = _world(oval)
    w.place(0, np.array([-100.0, 0.0, 0.0]))
    for _ in range(20):  # 1 s flat out
        w.step(np.zeros(1), np.ones(1))
    v1 = w.state()[0, 3]
    assert 4.0 < v1 < 7.0  # ~5.8 m/s^2 from 7 kN on 1200 kg, less drag
    # Top speed where power / v = drag v^2 + rolling: ~38-39 m/s.
    car = CarParams()
    f = lambda v: car.max_power / v - car.drag * v * v - car.rolling * car.mass * 9.81  # noqa: E731
    lo, hi = 10.0, 80.0
    for _ in range(60):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if f(mid) > 0 else (lo, mid)
    assert 35.0 < lo < 42.0


def test_reversing_is_possible_and_capped(oval):
    w = _world(oval)
    w.place(0, np.array([0.0, 0.0, 0.0]))  # 5 s of reversing stays on the straight
    for _ in range(100):
        w.step(np.zeros(1), -np.ones(1))
    vx = w.state()[0, 3]
    assert -8.5 < vx < -6.0


def test_grip_is_limited_so_the_car_slides(oval):
    w = _world(oval)
    w.place(0, np.array([-100.0, 0.0, 0.0]))
    w.bodies[0].velocity = (30.0, 0.0)
    prev = w.state()[0]
    accel, yaw = [], []
    for _ in range(10):
        w.step(np.ones(1), np.zeros(1))  # full lock at 30 m/s
        cur = w.state()[0]
        v_prev, v_cur = prev[3:5], cur[3:5]
        turn = math.atan2(v_cur[1], v_cur[0]) - math.atan2(v_prev[1], v_prev[0])
        accel.append(abs(turn) / w.dt * np.linalg.norm(v_cur))  # centripetal acceleration of the path
        yaw.append(abs(cur[5]))
        prev = cur
    # Kinematically, full lock at 30 m/s is a 5.6 m radius: 160 m/s^2 and 5.3 rad/s. The tyres give ~12 m/s^2.
    assert max(accel) < 1.2 * 9.81 * 1.15
    assert max(accel) > 5.0
    w2 = _world(oval)
    w2.place(0, np.array([-100.0, 0.0, 0.0]))
    w2.bodies[0].velocity = (3.0, 0.0)
    for _ in range(10):
        w2.step(np.full(1, 0.5), np.full(1, 0.1))
    x, y, h, vx, vy, wz = w2.state()[0]
    rear_lateral = -vx * math.sin(h) + vy * math.cos(h) - wz * 1.35
    assert abs(rear_lateral) < 0.05  # at low speed the tyres hold: the rear axle does not slide
    radius = 2.7 / math.tan(0.5 * 0.45)
    assert wz == pytest.approx(math.hypot(vx, vy) / radius, rel=0.15)  # and it turns like a bicycle


def _drive_into(track, pose, speed, steps=30, n=1, extra=None):
    w = World(track, n)
    for i in range(n):
        w.place(i, np.array([1e3 + 50 * i, 1e3, 0.0]))
    w.place(0, np.asarray(pose, float))
    w.bodies[0].velocity = (speed * math.cos(pose[2]), speed * math.sin(pose[2]))
    if extra is not None:
        extra(w)
    for _ in range(steps):
        w.step(np.zeros(n), np.full(n, 0.3))
    return w


@pytest.mark.parametrize(
    ("column", "where"),
    [
        ("outer_border", lambda t: (*t.pose_at(10.0, -4.0)[:2], -math.pi / 2)),
        ("inner_border", lambda t: (*t.pose_at(110.0, 6.0)[:2], t.pose_at(110.0)[2] + math.pi / 2)),
        ("building", lambda t: (-90.0, 45.0, 0.0)),
    ],
)
def test_each_obstacle_type_is_counted_separately(oval, column, where):
    w = _drive_into(oval, where(oval), 10.0)
    k = CONTACT_COLUMNS.index(column)
    assert w.contact_begins[0, k] >= 1
    assert w.contact_time[0, k] > 0.0
    others = [c for j, c in enumerate(w.contact_begins[0]) if j != k]
    assert others == [0] * 3


def test_car_contacts_count_for_both_cars(oval):
    def second(w):
        w.place(1, np.array([-80.0, 25.0, math.pi]))
        w.bodies[1].velocity = (-5.0, 0.0)

    w = _drive_into(oval, (-95.0, 25.0, 0.0), 5.0, steps=20, n=2, extra=second)
    assert w.contact_begins[0, Contact.CAR] >= 1 and w.contact_begins[1, Contact.CAR] >= 1
    assert w.contact_begins[:, [Contact.OUTER_BORDER, Contact.INNER_BORDER, Contact.BUILDING]].sum() == 0


def test_contact_begin_counted_once_and_duration_accumulates(oval):
    w = _drive_into(oval, (*oval.pose_at(10.0, -4.0)[:2], -math.pi / 2), 3.0, steps=20)
    t1 = w.contact_time[0, Contact.OUTER_BORDER]
    assert t1 > 0.0
    for _ in range(20):  # keep pushing into the wall for 1 s
        w.step(np.zeros(1), np.full(1, 0.3))
    assert w.contact_time[0, Contact.OUTER_BORDER] == pytest.approx(t1 + 1.0, abs=0.1)
    assert w.contact_begins[0, Contact.OUTER_BORDER] <= 2  # one push, not one count per substep


def test_parked_car_leaves_the_world(oval):
    w = World(oval, 2)
    w.place(0, np.array([-60.0, 0.0, 0.0]))
    w.place(1, np.array([-50.0, 0.0, 0.0]))
    w.park(1)
    w.bodies[0].velocity = (15.0, 0.0)
    for _ in range(20):
        w.step(np.zeros(2), np.zeros(2))
    assert w.contact_begins.sum() == 0  # drove straight through where car 1 was
    assert w.state()[0, 0] > -47.0  # its centre is past where car 1 stood


def test_contact_columns_are_named():
    assert CONTACT_COLUMNS == ("car", "outer_border", "inner_border", "building")
    assert [int(c) for c in Contact] == [0, 1, 2, 3]
