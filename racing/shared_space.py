"""Several races in one pymunk space, stepped together: the engine of ``racing.vec_env(shared_space=True)``.

:class:`racing.env.RacingEnv` gives each race its own :class:`racing.physics.World` and
does its bookkeeping in Python once per race and step. Here ``R`` races of ``n`` cars
share one ``pymunk.Space`` (:class:`SharedWorld`): every race has its own copy of its
track's static shapes, all ``R n`` cars are one :class:`racing.batch.BodyBatch`, and one
substep is one batched read, one numba tyre call, one write and one ``cpSpaceStep``
whatever ``R``. After the physics, the lidar (:func:`racing.sensors.lidar_races`), the
projection onto the centreline, the timers (:func:`racing.race.timers`), the race order
(:func:`racing.race.race_orders`), the contact terms and the observation values are
computed for all cars of all races in one call each (:class:`SharedRaces`). Only events
(checkpoint crossings, pit resets, finishes) and the per-car ``info`` dicts remain
Python work, as in a single race.

Isolation. Car ``r n + i`` (car i of race r) and every static shape of race r carry the
``ShapeFilter`` category bit ``r`` and mask only that bit, so Chipmunk rejects every pair
of shapes of two races before the narrow phase (at most 32 races: the bitmask is 32 bits).
The races can therefore lie on top of each other in their own track coordinates, which
keeps every position, and so every observation, the same floats as in a race alone.
``spacing > 0`` additionally moves race r by ``(r x spacing, 0)`` m (so that the
broadphase never even pairs their shapes); positions are then translated back wherever
world coordinates leave the world (:meth:`SharedWorld.state`, the checkpoint events), but
the physics rounds differently far from the origin.

Each race is a :class:`SharedRace` (``venv.races[r]``): its config, track, start, clock,
:class:`racing.race.RaceState` (whose arrays are views of the batch's) and a
:class:`RaceWorld`, the race's slice of the shared world, shaped like a
:class:`racing.physics.World`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pymunk
from gymnasium.utils import seeding
from pymunk._chipmunk_cffi import lib as _lib
from pymunk.batch import BodyFields

from benchmarks.errors import ConfigError
from racing.batch import BodyBatch
from racing.config import RaceConfig, checked_track
from racing.metrics import car_infos, step_infos
from racing.observation import N_RAYS, Observer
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
from racing.race import RaceState, draw_start, race_orders, timers
from racing.rewards import REWARD_TERMS, ContactScorer, RewardConfig, progress_term, term_dicts, term_table
from racing.sensors import lidar_races
from racing.track import Track

MAX_RACES = 32
"""Most races one shared space isolates (one ``ShapeFilter`` category bit per race)."""

_RACE_ARRAYS: dict[str, tuple[Any, ...]] = {
    "laps": (np.int64,),
    "passed": (np.int64,),
    "started": (bool,),
    "lap_start": (np.float64,),
    "finished": (bool,),
    "race_time": (np.float64,),
    "finish_rank": (np.int64,),
    "resets": (np.int64,),
    "overtakes": (np.int64,),
    "infield_time": (np.float64,),
    "returns": (np.float64,),
    "spin": (np.float64,),
    "stuck": (np.float64,),
    "in_infield": (bool,),
    "dist": (np.float64,),
    "ranks": (np.int64,),
}
"""The per-car arrays of :class:`racing.race.RaceState` that the batch holds for all cars (``ahead`` is per race)."""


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


def _race_attribute(name: str, doc: str) -> property:
    return property(lambda self: getattr(self.race_state, name), doc=doc)


class SharedRace:
    """One race of a :class:`SharedRaces` batch: what ``venv.races[r]`` is (the attributes of a :class:`racing.env.RacingEnv`)."""

    laps = _race_attribute("laps", "Laps completed, per car.")
    passed = _race_attribute("passed", "Checkpoints passed in order this lap, per car.")
    started = _race_attribute("started", "Whether each car's race has started.")
    lap_times = _race_attribute("lap_times", "Each car's completed lap times [s].")
    finished = _race_attribute("finished", "Whether each car completed its laps.")
    race_time = _race_attribute("race_time", "When each car finished [s] (NaN until then).")
    finish_rank = _race_attribute("finish_rank", "Each car's finishing position (0 until finished).")
    resets = _race_attribute("resets", "Pit resets, per car.")
    overtakes = _race_attribute("overtakes", "Overtakes, per car.")
    returns = _race_attribute("returns", "Undiscounted return so far, per car.")

    def __init__(self, batch: SharedRaces, r: int, template: Any) -> None:
        self.batch, self.index = batch, r
        self.config: RaceConfig = template.config
        self.render_mode = None
        self.car, self.reward_config, self.dt = template.car, template.reward_config, template.dt
        self.possible_agents = list(template.possible_agents)
        self.agents: list[str] = []
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        self.np_random, self.np_random_seed = seeding.np_random(None)
        self.world = RaceWorld(batch.world, r)
        self.race_state: RaceState | None = None
        self.procedural = hasattr(template, "track_seeds")
        if self.procedural:
            self.track_seeds, self.track_params = template.track_seeds, template.track_params
            self.fixed_track_seed, self.track_seed = template.fixed_track_seed, template.track_seed
        self._spaces = (template.observation_space("car_0"), template.action_space("car_0"))
        self.track: Track = template.track
        self.observer: Observer = Observer(self.track, self.config, self.car)

    @property
    def steps(self) -> int:
        """Control steps since the race's reset."""
        return int(self.batch.steps[self.index])

    @property
    def race_distance(self) -> np.ndarray:
        """Per car, metres of centreline covered since its race start (as :attr:`racing.env.RacingEnv.race_distance`)."""
        return np.array(self.race_state.dist, dtype=float)

    @property
    def racing(self) -> np.ndarray:
        """Per car, whether it is on track, past the start line and not finished."""
        race = self.race_state
        return np.asarray(self.world.active, dtype=bool) & ~race.finished & race.started

    def observation_space(self, agent: str) -> Any:
        """The observation space: the template race's object, the same on every call (as :class:`racing.env.RacingEnv`'s)."""
        return self._spaces[0]

    def action_space(self, agent: str) -> Any:
        """``Box(-1, 1, (2,), float32)``, the template race's object."""
        return self._spaces[1]

    def _draw_track(self) -> Track:
        """The next reset's track: as :meth:`racing.trackgen_env.ProceduralRacingEnv.reset` draws it (before the grid)."""
        if not self.procedural:
            return self.track
        chosen = self.fixed_track_seed
        if chosen is None:
            chosen = self.track_seeds[int(self.np_random.integers(len(self.track_seeds)))]
        if chosen != self.track_seed or self.track.name != f"gen-{chosen}":
            self.track_seed = int(chosen)
            self.track = self.batch.generated_track(self.track_seed)
            self.observer = Observer(self.track, self.config, self.car)
        return self.track

    def close(self) -> None:
        """Nothing to close (no renderer)."""


class SharedRaces:
    """``num_races`` races of one config in one :class:`SharedWorld`, stepped together.

    Args:
        num_races: races.
        template: a race env built from the keywords (:class:`racing.env.RacingEnv` or
            :class:`racing.trackgen_env.ProceduralRacingEnv`): its validated config, car,
            rewards, first track and, for procedural races, its track seeds.
        spacing: see :class:`SharedWorld`.
    """

    def __init__(self, num_races: int, template: Any, spacing: float = 0.0) -> None:
        cfg = template.config
        if cfg.lidar_backend != "numba" or cfg.render_mode is not None:
            raise ConfigError(
                "shared_space=True needs lidar_backend='numba' and no render_mode, got "
                f"lidar_backend={cfg.lidar_backend!r}, render_mode={cfg.render_mode!r}; pass shared_space=False"
            )
        self.config, self.n, self.n_races = cfg, cfg.num_agents, num_races
        self.weights: RewardConfig = template.reward_config
        self._tracks: dict[int, Track] = {}
        if hasattr(template, "track_seeds"):
            self._tracks[template.track_seed] = template.track
        self.world = SharedWorld(
            [template.track] * num_races, self.n, template.car, template.dt, cfg.substeps, spacing=spacing
        )
        n_all = num_races * self.n
        self.arrays = {name: np.zeros(n_all, dtype=dtype) for name, (dtype,) in _RACE_ARRAYS.items()}
        self.arrays["ahead"] = np.zeros((num_races, self.n, self.n), dtype=np.bool_)
        self.races = [SharedRace(self, r, template) for r in range(num_races)]
        self.table, self.terms = term_table(n_all)
        self._race_terms = [
            {k: v[r * self.n : (r + 1) * self.n] for k, v in self.terms.items()} for r in range(num_races)
        ]
        self.contacts = ContactScorer(self.weights, n_all)
        self.proj = np.zeros((n_all, 4))
        self.live = np.zeros(n_all, dtype=bool)
        self.steps = np.zeros(num_races, dtype=np.int64)
        self._tracks_changed()

    def generated_track(self, seed: int) -> Track:
        """Generated track ``seed`` of the races' track parameters (built once)."""
        if seed not in self._tracks:
            from racing.trackgen import generate_track

            self._tracks[seed] = checked_track(generate_track(seed, **self.races[0].track_params), self.n)
        return self._tracks[seed]

    def _tracks_changed(self) -> None:
        """The arrays that depend on the races' tracks: wall segments, lengths, whether they all share one."""
        tracks = [race.track for race in self.races]
        self.same_track = all(t is tracks[0] for t in tracks)
        if self.same_track:
            self.segments = tracks[0].static_segments()[0]
            counts = np.zeros(self.n_races, dtype=np.int64)
            self.seg_lo, self.seg_hi = counts, counts + len(self.segments)
        else:
            parts = [t.static_segments()[0] for t in tracks]
            self.segments = np.concatenate(parts)
            self.seg_hi = np.cumsum([len(p) for p in parts]).astype(np.int64)
            self.seg_lo = self.seg_hi - np.array([len(p) for p in parts], dtype=np.int64)
        self.lengths = np.array([t.length for t in tracks])
        self.length_of_car = np.repeat(self.lengths, self.n)
        self._race_length = (self.length_of_car * self.config.laps).tolist()

    # ------------------------------------------------------------------ per race
    def _slice(self, r: int) -> slice:
        return slice(r * self.n, (r + 1) * self.n)

    def reset_race(self, r: int, seed: int | None) -> tuple[np.ndarray, list[dict[str, Any]]]:
        """Start race ``r`` afresh (as :meth:`racing.env.RacingEnv.reset` with ``seed``); its observations and infos."""
        race, n, sl = self.races[r], self.n, self._slice(r)
        if seed is not None:
            race.np_random, race.np_random_seed = seeding.np_random(seed)
        old_track = race.track
        track = race._draw_track()
        self.world.reset_race(r, track)
        if track is not old_track:
            self._tracks_changed()
        race.grid_order, race.pit_order, poses = draw_start(track, n, self.config.start_jitter, race.np_random, {})
        for i, pose in enumerate(poses):
            self.world.enter(r * n + i, pose)
        race.agents = list(race.possible_agents)
        self.steps[r] = 0
        race.race_state = RaceState(
            track,
            self.config,
            self.weights,
            arrays={k: v[r] if k == "ahead" else v[sl] for k, v in self.arrays.items()},
        )
        self.contacts.forget(sl)
        self.live[sl] = True
        state = race.world.state()
        self.proj[sl] = proj = track.project(state[:, :2])
        race.race_state.start_order(proj[:, 0], race.world.active)
        obs = race.observer.observe(race.world, state, proj, race.np_random)
        zero = dict.fromkeys(REWARD_TERMS, 0.0)
        infos = step_infos(race, list(range(n)), [zero] * n)
        if race.procedural:
            for info in infos:
                info["track_seed"] = race.track_seed
        return obs, infos

    # ------------------------------------------------------------------ all races
    def _project(self, state: np.ndarray) -> np.ndarray:
        if self.same_track:
            return self.races[0].track.project(state[:, :2])
        out = np.empty((len(state), 4))
        for r, race in enumerate(self.races):
            sl = self._slice(r)
            out[sl] = race.track.project(state[sl, :2])
        return out

    def _observe(self, state: np.ndarray, proj: np.ndarray) -> np.ndarray:
        cfg, car, n = self.config, self.world.car, self.n
        rays = lidar_races(
            state, self.segments, self.seg_lo, self.seg_hi, car.length, car.width, self.world.active,
            cfg.obstacle_range, cfg.car_range, n,
        )  # fmt: skip
        if cfg.ray_noise_std > 0.0:  # each race's noise from its own np_random, as a race alone draws it
            for r, race in enumerate(self.races):
                sl = self._slice(r)
                noise = race.np_random.normal(0.0, cfg.ray_noise_std, size=(n, N_RAYS))
                rays[sl] = np.clip(rays[sl] + noise, 0.0, 1.0).astype(np.float32)
        if self.same_track:
            vec = self.races[0].observer.vector(state, proj)
        else:
            vec = np.empty((len(state), 10), dtype=np.float32)
            for r, race in enumerate(self.races):
                sl = self._slice(r)
                vec[sl] = race.observer.vector(state[sl], proj[sl])
        return np.concatenate([rays, vec], axis=1)

    def step(self, steer: np.ndarray, throttle: np.ndarray) -> tuple[np.ndarray, ...]:
        """One control step of every race (as :meth:`racing.env.RacingEnv.step` does for one).

        Args:
            steer, throttle: shape (R n,), in [-1, 1] (ignored for cars out of the space).

        Returns:
            ``(obs, table, reward, live, finished, truncated)``: observations (R n, 44) float32,
            the reward terms (len(REWARD_TERMS), R n), the rewards (R n,), which cars were
            live at the start of the step, which have finished, and which races reached
            ``max_steps`` (shape (R,)). Cars that ended (finished or truncated) are parked
            afterwards by :meth:`end_cars`.
        """
        world, cfg, rw, a = self.world, self.config, self.weights, self.arrays
        for events in world.events:
            events.clear()
        world.step(steer, throttle)
        self.steps += 1
        table, terms = self.table, self.terms
        table.fill(0.0)
        for r, events in enumerate(world.events):
            if events:
                self.races[r].race_state.process_events(events, self._race_terms[r])
        self.contacts.score(world, terms)
        state = world.state()
        proj = self._project(state)
        if rw.progress_per_m:
            terms["progress"] += progress_term(
                proj[:, 0], self.proj[:, 0], self.length_of_car, world.active, rw.progress_per_m
            )
        self.proj = proj
        inside, to_reset = timers(
            state, world.active, world.infield_count, a["in_infield"], world.contact_active, a["spin"], a["stuck"],
            a["infield_time"], terms["infield"], 1.0 / cfg.control_hz, cfg.spin_yaw_rate, cfg.spin_time,
            cfg.stuck_speed, cfg.stuck_time, rw.infield, rw.infield_per_s,
        )  # fmt: skip
        a["in_infield"][...] = inside
        if to_reset.any():  # spin-outs and stuck cars go back to their pit slot
            for g in np.nonzero(to_reset)[0]:
                r, i = divmod(int(g), self.n)
                race = self.races[r]
                race.race_state.to_pit(i, race.world, race.track.pit_slots[race.pit_order[i]])
                terms["reset"][g] += rw.reset
            state = world.state()
            self.proj = proj = self._project(state)
        race_orders(
            proj[:, 0], a["laps"], a["started"], a["passed"], a["finished"], a["finish_rank"], self.lengths, cfg.laps,
            a["ahead"], world.active, to_reset, a["overtakes"], a["dist"], a["ranks"], self.n,
        )  # fmt: skip
        obs = self._observe(state, proj)
        reward = table.sum(axis=0)
        a["returns"] += reward
        live = self.live.copy()
        truncated = self.steps >= cfg.max_steps
        return obs, table, reward, live, a["finished"].copy(), truncated

    def infos(self, table: np.ndarray, live: np.ndarray) -> list[dict[str, Any] | None]:
        """Every live car's ``info`` (:func:`racing.metrics.step_infos`, then ``"parked"``, ``"race"``, ``"car"``); None for the others."""
        cars = np.flatnonzero(live).tolist()
        terms = term_dicts(table, cars)
        lap_times = [t for race in self.races for t in race.race_state.lap_times]
        race_length = self._race_length
        w = self.world
        built = car_infos(
            cars, terms, w.contact_begins.tolist(), w.contact_time.tolist(), self, lap_times, race_length, self.n
        )
        out: list[dict[str, Any] | None] = [None] * len(live)
        for g, info in zip(cars, built, strict=True):
            out[g] = info
        return out

    # the race-state arrays of every car, as car_infos reads them
    laps = property(lambda self: self.arrays["laps"])
    dist = property(lambda self: self.arrays["dist"])
    infield_time = property(lambda self: self.arrays["infield_time"])
    resets = property(lambda self: self.arrays["resets"])
    overtakes = property(lambda self: self.arrays["overtakes"])
    ranks = property(lambda self: self.arrays["ranks"])
    finished = property(lambda self: self.arrays["finished"])
    race_time = property(lambda self: self.arrays["race_time"])

    def end_cars(self, ended: np.ndarray) -> None:
        """Park the cars that ended this step (``ended``, shape (R n,)): as a race alone parks its finished cars."""
        for g in np.nonzero(ended)[0]:
            g = int(g)
            self.world.park(g)
            self.live[g] = False
            race = self.races[g // self.n]
            race.agents.remove(race.possible_agents[g % self.n])
