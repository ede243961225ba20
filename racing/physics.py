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
:mod:`racing.batch` (pymunk.batch): a substep does no Python work per body. pymunk
integrates the bodies and resolves contacts.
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
from pymunk._chipmunk_cffi import lib as _lib
from pymunk.autogeometry import convex_decomposition

from racing.batch import BodyBatch
from racing.track import Track, Wall

GRAVITY = 9.81  # [m/s^2]

_F = batch.BodyFields
_TYRE_IN = _F.BODY_ID | _F.ANGLE | _F.VELOCITY | _F.ANGULAR_VELOCITY
"""What a substep reads of every body: float rows ``angle, vx, vy, yaw rate`` (:func:`tyre_rows`)."""
_TYRE_OUT = _F.VELOCITY | _F.ANGULAR_VELOCITY
"""What a substep writes back: float rows ``vx, vy, yaw rate``."""
_STATE = _F.BODY_ID | _F.ANGLE | _F.POSITION | _F.VELOCITY | _F.ANGULAR_VELOCITY
"""What :meth:`World.state` reads: float rows ``angle, x, y, vx, vy, yaw rate``."""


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


class World:
    """One race's pymunk space: the track's static shapes and ``n_cars`` car bodies.

    Contact bookkeeping (arrays of shape (N, 4), columns :class:`Contact`):

    - ``contact_begins``: number of contact begins since the world was built;
    - ``contact_active``: shapes currently touched (a car touching two wall
      segments counts 2);
    - ``contact_time``: seconds spent touching at least one shape of that kind.

    Trigger zones append events to :attr:`events` (cleared by the env every step):
    ``("cp_enter", car, checkpoint, time, v_along, v_forward, cos_angle, lead)`` and
    ``("cp_exit", car, checkpoint, time, side)`` where ``lead`` is how far the car's
    front is past the zone's entry face [m] and ``side`` is the signed distance of the
    car's centre from the checkpoint's line along its forward axis [m].
    :attr:`infield_count` and :attr:`pit_count` count overlapped zone pieces per car.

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
        self.n_cars = n_cars
        self.car = car or CarParams()
        self.dt = float(dt)
        self.substeps = int(substeps)
        self.h = self.dt / self.substeps
        self._params = pack_params(self.car)
        self.time = 0.0
        self.space = pymunk.Space()
        self.space.gravity = (0.0, 0.0)
        self.space.iterations = 10
        self.contact_begins = np.zeros((n_cars, 4), dtype=np.int64)
        self.contact_active = np.zeros((n_cars, 4), dtype=np.int64)
        self.contact_time = np.zeros((n_cars, 4), dtype=np.float64)
        self.n_begins = 0  # total contact begins (cheap change test for the env)
        self.n_touching = 0  # sum of contact_active
        self.infield_count = np.zeros(n_cars, dtype=np.int64)
        self.pit_count = np.zeros(n_cars, dtype=np.int64)
        self.events: list[tuple[Any, ...]] = []
        self.active = np.ones(n_cars, dtype=bool)
        self._car_index: dict[pymunk.Shape, int] = {}
        self._zone_index: dict[pymunk.Shape, int] = {}
        self._build_static()
        self.bodies: list[pymunk.Body] = []
        self.shapes: list[pymunk.Poly] = []
        for i in range(n_cars):
            body = pymunk.Body(self.car.mass, self.car.moment)
            body.position = (1e4 + 20.0 * i, 1e4)  # off the map until placed
            shape = pymunk.Poly.create_box(body, (self.car.length, self.car.width))
            shape.collision_type = CollisionType.CAR
            shape.filter = _filter(CollisionType.CAR, group=i + 1)
            shape.friction = self.car.friction
            shape.elasticity = self.car.elasticity
            self.space.add(body, shape)
            self.bodies.append(body)
            self.shapes.append(shape)
            self._car_index[shape] = i
        self._car_of_id = {b.id: i for i, b in enumerate(self.bodies)}
        capacity = n_cars + 1  # the cars and the space's static body
        self._tyre_batch = BodyBatch(self.space, _TYRE_IN, _TYRE_OUT, capacity)
        self._state_batch = BodyBatch(self.space, _STATE, _F(0), capacity)
        self._car_of_row = np.zeros(0, dtype=np.int64)  # the car of each batch row (-1: the static body)
        self._rows_changed = True  # bodies were added or removed since _car_of_row was mapped
        self.n_parked = 0  # cars parked (out of the space)
        self._register_handlers()

    # ------------------------------------------------------------------ building
    def _build_static(self) -> None:
        add_track_shapes(self.space, self.track, self.car, _filter, self._zone_index)

    def _register_handlers(self) -> None:
        on = self.space.on_collision
        for kind, column in _COLUMN_OF.items():
            on(CollisionType.CAR, kind, begin=self._contact_begin, separate=self._contact_end, data={"column": column})
        on(CollisionType.CAR, CollisionType.CHECKPOINT, begin=self._checkpoint_enter, separate=self._checkpoint_exit)
        on(
            CollisionType.CAR,
            CollisionType.INFIELD,
            begin=self._zone_enter,
            separate=self._zone_exit,
            data={"count": self.infield_count},
        )
        on(
            CollisionType.CAR,
            CollisionType.PIT,
            begin=self._zone_enter,
            separate=self._zone_exit,
            data={"count": self.pit_count},
        )

    # ------------------------------------------------------------------ handlers
    def _contact_begin(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: dict[str, Any]) -> None:
        column = data["column"]
        for shape in arbiter.shapes:
            i = self._car_index.get(shape)
            if i is not None:
                self.contact_begins[i, column] += 1
                self.contact_active[i, column] += 1
                self.n_begins += 1
                self.n_touching += 1

    def _contact_end(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: dict[str, Any]) -> None:
        column = data["column"]
        for shape in arbiter.shapes:
            i = self._car_index.get(shape)
            if i is not None and self.contact_active[i, column] > 0:
                self.contact_active[i, column] -= 1
                self.n_touching -= 1

    def _split(self, arbiter: pymunk.Arbiter) -> tuple[pymunk.Shape, pymunk.Shape]:
        """(car shape, other shape) of an arbiter, whatever its order."""
        a, b = arbiter.shapes
        return (a, b) if a in self._car_index else (b, a)

    def _checkpoint_enter(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        car_shape, zone = self._split(arbiter)
        i, k = self._car_index[car_shape], self._zone_index[zone]
        if not self.active[i]:
            return
        body = car_shape.body
        cp = self.track.checkpoints[k]
        vx, vy = body.velocity
        c, s = math.cos(body.angle), math.sin(body.angle)
        fx, fy = cp.forward
        v_along = vx * fx + vy * fy
        v_forward = vx * c + vy * s
        cos_angle = c * fx + s * fy
        px, py = body.position
        # How far the car's extreme point along the checkpoint's axis is past the entry face.
        extent = 0.5 * (self.car.length * abs(cos_angle) + self.car.width * abs(c * fy - s * fx))
        along = (px - cp.centre[0]) * fx + (py - cp.centre[1]) * fy
        lead = (along + extent) + cp.depth / 2 if v_along >= 0 else (cp.depth / 2 - (along - extent))
        self.events.append(("cp_enter", i, k, self.time, v_along, v_forward, cos_angle, lead))

    def _checkpoint_exit(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        car_shape, zone = self._split(arbiter)
        i, k = self._car_index[car_shape], self._zone_index[zone]
        if not self.active[i]:
            return
        cp = self.track.checkpoints[k]
        if car_shape.body is None:  # the space is being freed
            return
        px, py = car_shape.body.position
        side = (px - cp.centre[0]) * cp.forward[0] + (py - cp.centre[1]) * cp.forward[1]
        self.events.append(("cp_exit", i, k, self.time, side))

    def _zone_enter(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: dict[str, Any]) -> None:
        data["count"][self._car_index[self._split(arbiter)[0]]] += 1

    def _zone_exit(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: dict[str, Any]) -> None:
        i = self._car_index[self._split(arbiter)[0]]
        data["count"][i] = max(0, data["count"][i] - 1)

    # ------------------------------------------------------------------ control
    def place(self, i: int, pose: np.ndarray) -> None:
        """Put car ``i`` at ``pose`` (x, y, heading) at rest."""
        body = self.bodies[i]
        body.position = (float(pose[0]), float(pose[1]))
        body.angle = float(pose[2])
        body.velocity = (0.0, 0.0)
        body.angular_velocity = 0.0
        self.space.reindex_shapes_for_body(body)

    def park(self, i: int) -> None:
        """Disable car ``i``: it leaves the space (no contacts, invisible to rays)."""
        if self.active[i]:
            self.active[i] = False
            self.space.remove(self.bodies[i], self.shapes[i])
            self._rows_changed = True
            self.n_parked += 1
            self.n_touching -= int(self.contact_active[i].sum())
            self.contact_active[i] = 0
            self.infield_count[i] = 0
            self.pit_count[i] = 0

    def _map_rows(self, ids: np.ndarray) -> None:
        """:attr:`_car_of_row` from the ``Body.id`` of each batch row (rows come in the space's order)."""
        self._car_of_row = np.array([self._car_of_id.get(int(b), -1) for b in ids], dtype=np.int64)
        self._rows_changed = False

    def _step_space(self, h: float) -> None:
        """``space.step(h)``; straight to chipmunk when pymunk has nothing queued to do around the step."""
        space = self.space
        if space._bodies_to_check or space._add_later or space._remove_later or space._post_step_callbacks:
            space.step(h)
            return
        space._locked = True
        try:
            _lib.cpSpaceStep(space._space, h)
            space._removed_shapes.clear()
        finally:
            space._locked = False

    def step(self, steer: np.ndarray, throttle: np.ndarray) -> None:
        """Hold ``steer`` and ``throttle`` (shape (N,), in [-1, 1]) for one control step.

        Every substep reads the angle and velocities of all bodies in one
        :mod:`pymunk.batch` call (:class:`racing.batch.BodyBatch`), computes the tyre and
        drive forces of all cars in one numba call (:func:`tyre_rows`) and writes the
        new velocities back in one call: no Python work per body (pymunk's property
        setters cost more than the physics itself, profiled). Parked cars are not in
        the space, so they are not moved.
        """
        h, params, tyres = self.h, self._params, self._tyre_batch
        steer = np.ascontiguousarray(steer, dtype=np.float64)
        throttle = np.ascontiguousarray(throttle, dtype=np.float64)
        for _ in range(self.substeps):
            rows = tyres.read()
            if self._rows_changed:
                self._map_rows(tyres.ids())
            tyre_rows(rows, self._car_of_row, steer, throttle, params, h, tyres.out)
            tyres.write()
            self._step_space(h)
            self.time += h
            if self.n_touching:
                _add_contact_time(self.contact_active, self.contact_time, h)

    def state(self) -> np.ndarray:
        """Shape (N, 6): x, y, heading [m, m, rad], vx, vy [m/s], yaw rate [rad/s] (world frame).

        The cars in the space are read in one :mod:`pymunk.batch` call; a parked car
        (out of the space) is read from its body.
        """
        rows = self._state_batch.read()
        if self._rows_changed:
            self._map_rows(self._state_batch.ids())
        out = np.empty((self.n_cars, 6))
        _state_of_rows(rows, self._car_of_row, out)
        if self.n_parked:
            for i in np.nonzero(~self.active)[0]:
                b = self.bodies[i]
                out[i] = (*b.position, b.angle, *b.velocity, b.angular_velocity)
        return out
