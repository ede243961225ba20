"""The pymunk world of a race: static track shapes, car bodies, tyre forces, contacts.

One :class:`World` holds one race. It knows the track and the cars, and nothing
about rewards or observations: it records what happened (contact begins and
durations, trigger-zone entries and exits) for the env to score.

Stepping. :meth:`World.step` holds one action for ``substeps`` physics substeps of
``dt / substeps`` each. The env's defaults are a 20 Hz control rate (as the paper's
~500 steps a lap) and 3 substeps, i.e. physics at 60 Hz (16.7 ms; Unity's default
fixed step is 20 ms): at the 39 m/s top speed a car moves 0.65 m per substep, less
than its 0.95 m half width, so a car cannot cross a wall in one substep (the
hypothesis test in ``tests/racing`` drives extreme actions to check it).

Tyre model (after the classic top-down car of iforce2d, in impulse form). Every
substep, for each car:

- drive force ``throttle x min(max_drive_force, max_power / |v|)`` along the
  heading; braking ``throttle x brake_force`` while moving forward and the throttle
  is negative; reversing ``throttle x reverse_force`` once nearly stopped, up to
  ``max_reverse_speed``;
- aerodynamic drag ``-drag x v |v|`` and rolling resistance ``-rolling x m g``;
- lateral grip: at the rear axle, then at the front axle (turned by the steering
  angle), the impulse that cancels the wheel's sideways velocity, clipped to the
  friction limit ``grip x (m g / 2) x h``. Beyond the limit the car slides.

The forces are computed for all cars at once by a numba kernel (:func:`tyre_rows`),
on the state of every body read and written in one call each way through
:mod:`racing.batch` (pymunk.batch); pymunk integrates the bodies and resolves contacts.
A whole control step, every substep's read, tyre kernel, write and ``cpSpaceStep``, is
one compiled call (:func:`substeps`, calling Chipmunk through :mod:`racing._native`): no
Python work per body or per substep, only the collision callbacks (contact begins and
ends, zone entries and exits), which Chipmunk calls when they happen.

:class:`RaceSpace` is the space of one or more races' cars (handlers, stepping, state);
:class:`World` is that of one race, :class:`racing.shared_world.SharedWorld` that of several.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum
from typing import Any

import numpy as np
import pymunk
from numba import njit
from pymunk import batch
from pymunk.autogeometry import convex_decomposition

from racing import _native
from racing.batch import BodyBatch
from racing.track import Track, Wall

GRAVITY = 9.81  # [m/s^2]

_F = batch.BodyFields
_TYRE_IN = _F.ANGLE | _F.VELOCITY | _F.ANGULAR_VELOCITY
"""What a substep reads of every body: float rows ``angle, vx, vy, yaw rate`` (:func:`tyre_rows`); no ``BODY_ID``,
whose int buffer the compiled reads would have to rewind too (the rows are mapped by :data:`_IDS`' read)."""
_TYRE_OUT = _F.VELOCITY | _F.ANGULAR_VELOCITY
"""What a substep writes back: float rows ``vx, vy, yaw rate``."""
_STATE = _F.ANGLE | _F.POSITION | _F.VELOCITY | _F.ANGULAR_VELOCITY
"""What :meth:`World.state` reads (compiled, :func:`read_state`): float rows ``angle, x, y, vx, vy, yaw rate``."""
_IDS = _F.BODY_ID
"""What maps the rows to cars (:meth:`RaceSpace._map_rows`): each row's ``Body.id``."""


class CollisionType(IntEnum):
    """Collision type of every pymunk shape in a race."""

    CAR = 1
    OUTER_BORDER = 2
    INNER_BORDER = 3
    BUILDING = 4
    CHECKPOINT = 5
    INFIELD = 6
    PIT = 7


CATEGORIES: dict[CollisionType, int] = {t: 1 << (int(t) - 1) for t in CollisionType}
"""The ``ShapeFilter`` category bit of each collision type (the one table)."""

SENSOR_TYPES: tuple[CollisionType, ...] = (CollisionType.CHECKPOINT, CollisionType.INFIELD, CollisionType.PIT)
OBSTACLE_TYPES: tuple[CollisionType, ...] = (
    CollisionType.OUTER_BORDER,
    CollisionType.INNER_BORDER,
    CollisionType.BUILDING,
)
OBSTACLE_MASK = sum(CATEGORIES[t] for t in OBSTACLE_TYPES)
"""Mask of what the obstacle sensor sees: walls and buildings (not cars, not zones)."""
CAR_MASK = CATEGORIES[CollisionType.CAR]
"""Mask of what the car sensor sees: cars only."""

COLLISION_OF_WALL: dict[Wall, CollisionType] = {
    Wall.OUTER_BORDER: CollisionType.OUTER_BORDER,
    Wall.INNER_BORDER: CollisionType.INNER_BORDER,
    Wall.BUILDING: CollisionType.BUILDING,
}
"""The collision type of each kind of track wall (:class:`racing.track.Wall`)."""


class Contact(IntEnum):
    """Columns of :attr:`World.contact_begins`, :attr:`World.contact_active`, :attr:`World.contact_time`."""

    CAR = 0
    OUTER_BORDER = 1
    INNER_BORDER = 2
    BUILDING = 3


CONTACT_COLUMNS: tuple[str, ...] = tuple(c.name.lower() for c in Contact)
"""Names of the :class:`Contact` columns: ``("car", "outer_border", "inner_border", "building")``."""
_COLUMN_OF = {CollisionType[c.name]: int(c) for c in Contact}


@dataclass(frozen=True)
class CarParams:
    """A car's size, mass and tyre/engine parameters (SI units). Defaults: a small saloon."""

    length: float = 4.5  # [m]
    width: float = 1.9  # [m]
    mass: float = 1200.0  # [kg]
    axle_offset: float = 1.35  # [m] from the centre of mass to each axle (wheelbase 2.7 m)
    max_steer: float = 0.45  # [rad] steering angle at |steer| = 1 (26 deg)
    max_drive_force: float = 7000.0  # [N] at low speed
    max_power: float = 120_000.0  # [W]
    brake_force: float = 14_000.0  # [N]
    reverse_force: float = 3500.0  # [N]
    max_reverse_speed: float = 8.0  # [m/s]
    drag: float = 2.0  # [kg/m]: drag force = drag x v^2
    rolling: float = 0.015  # rolling-resistance coefficient
    grip: float = 1.2  # tyre friction coefficient (lateral)
    angular_damping: float = 0.5  # [1/s]
    friction: float = 0.4  # pymunk contact friction of the body
    elasticity: float = 0.2  # pymunk contact elasticity
    wall_friction: float = 2.0  # pymunk friction of the border walls: a contact uses the product with ``friction`` (0.8, scraping concrete)
    wall_elasticity: float = 0.3  # pymunk elasticity of the border walls

    @property
    def moment(self) -> float:
        """Moment of inertia of the box [kg m^2]."""
        return float(pymunk.moment_for_box(self.mass, (self.length, self.width)))


@njit(cache=True, inline="always")
def _tyre_car(angle, vx, vy, w, steer, throttle, p, h):  # noqa: ANN001, ANN202  # fmt: skip
    """One car's ``vx, vy, yaw rate`` after one substep of tyre and engine forces (see :func:`tyre_kernel`)."""
    mass, inertia, axle, max_steer = p[0], p[1], p[2], p[3]
    f_max, power, f_brake, f_rev, v_rev = p[4], p[5], p[6], p[7], p[8]
    drag, rolling, grip, ang_damp = p[9], p[10], p[11], p[12]
    j_max = grip * mass * GRAVITY * 0.5 * h
    c, s = math.cos(angle), math.sin(angle)
    vf = vx * c + vy * s
    t = throttle
    if t >= 0.0:
        force = t * min(f_max, power / max(abs(vf), 1.0))
    elif vf > 0.5:
        force = t * f_brake
    elif vf > -v_rev:
        force = t * f_rev
    else:
        force = 0.0
    force -= drag * vf * abs(vf)
    force -= rolling * mass * GRAVITY * min(max(vf / 0.5, -1.0), 1.0)
    vx += c * force / mass * h
    vy += s * force / mass * h
    delta = steer * max_steer
    for axle_sign in (-1.0, 1.0):  # rear, then front
        rx, ry = axle_sign * axle * c, axle_sign * axle * s
        if axle_sign > 0:
            nx, ny = -math.sin(angle + delta), math.cos(angle + delta)
        else:
            nx, ny = -s, c
        px, py = vx - w * ry, vy + w * rx
        u = px * nx + py * ny
        rn = rx * ny - ry * nx
        k = 1.0 / mass + rn * rn / inertia
        j = min(max(-u / k, -j_max), j_max)
        vx += j * nx / mass
        vy += j * ny / mass
        w += rn * j / inertia
    w *= 1.0 - ang_damp * h
    return vx, vy, w


@njit(cache=True)
def tyre_kernel(state: np.ndarray, steer: np.ndarray, throttle: np.ndarray, p: np.ndarray, h: float) -> np.ndarray:
    """Advance the velocities of cars by one substep of tyre and engine forces.

    Args:
        state: flat array of ``angle [rad], vx, vy [m/s], yaw rate [rad/s]`` per car,
            shape (4 M,).
        steer, throttle: shape (M,), in [-1, 1].
        p: packed :class:`CarParams` (see :func:`pack_params`).
        h: substep [s].

    Returns:
        Flat array of the new ``vx, vy, yaw rate`` per car, shape (3 M,).
    """
    m = steer.shape[0]
    out = np.empty(3 * m)
    for i in range(m):
        vx, vy, w = _tyre_car(state[4 * i], state[4 * i + 1], state[4 * i + 2], state[4 * i + 3], steer[i], throttle[i], p, h)  # fmt: skip
        out[3 * i], out[3 * i + 1], out[3 * i + 2] = vx, vy, w
    return out


@njit(cache=True)
def tyre_rows(rows: np.ndarray, car_of_row: np.ndarray, steer: np.ndarray, throttle: np.ndarray, p: np.ndarray, h: float, out: np.ndarray) -> None:  # noqa: E501  # fmt: skip
    """:func:`tyre_kernel` on the rows of a :mod:`pymunk.batch` read, written into ``out`` in place.

    Args:
        rows: flat ``angle, vx, vy, yaw rate`` per body of the space, in the space's
            order (``BodyFields.ANGLE | VELOCITY | ANGULAR_VELOCITY``), shape (4 R,).
        car_of_row: shape (R,): the car index of each row, or -1 for a body that is not
            a car (the space's static body), whose velocities are copied unchanged.
        steer, throttle: shape (N,) per car, in [-1, 1].
        p: packed :class:`CarParams`.
        h: substep [s].
        out: shape (3 R,): the new ``vx, vy, yaw rate`` per row (``VELOCITY | ANGULAR_VELOCITY``).
    """
    for r in range(car_of_row.shape[0]):
        i = car_of_row[r]
        vx, vy, w = rows[4 * r + 1], rows[4 * r + 2], rows[4 * r + 3]
        if i >= 0:
            vx, vy, w = _tyre_car(rows[4 * r], vx, vy, w, steer[i], throttle[i], p, h)
        out[3 * r], out[3 * r + 1], out[3 * r + 2] = vx, vy, w


@njit(cache=True)
def _state_of_rows(rows: np.ndarray, car_of_row: np.ndarray, out: np.ndarray) -> None:
    """Rows ``angle, x, y, vx, vy, yaw rate`` of a :data:`_STATE` read into ``out[car]`` = ``x, y, angle, vx, vy, yaw rate``."""
    for r in range(car_of_row.shape[0]):
        i = car_of_row[r]
        if i >= 0:
            out[i, 0], out[i, 1], out[i, 2] = rows[6 * r + 1], rows[6 * r + 2], rows[6 * r]
            out[i, 3], out[i, 4], out[i, 5] = rows[6 * r + 3], rows[6 * r + 4], rows[6 * r + 5]


@njit(cache=True)
def _add_contact_time(active: np.ndarray, time: np.ndarray, h: float) -> None:
    """``time += h`` where ``active > 0`` (both of shape (N, 4)), in place."""
    for i in range(active.shape[0]):
        for j in range(active.shape[1]):
            if active[i, j] > 0:
                time[i, j] += h


@njit(cache=True)
def substeps(calls, rows, n_rows, out, n_out, car_of_row, steer, throttle, p, h, n_substeps, times, contact_active, contact_time):  # noqa: ANN001, ANN201, E501  # fmt: skip
    """One control step of a space's cars in one compiled call (:meth:`RaceSpace.step`).

    Each of the ``n_substeps`` substeps makes the calls that :meth:`RaceSpace._step_python`
    makes through pymunk's Python API, in the same order: the :mod:`pymunk.batch` read of
    every body into ``rows``, :func:`tyre_rows` into ``out``, the batched write, then
    ``cpSpaceStep(space, h)`` (collision callbacks run inside it); then every race's clock
    advances by ``h`` and each touching car's contact time by ``h`` (:func:`_add_contact_time`).

    Args:
        calls: uint64 addresses: ``cpSpaceStep``, ``cpSpaceEachBody``, the batched getter
            and setter, the ``cpSpace``, the tyre read's and write's ``pmBatchedData``
            (:mod:`racing._native`, :class:`racing.batch.BodyBatch`), then the state
            read's (:func:`read_state`).
        rows, n_rows: the read's float buffer and its count (``float_count``).
        out, n_out: the write's float buffer and its count.
        car_of_row, steer, throttle, p, h: as :func:`tyre_rows`.
        n_substeps: substeps.
        times: each race's clock [s], advanced in place.
        contact_active, contact_time: the cars' contact counters, shape (R n, 4)
            (``contact_active`` is changed by the callbacks during ``cpSpaceStep``).
    """
    step_fn, each_fn, get_fn, set_fn, space, read_data, write_data = calls[0], calls[1], calls[2], calls[3], calls[4], calls[5], calls[6]  # noqa: E501  # fmt: skip
    n_floats = 4 * car_of_row.shape[0]
    for _ in range(n_substeps):
        n_rows[0] = 0
        _native.space_each_body(each_fn, space, get_fn, read_data)
        if n_rows[0] != n_floats:
            raise RuntimeError("the space's bodies changed since their rows were mapped")
        tyre_rows(rows, car_of_row, steer, throttle, p, h, out)
        n_out[0] = 0  # the setter reads from the start
        _native.space_each_body(each_fn, space, set_fn, write_data)
        _native.space_step(step_fn, space, h)
        for r in range(times.shape[0]):
            times[r] += h
        _add_contact_time(contact_active, contact_time, h)


@njit(cache=True)
def read_state(calls, rows, n_rows, car_of_row, out):  # noqa: ANN001, ANN201  # fmt: skip
    """Every car's ``x, y, angle, vx, vy, yaw rate`` into ``out[car]``: one batched read of the space (:data:`_STATE`).

    ``calls`` as :func:`substeps` (its entry 7: the state read's ``pmBatchedData``);
    ``rows, n_rows``: the read's float buffer and its count; ``car_of_row`` as :func:`tyre_rows`.
    """
    n_rows[0] = 0
    _native.space_each_body(calls[1], calls[4], calls[2], calls[7])
    if n_rows[0] != 6 * car_of_row.shape[0]:
        raise RuntimeError("the space's bodies changed since their rows were mapped")
    _state_of_rows(rows, car_of_row, out)


def pack_params(p: CarParams) -> np.ndarray:
    """The parameters :func:`tyre_kernel` reads, as one float array."""
    return np.array(
        [
            p.mass,
            p.moment,
            p.axle_offset,
            p.max_steer,
            p.max_drive_force,
            p.max_power,
            p.brake_force,
            p.reverse_force,
            p.max_reverse_speed,
            p.drag,
            p.rolling,
            p.grip,
            p.angular_damping,
        ],
        dtype=np.float64,
    )


def _filter(kind: CollisionType, group: int = 0) -> pymunk.ShapeFilter:
    return pymunk.ShapeFilter(group=group, categories=CATEGORIES[kind])


def add_track_shapes(
    space: pymunk.Space,
    track: Track,
    car: CarParams,
    shape_filter: Any,
    zone_index: dict[pymunk.Shape, int],
    offset: tuple[float, float] = (0.0, 0.0),
) -> list[pymunk.Shape]:
    """Add ``track``'s static shapes to ``space`` (on its static body): walls, buildings, then the trigger zones.

    Args:
        space: the space.
        track: the track.
        car: the car parameters (the walls' friction and elasticity).
        shape_filter: ``shape_filter(kind)`` gives the ``ShapeFilter`` of a shape of collision type ``kind``.
        zone_index: filled with each zone shape's index (the checkpoint's; 0 for infield and pit pieces).
        offset: added to every vertex [m] (0 keeps the track's own coordinates).

    Returns:
        The shapes added, in the order they were added (the order the spatial index sees).
    """
    static, added = space.static_body, []
    dx, dy = offset

    def moved(points: Any) -> list[tuple[float, float]]:
        return [(float(x) + dx, float(y) + dy) for x, y in points] if (dx or dy) else [tuple(p) for p in points]

    def add(shape: pymunk.Shape, kind: CollisionType) -> None:
        shape.collision_type = kind
        shape.filter = shape_filter(kind)
        space.add(shape)
        added.append(shape)

    segments, kinds = track.static_segments()
    for (x0, y0, x1, y1), wall in zip(segments, kinds, strict=True):
        kind = COLLISION_OF_WALL[Wall(int(wall))]
        if kind is CollisionType.BUILDING:
            continue
        a, b = moved([(x0, y0), (x1, y1)])
        seg = pymunk.Segment(static, a, b, 0.0)
        seg.friction, seg.elasticity = car.wall_friction, car.wall_elasticity
        add(seg, kind)
    for building in track.buildings:
        poly = pymunk.Poly(static, moved(building.corners()))
        poly.friction, poly.elasticity = 0.5, 0.2
        add(poly, CollisionType.BUILDING)
    zones: list[tuple[list[tuple[float, float]], CollisionType, int]] = [
        (moved(cp.corners()), CollisionType.CHECKPOINT, cp.index) for cp in track.checkpoints
    ]
    for hull in convex_decomposition([tuple(p) for p in track.infield] + [tuple(track.infield[0])], 0.1):
        zones.append((moved(hull), CollisionType.INFIELD, 0))
    zones += [(moved(quad), CollisionType.PIT, 0) for quad in track.pit_zone]
    for vertices, kind, index in zones:
        zone = pymunk.Poly(static, vertices)
        zone.sensor = True
        zone_index[zone] = index
        add(zone, kind)
    return added


class RaceSpace:
    """The cars and track shapes of one or more races in one pymunk space: what :class:`World` and
    :class:`racing.shared_world.SharedWorld` share.

    Car ``g = r n + i`` is car i of race r (``n = n_cars``; a :class:`World` is one race, so
    ``g = i``). Contact bookkeeping, arrays of shape (R n, 4) with columns :class:`Contact`:

    - ``contact_begins``: number of contact begins since the world was built;
    - ``contact_active``: shapes currently touched (a car touching two wall segments counts 2);
    - ``contact_time``: seconds spent touching at least one shape of that kind.

    Trigger zones append events to race r's list (car indices within the race), cleared by
    the env every step: ``("cp_enter", car, checkpoint, time, v_along, v_forward, cos_angle,
    lead)`` and ``("cp_exit", car, checkpoint, time, side)``, where ``lead`` is how far the
    car's front is past the zone's entry face [m] and ``side`` is the signed distance of
    the car's centre from the checkpoint's line along its forward axis [m].
    ``infield_count`` and ``pit_count`` count overlapped zone pieces per car; ``times[r]``
    is race r's clock [s].

    A subclass gives each shape its ``ShapeFilter`` (:meth:`_static_filter`,
    :meth:`_car_filter`) and the event list of each race (:attr:`_race_events`).

    Args:
        tracks: each race's track.
        n_cars: cars per race.
        car: car parameters.
        dt: control step [s].
        substeps: physics substeps per control step.
        offsets: shape (R, 2): race r's shapes lie moved by ``offsets[r]`` [m] (zeros: in
            the track's own coordinates).
    """

    def __init__(
        self, tracks: list[Track], n_cars: int, car: CarParams | None, dt: float, substeps: int, offsets: np.ndarray
    ) -> None:
        self.n_races, self.n_cars = len(tracks), int(n_cars)
        n_all = self.n_races * self.n_cars
        self.tracks = list(tracks)
        self.car = car or CarParams()
        self.dt, self.substeps = float(dt), int(substeps)
        self.h = self.dt / self.substeps
        self._params = pack_params(self.car)
        self.offsets = np.asarray(offsets, dtype=np.float64).reshape(self.n_races, 2)
        self._offset_of_car = np.repeat(self.offsets, self.n_cars, axis=0)
        self._moved = bool(self.offsets.any())
        self.times = np.zeros(self.n_races)
        self.space = pymunk.Space()
        self.space.gravity = (0.0, 0.0)
        self.space.iterations = 10
        self.contact_begins = np.zeros((n_all, 4), dtype=np.int64)
        self.contact_active = np.zeros((n_all, 4), dtype=np.int64)
        self.contact_time = np.zeros((n_all, 4), dtype=np.float64)
        self.n_begins = 0  # total contact begins (cheap change test for the env)
        self.n_touching = 0  # sum of contact_active
        self.infield_count = np.zeros(n_all, dtype=np.int64)
        self.pit_count = np.zeros(n_all, dtype=np.int64)
        self._race_events: list[list[tuple[Any, ...]]] = [[] for _ in range(self.n_races)]
        self.active = np.ones(n_all, dtype=bool)
        self._car_index: dict[pymunk.Shape, int] = {}
        self._zone_index: dict[pymunk.Shape, int] = {}
        self._static: list[list[pymunk.Shape]] = [self._add_static(r, t) for r, t in enumerate(self.tracks)]
        self.bodies: list[pymunk.Body] = []
        self.shapes: list[pymunk.Poly] = []
        for g in range(n_all):
            body = pymunk.Body(self.car.mass, self.car.moment)
            body.position = (1e4 + 20.0 * g + self._offset_of_car[g, 0], 1e4)  # off the map until placed
            shape = pymunk.Poly.create_box(body, (self.car.length, self.car.width))
            shape.collision_type = CollisionType.CAR
            shape.filter = self._car_filter(g)
            shape.friction = self.car.friction
            shape.elasticity = self.car.elasticity
            self.space.add(body, shape)
            self.bodies.append(body)
            self.shapes.append(shape)
            self._car_index[shape] = g
        self._car_of_id = {b.id: g for g, b in enumerate(self.bodies)}
        capacity = n_all + 1  # the cars and the space's static body
        self._tyre_batch = BodyBatch(self.space, _TYRE_IN, _TYRE_OUT, capacity)
        self._state_batch = BodyBatch(self.space, _STATE, _F(0), capacity)
        self._ids_batch = BodyBatch(self.space, _IDS, _F(0), capacity)
        reader, writer = self._tyre_batch.reader, self._tyre_batch.writer
        self._calls = np.array(
            [_native.SPACE_STEP, _native.SPACE_EACH_BODY, _native.BATCH_GET, _native.BATCH_SET,
             _native.address(self.space._space), reader.address, writer.address, self._state_batch.reader.address],
            dtype=np.uint64,
        )  # fmt: skip
        self._car_of_row = np.zeros(0, dtype=np.int64)  # the car of each batch row (-1: the static body)
        self._rows_changed = True  # bodies were added or removed since _car_of_row was mapped
        self.n_parked = 0  # cars parked (out of the space)
        self._register_handlers()

    # ------------------------------------------------------------------ building
    def _static_filter(self, r: int, kind: CollisionType) -> pymunk.ShapeFilter:
        """The filter of race ``r``'s static shapes of collision type ``kind``."""
        raise NotImplementedError

    def _car_filter(self, g: int) -> pymunk.ShapeFilter:
        """The filter of car ``g``'s shape."""
        raise NotImplementedError

    def _add_static(self, r: int, track: Track) -> list[pymunk.Shape]:
        offset = (float(self.offsets[r, 0]), float(self.offsets[r, 1]))
        return add_track_shapes(
            self.space, track, self.car, lambda kind: self._static_filter(r, kind), self._zone_index, offset
        )

    def _register_handlers(self) -> None:
        on = self.space.on_collision
        for kind, column in _COLUMN_OF.items():
            on(CollisionType.CAR, kind, begin=self._contact_begin, separate=self._contact_end, data={"column": column})
        on(CollisionType.CAR, CollisionType.CHECKPOINT, begin=self._checkpoint_enter, separate=self._checkpoint_exit)
        on(CollisionType.CAR, CollisionType.INFIELD, begin=self._zone_enter, separate=self._zone_exit, data={"count": self.infield_count})  # noqa: E501  # fmt: skip
        on(CollisionType.CAR, CollisionType.PIT, begin=self._zone_enter, separate=self._zone_exit, data={"count": self.pit_count})  # noqa: E501  # fmt: skip

    # ------------------------------------------------------------------ handlers
    def _contact_begin(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: dict[str, Any]) -> None:
        column = data["column"]
        for shape in arbiter.shapes:
            g = self._car_index.get(shape)
            if g is not None:
                self.contact_begins[g, column] += 1
                self.contact_active[g, column] += 1
                self.n_begins += 1
                self.n_touching += 1

    def _contact_end(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: dict[str, Any]) -> None:
        column = data["column"]
        for shape in arbiter.shapes:
            g = self._car_index.get(shape)
            if g is not None and self.contact_active[g, column] > 0:
                self.contact_active[g, column] -= 1
                self.n_touching -= 1

    def _split(self, arbiter: pymunk.Arbiter) -> tuple[pymunk.Shape, pymunk.Shape]:
        """(car shape, other shape) of an arbiter, whatever its order."""
        a, b = arbiter.shapes
        return (a, b) if a in self._car_index else (b, a)

    def _checkpoint_enter(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        car_shape, zone = self._split(arbiter)
        g, k = self._car_index[car_shape], self._zone_index[zone]
        if not self.active[g]:
            return
        r = g // self.n_cars
        body = car_shape.body
        cp = self.tracks[r].checkpoints[k]
        vx, vy = body.velocity
        c, s = math.cos(body.angle), math.sin(body.angle)
        fx, fy = cp.forward
        v_along = vx * fx + vy * fy
        v_forward = vx * c + vy * s
        cos_angle = c * fx + s * fy
        px, py = body.position
        if self._moved:
            px, py = px - self.offsets[r, 0], py - self.offsets[r, 1]
        # How far the car's extreme point along the checkpoint's axis is past the entry face.
        extent = 0.5 * (self.car.length * abs(cos_angle) + self.car.width * abs(c * fy - s * fx))
        along = (px - cp.centre[0]) * fx + (py - cp.centre[1]) * fy
        lead = (along + extent) + cp.depth / 2 if v_along >= 0 else (cp.depth / 2 - (along - extent))
        t = float(self.times[r])
        self._race_events[r].append(("cp_enter", g - r * self.n_cars, k, t, v_along, v_forward, cos_angle, lead))

    def _checkpoint_exit(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        car_shape, zone = self._split(arbiter)
        g, k = self._car_index[car_shape], self._zone_index.get(zone)
        if k is None or not self.active[g] or car_shape.body is None:  # a replaced track, or the space is freed
            return
        r = g // self.n_cars
        cp = self.tracks[r].checkpoints[k]
        px, py = car_shape.body.position
        if self._moved:
            px, py = px - self.offsets[r, 0], py - self.offsets[r, 1]
        side = (px - cp.centre[0]) * cp.forward[0] + (py - cp.centre[1]) * cp.forward[1]
        self._race_events[r].append(("cp_exit", g - r * self.n_cars, k, float(self.times[r]), side))

    def _zone_enter(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: dict[str, Any]) -> None:
        data["count"][self._car_index[self._split(arbiter)[0]]] += 1

    def _zone_exit(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: dict[str, Any]) -> None:
        g = self._car_index[self._split(arbiter)[0]]
        data["count"][g] = max(0, data["count"][g] - 1)

    # ------------------------------------------------------------------ control
    def place(self, g: int, pose: np.ndarray) -> None:
        """Put car ``g`` at ``pose`` (x, y, heading in its race's track coordinates) at rest."""
        body = self.bodies[g]
        if self._moved:
            dx, dy = self._offset_of_car[g]
            body.position = (float(pose[0]) + dx, float(pose[1]) + dy)
        else:
            body.position = (float(pose[0]), float(pose[1]))
        body.angle = float(pose[2])
        body.velocity = (0.0, 0.0)
        body.angular_velocity = 0.0
        if self.active[g]:
            self.space.reindex_shapes_for_body(body)

    def park(self, g: int) -> None:
        """Disable car ``g``: it leaves the space (no contacts, invisible to rays)."""
        if self.active[g]:
            self.active[g] = False
            self.space.remove(self.bodies[g], self.shapes[g])
            self._rows_changed = True
            self.n_parked += 1
            self.n_touching -= int(self.contact_active[g].sum())
            self.contact_active[g] = 0
            self.infield_count[g] = 0
            self.pit_count[g] = 0

    def _map_rows(self) -> None:
        """:attr:`_car_of_row` from the ``Body.id`` of each batch row (rows come in the space's order)."""
        self._ids_batch.read()
        ids = self._ids_batch.ids()
        self._car_of_row = np.array([self._car_of_id.get(int(b), -1) for b in ids], dtype=np.int64)
        self._rows_changed = False

    def step(self, steer: np.ndarray, throttle: np.ndarray) -> None:
        """Hold ``steer`` and ``throttle`` (shape (R n,), in [-1, 1]) for one control step.

        Every substep reads the angle and velocities of all bodies in one
        :mod:`pymunk.batch` call (:class:`racing.batch.BodyBatch`), computes the tyre and
        drive forces of all cars in one numba call (:func:`tyre_rows`), writes the new
        velocities back in one call and steps the space: all of it in one compiled call
        for the whole control step (:func:`substeps`), no Python work per body or per
        substep. Parked cars are not in the space, so they are not moved.
        """
        steer = np.ascontiguousarray(steer, dtype=np.float64)
        throttle = np.ascontiguousarray(throttle, dtype=np.float64)
        space = self.space
        if self._rows_changed:
            self._map_rows()
        if space._bodies_to_check or space._add_later or space._remove_later or space._post_step_callbacks:
            self._step_python(steer, throttle)  # pymunk has work queued around a step (a body was just added)
            return
        reader, writer = self._tyre_batch.reader, self._tyre_batch.writer
        space._locked = True  # as Space.step: callbacks that add or remove are deferred
        try:
            substeps(
                self._calls, reader.float_view, reader.float_count, writer.float_view, writer.float_count,
                self._car_of_row, steer, throttle, self._params, self.h, self.substeps, self.times,
                self.contact_active, self.contact_time,
            )  # fmt: skip
            space._removed_shapes.clear()
        finally:
            space._locked = False

    def _step_python(self, steer: np.ndarray, throttle: np.ndarray) -> None:
        """:meth:`step` through pymunk's Python API: the same native calls in the same order, and ``Space.step``."""
        h, tyres = self.h, self._tyre_batch
        for _ in range(self.substeps):
            tyre_rows(tyres.read(), self._car_of_row, steer, throttle, self._params, h, tyres.out)
            tyres.write()
            self.space.step(h)
            self.times += h
            if self.n_touching:
                _add_contact_time(self.contact_active, self.contact_time, h)

    def state(self) -> np.ndarray:
        """Shape (R n, 6): x, y, heading [m, m, rad], vx, vy [m/s], yaw rate [rad/s], in each race's track coordinates.

        The cars in the space are read in one :mod:`pymunk.batch` call, made from compiled
        code (:func:`read_state`); a parked car (out of the space) is read from its body.
        """
        if self._rows_changed:
            self._map_rows()
        out = np.empty((len(self.bodies), 6))
        reader = self._state_batch.reader
        read_state(self._calls, reader.float_view, reader.float_count, self._car_of_row, out)
        if self.n_parked:
            for g in np.nonzero(~self.active)[0]:
                b = self.bodies[g]
                out[g] = (*b.position, b.angle, *b.velocity, b.angular_velocity)
        if self._moved:
            out[:, :2] -= self._offset_of_car
        return out


class World(RaceSpace):
    """One race's pymunk space: the track's static shapes and ``n_cars`` car bodies.

    The bookkeeping of :class:`RaceSpace` for one race: :attr:`contact_begins`,
    :attr:`contact_active`, :attr:`contact_time` (shape (N, 4), columns
    :class:`Contact`), :attr:`infield_count`, :attr:`pit_count`, and :attr:`events`, the
    race's trigger-zone events (cleared by the env every step). Each shape's
    ``ShapeFilter`` category is its collision type's (:data:`CATEGORIES`), so that
    pymunk queries can mask by kind (:func:`racing.sensors.pymunk_lidar`).

    Args:
        track: the track.
        n_cars: number of cars.
        car: car parameters.
        dt: control step [s].
        substeps: physics substeps per control step.
    """

    def __init__(
        self, track: Track, n_cars: int, car: CarParams | None = None, dt: float = 0.05, substeps: int = 3
    ) -> None:
        self.track = track
        super().__init__([track], n_cars, car, dt, substeps, np.zeros((1, 2)))
        self.events = self._race_events[0]

    def _static_filter(self, r: int, kind: CollisionType) -> pymunk.ShapeFilter:
        return _filter(kind)

    def _car_filter(self, g: int) -> pymunk.ShapeFilter:
        return _filter(CollisionType.CAR, group=g + 1)

    @property
    def time(self) -> float:
        """The race's clock [s]: substeps stepped since the world was built, times the substep."""
        return float(self.times[0])
