"""Several races' worlds in one pymunk space: the physics of :mod:`racing.shared_space`.

:class:`SharedWorld` is the :class:`racing.physics.RaceSpace` of ``R`` races of ``n`` cars
(:class:`racing.physics.World` is that of one race; the two share their handlers, stepping
and state reads): every race has its own copy of its track's static shapes, all ``R n``
cars are one :class:`racing.batch.BodyBatch`, and a control step is one compiled call
(:func:`racing.physics.substeps`: per substep one batched read, the tyre kernel, one
write and one ``cpSpaceStep``) whatever ``R``. :class:`RaceWorld` is one race's slice of
it, shaped like a ``World``.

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

from typing import Any

import numpy as np
import pymunk

from benchmarks.errors import ConfigError
from racing.physics import CarParams, CollisionType, RaceSpace
from racing.track import Track

MAX_RACES = 32
"""Most races one shared space isolates (one ``ShapeFilter`` category bit per race)."""


class SharedWorld(RaceSpace):
    """The worlds of ``len(tracks)`` races of ``n_cars`` cars each in one pymunk space.

    The bookkeeping of :class:`racing.physics.RaceSpace` over all ``R n`` cars (car
    ``g = r n + i`` is car i of race r): ``contact_begins``, ``contact_active`` and
    ``contact_time`` of shape (R n, 4), ``infield_count``, ``pit_count`` and ``active`` of
    shape (R n,); ``events[r]`` is race r's event list (car indices within the race) and
    ``times[r]`` its clock [s].

    Args:
        tracks, n_cars, car, dt, substeps: as :class:`racing.physics.RaceSpace` (``n_cars`` per race).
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
        offsets = np.array([(r * float(spacing), 0.0) for r in range(len(tracks))])
        super().__init__(list(tracks), n_cars, car, dt, substeps, offsets)
        self.events = self._race_events

    def _static_filter(self, r: int, kind: CollisionType) -> pymunk.ShapeFilter:
        return pymunk.ShapeFilter(categories=1 << r, mask=1 << r)

    def _car_filter(self, g: int) -> pymunk.ShapeFilter:
        r = g // self.n_cars
        return pymunk.ShapeFilter(group=g + 1, categories=1 << r, mask=1 << r)

    def set_track(self, r: int, track: Track) -> None:
        """Race ``r`` drives ``track`` from now on: its static shapes are replaced (its cars must be out of the space)."""
        if self.active[r * self.n_cars : (r + 1) * self.n_cars].any():
            raise RuntimeError(f"race {r}'s cars are in the space; reset_race({r}) first")
        for shape in self._static[r]:
            self._zone_index.pop(shape, None)
        self.space.remove(*self._static[r])
        self.tracks[r] = track
        self._static[r] = self._add_static(r, track)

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
