"""Several races' worlds in one pymunk space: the physics of :mod:`racing.shared_space`.

:class:`SharedWorld` is :class:`racing.physics.World` for ``R`` races of ``n`` cars at
once: every race has its own copy of its track's static shapes, all ``R n`` cars are one
:class:`racing.batch.BodyBatch`, and a substep is one batched read, one numba tyre call
(:func:`racing.physics.tyre_rows`), one write and one ``cpSpaceStep`` whatever ``R``.
:class:`RaceWorld` is one race's slice of it, shaped like a ``World``.

Isolation. Car ``r n + i`` (car i of race r) and every static shape of race r carry the
``ShapeFilter`` category bit ``r`` and mask only that bit, so Chipmunk rejects every pair
of shapes of two races before the narrow phase (at most :data:`MAX_RACES` races: the
bitmask is 32 bits). The races can therefore lie on top of each other, each in its own
track's coordinates, which keeps every position the same floats as in a race alone.
``spacing > 0`` additionally moves race r by ``(r x spacing, 0)`` m, so that the
broadphase never even pairs their shapes; positions are translated back wherever world
coordinates leave the world (:meth:`SharedWorld.state`, the checkpoint events), but the
physics then rounds differently far from the origin.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pymunk
from pymunk._chipmunk_cffi import lib as _lib
from pymunk.batch import BodyFields

from benchmarks.errors import ConfigError
from racing.batch import BodyBatch
from racing.physics import (
    _COLUMN_OF,
    _STATE,
    _TYRE_IN,
    _TYRE_OUT,
    CarParams,
    CollisionType,
    _add_contact_time,
    _state_of_rows,
    add_track_shapes,
    pack_params,
    tyre_rows,
)
from racing.track import Track

MAX_RACES = 32
"""Most races one shared space isolates (one ``ShapeFilter`` category bit per race)."""


class SharedWorld:
    """The worlds of ``len(tracks)`` races of ``n_cars`` cars each in one pymunk space.

    The same bookkeeping as :class:`racing.physics.World`, over all ``R n`` cars (car
    ``g = r n + i`` is car i of race r): ``contact_begins``, ``contact_active`` and
    ``contact_time`` of shape (R n, 4), ``infield_count``, ``pit_count`` and ``active`` of
    shape (R n,); ``events[r]`` is race r's event list (car indices within the race) and
    ``times[r]`` its clock [s].

    Args:
        tracks: each race's track.
        n_cars: cars per race.
        car: car parameters.
        dt: control step [s].
        substeps: physics substeps per control step.
        spacing: race r lies at ``(r x spacing, 0)`` m (0: every race in its own track's coordinates).
    """

    def __init__(
        self,
        tracks: list[Track],
        n_cars: int,
        car: CarParams | None = None,
        dt: float = 0.05,
        substeps: int = 3,
        spacing: float = 0.0,
    ) -> None:
        if not 1 <= len(tracks) <= MAX_RACES:
            raise ConfigError(
                f"a shared space holds 1 to {MAX_RACES} races, got {len(tracks)}; pass shared_space=False for more"
            )
        self.n_races, self.n_cars = len(tracks), int(n_cars)
        n_all = self.n_races * self.n_cars
        self.tracks = list(tracks)
        self.car = car or CarParams()
        self.dt, self.substeps = float(dt), int(substeps)
        self.h = self.dt / self.substeps
        self._params = pack_params(self.car)
        self.offsets = np.array([(r * float(spacing), 0.0) for r in range(self.n_races)])
        self._offset_of_car = np.repeat(self.offsets, self.n_cars, axis=0)
        self._moved = bool(spacing)
        self.times = np.zeros(self.n_races)
        self.space = pymunk.Space()
        self.space.gravity = (0.0, 0.0)
        self.space.iterations = 10
        self.contact_begins = np.zeros((n_all, 4), dtype=np.int64)
        self.contact_active = np.zeros((n_all, 4), dtype=np.int64)
        self.contact_time = np.zeros((n_all, 4), dtype=np.float64)
        self.n_begins = 0
        self.n_touching = 0
        self.infield_count = np.zeros(n_all, dtype=np.int64)
        self.pit_count = np.zeros(n_all, dtype=np.int64)
        self.events: list[list[tuple[Any, ...]]] = [[] for _ in range(self.n_races)]
        self.active = np.ones(n_all, dtype=bool)
        self._car_index: dict[pymunk.Shape, int] = {}
        self._zone_index: dict[pymunk.Shape, int] = {}
        self._static: list[list[pymunk.Shape]] = [self._add_static(r, t) for r, t in enumerate(self.tracks)]
        self.bodies: list[pymunk.Body] = []
        self.shapes: list[pymunk.Poly] = []
        for g in range(n_all):
            r = g // self.n_cars
            body = pymunk.Body(self.car.mass, self.car.moment)
            body.position = (1e4 + 20.0 * g + self.offsets[r, 0], 1e4)  # off the map until placed
            shape = pymunk.Poly.create_box(body, (self.car.length, self.car.width))
            shape.collision_type = CollisionType.CAR
            shape.filter = pymunk.ShapeFilter(group=g + 1, categories=1 << r, mask=1 << r)
            shape.friction = self.car.friction
            shape.elasticity = self.car.elasticity
            self.space.add(body, shape)
            self.bodies.append(body)
            self.shapes.append(shape)
            self._car_index[shape] = g
        self._car_of_id = {b.id: g for g, b in enumerate(self.bodies)}
        self._tyre_batch = BodyBatch(self.space, _TYRE_IN, _TYRE_OUT, n_all + 1)
        self._state_batch = BodyBatch(self.space, _STATE, BodyFields(0), n_all + 1)
        self._car_of_row = np.zeros(0, dtype=np.int64)
        self._rows_changed = True
        self.n_parked = 0
        self._register_handlers()

    # ------------------------------------------------------------------ building
    def _add_static(self, r: int, track: Track) -> list[pymunk.Shape]:
        race_filter = pymunk.ShapeFilter(categories=1 << r, mask=1 << r)
        offset = (float(self.offsets[r, 0]), float(self.offsets[r, 1]))
        return add_track_shapes(self.space, track, self.car, lambda kind: race_filter, self._zone_index, offset)

    def set_track(self, r: int, track: Track) -> None:
        """Race ``r`` drives ``track`` from now on: its static shapes are replaced (its cars must be out of the space)."""
        if self.active[r * self.n_cars : (r + 1) * self.n_cars].any():
            raise RuntimeError(f"race {r}'s cars are in the space; reset_race({r}) first")
        for shape in self._static[r]:
            self._zone_index.pop(shape, None)
        self.space.remove(*self._static[r])
        self.tracks[r] = track
        self._static[r] = self._add_static(r, track)

    def _register_handlers(self) -> None:
        on = self.space.on_collision
        for kind, column in _COLUMN_OF.items():
            on(CollisionType.CAR, kind, begin=self._contact_begin, separate=self._contact_end, data={"column": column})
        on(CollisionType.CAR, CollisionType.CHECKPOINT, begin=self._checkpoint_enter, separate=self._checkpoint_exit)
        on(CollisionType.CAR, CollisionType.INFIELD, begin=self._zone_enter, separate=self._zone_exit, data={"count": self.infield_count})  # noqa: E501  # fmt: skip
        on(CollisionType.CAR, CollisionType.PIT, begin=self._zone_enter, separate=self._zone_exit, data={"count": self.pit_count})  # noqa: E501  # fmt: skip

    # ------------------------------------------------------------------ handlers (those of racing.physics.World)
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
        extent = 0.5 * (self.car.length * abs(cos_angle) + self.car.width * abs(c * fy - s * fx))
        along = (px - cp.centre[0]) * fx + (py - cp.centre[1]) * fy
        lead = (along + extent) + cp.depth / 2 if v_along >= 0 else (cp.depth / 2 - (along - extent))
        t = float(self.times[r])
        self.events[r].append(("cp_enter", g - r * self.n_cars, k, t, v_along, v_forward, cos_angle, lead))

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
        self.events[r].append(("cp_exit", g - r * self.n_cars, k, float(self.times[r]), side))

    def _zone_enter(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: dict[str, Any]) -> None:
        data["count"][self._car_index[self._split(arbiter)[0]]] += 1

    def _zone_exit(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: dict[str, Any]) -> None:
        g = self._car_index[self._split(arbiter)[0]]
        data["count"][g] = max(0, data["count"][g] - 1)

    # ------------------------------------------------------------------ control
    def place(self, g: int, pose: np.ndarray) -> None:
        """Put car ``g`` at ``pose`` (x, y, heading in its race's track coordinates) at rest."""
        body = self.bodies[g]
        dx, dy = self._offset_of_car[g]
        body.position = (float(pose[0]) + dx, float(pose[1]) + dy) if self._moved else (float(pose[0]), float(pose[1]))
        body.angle = float(pose[2])
        body.velocity = (0.0, 0.0)
        body.angular_velocity = 0.0
        if self.active[g]:
            self.space.reindex_shapes_for_body(body)

    def park(self, g: int) -> None:
        """Take car ``g`` out of the space (as :meth:`racing.physics.World.park`)."""
        if self.active[g]:
            self.active[g] = False
            self.space.remove(self.bodies[g], self.shapes[g])
            self._rows_changed = True
            self.n_parked += 1
            self.n_touching -= int(self.contact_active[g].sum())
            self.contact_active[g] = 0
            self.infield_count[g] = 0
            self.pit_count[g] = 0

    def reset_race(self, r: int, track: Track | None = None) -> None:
        """A fresh world for race ``r``: its cars out of the space, its counters and clock at 0, optionally a new track.

        The cars come back with :meth:`enter`.
        """
        cars = range(r * self.n_cars, (r + 1) * self.n_cars)
        for g in cars:
            self.park(g)
        sl = slice(cars.start, cars.stop)
        for array in (self.contact_begins, self.contact_active, self.contact_time, self.infield_count, self.pit_count):
            array[sl] = 0
        self.n_touching = int(self.contact_active.sum())
        self.events[r].clear()
        self.times[r] = 0.0
        if track is not None and track is not self.tracks[r]:
            self.set_track(r, track)

    def enter(self, g: int, pose: np.ndarray) -> None:
        """Car ``g``, out of the space, comes back at ``pose`` at rest."""
        if self.active[g]:
            raise RuntimeError(f"car {g} is in the space")
        self.place(g, pose)
        self.space.add(self.bodies[g], self.shapes[g])
        self.active[g] = True
        self.n_parked -= 1
        self._rows_changed = True

    def _map_rows(self, ids: np.ndarray) -> None:
        self._car_of_row = np.array([self._car_of_id.get(int(b), -1) for b in ids], dtype=np.int64)
        self._rows_changed = False

    def _step_space(self, h: float) -> None:
        """``space.step(h)``, straight to chipmunk when nothing is queued (as :meth:`racing.physics.World._step_space`)."""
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
        """Hold ``steer`` and ``throttle`` (shape (R n,)) for one control step of every race (as :meth:`racing.physics.World.step`)."""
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
            self.times += h
            if self.n_touching:
                _add_contact_time(self.contact_active, self.contact_time, h)

    def state(self) -> np.ndarray:
        """Shape (R n, 6), as :meth:`racing.physics.World.state`, each race in its own track's coordinates."""
        rows = self._state_batch.read()
        if self._rows_changed:
            self._map_rows(self._state_batch.ids())
        out = np.empty((len(self.bodies), 6))
        _state_of_rows(rows, self._car_of_row, out)
        if self.n_parked:
            for g in np.nonzero(~self.active)[0]:
                b = self.bodies[g]
                out[g] = (*b.position, b.angle, *b.velocity, b.angular_velocity)
        if self._moved:
            out[:, :2] -= self._offset_of_car
        return out


class RaceWorld:
    """Race ``r``'s slice of a :class:`SharedWorld`, shaped like a :class:`racing.physics.World` (car indices within the race).

    Its arrays are views of the shared world's: ``contact_begins``, ``contact_active``,
    ``contact_time``, ``infield_count``, ``pit_count``, ``active``.
    """

    def __init__(self, shared: SharedWorld, r: int) -> None:
        n = shared.n_cars
        self.shared, self.race, self.n_cars, self.base = shared, r, n, r * n
        sl = slice(r * n, (r + 1) * n)
        self.contact_begins, self.contact_active = shared.contact_begins[sl], shared.contact_active[sl]
        self.contact_time, self.active = shared.contact_time[sl], shared.active[sl]
        self.infield_count, self.pit_count = shared.infield_count[sl], shared.pit_count[sl]
        self.bodies, self.shapes = shared.bodies[sl], shared.shapes[sl]
        self.space, self.car, self.dt, self.substeps, self.h = (
            shared.space,
            shared.car,
            shared.dt,
            shared.substeps,
            shared.h,
        )

    @property
    def track(self) -> Track:
        """The race's track."""
        return self.shared.tracks[self.race]

    @property
    def time(self) -> float:
        """The race's clock [s]."""
        return float(self.shared.times[self.race])

    @property
    def events(self) -> list[tuple[Any, ...]]:
        """The race's events of this step (see :class:`racing.physics.World`)."""
        return self.shared.events[self.race]

    def place(self, i: int, pose: np.ndarray) -> None:
        """Put car ``i`` of the race at ``pose`` at rest."""
        self.shared.place(self.base + i, pose)

    def park(self, i: int) -> None:
        """Take car ``i`` of the race out of the space."""
        self.shared.park(self.base + i)

    def state(self) -> np.ndarray:
        """Shape (n, 6): the race's cars (see :meth:`SharedWorld.state`)."""
        return self.shared.state()[self.base : self.base + self.n_cars]
