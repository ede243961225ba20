"""Several races in one pymunk space, stepped together: the engine of ``racing.vec_env(shared_space=True)``.

:class:`racing.env.RacingEnv` gives each race its own :class:`racing.physics.World` and
does its bookkeeping in Python once per race and step. Here ``R`` races of ``n`` cars
share one :class:`racing.shared_world.SharedWorld` (one pymunk space, one body batch, each
race isolated by its own ``ShapeFilter`` bit and kept in its own track's coordinates).
After the physics, the projection onto the centreline with the progress term and the
timers (:func:`racing.race.advance`), the race order (:func:`racing.race.race_orders`), the
contact terms and the observations (:meth:`racing.observation.Observer.observe_races`: both
sensors and values 34-43) are computed for all cars of all races in one compiled call each
when the races share a track (:class:`SharedRaces`); races on different tracks share the
lidar and the race order, and take one call per race for the rest. Only events
(checkpoint crossings, pit resets, finishes) and the per-car ``info`` dicts remain
Python work, as in a single race.

Each race is a :class:`SharedRace` (``venv.races[r]``): its config, track, start, clock,
:class:`racing.race.RaceState` (whose arrays are views of the batch's) and a
:class:`racing.shared_world.RaceWorld`, the race's slice of the shared world, shaped like a
:class:`racing.physics.World`. Every per-car computation is the one a race alone does, on
the same floats, so a race here gives a race alone's observations, rewards and infos as
long as Chipmunk solves its contacts in the same order (``tests/racing/test_shared_space.py``:
a car-car contact can make the two part by rounding).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.utils import seeding

from benchmarks.errors import ConfigError
from racing.config import RaceConfig, checked_track
from racing.env import RaceAttributes
from racing.metrics import car_infos, step_infos
from racing.observation import N_RAYS, Observer
from racing.race import RaceState, advance, draw_start, race_orders
from racing.rewards import REWARD_TERMS, ContactScorer, RewardConfig, term_dicts, term_table
from racing.sensors import lidar_races
from racing.shared_world import MAX_RACES, RaceWorld, SharedWorld
from racing.track import Track

__all__ = ["MAX_RACES", "SharedRace", "SharedRaces"]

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


class SharedRace(RaceAttributes):
    """One race of a :class:`SharedRaces` batch: what ``venv.races[r]`` is (the attributes of a :class:`racing.env.RacingEnv`)."""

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
            self.shapes = template.shapes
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
        """Generated track ``seed`` of the races' track parameters: another race's if one drives it, else built."""
        for race in self.races:
            if race.procedural and race.track_seed == seed and race.track.name == f"gen-{seed}":
                return race.track
        from racing.trackgen import generate_track

        return checked_track(generate_track(seed, self.races[0].shapes, **self.races[0].track_params), self.n)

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
        if self.same_track:  # every race's observations in one compiled call
            obs = self.races[0].observer.observe_races(state, proj, self.world.active, self.seg_lo, self.seg_hi, n)
        else:
            rays = lidar_races(
                state, self.segments, self.seg_lo, self.seg_hi, car.length, car.width, self.world.active,
                cfg.obstacle_range, cfg.car_range, n,
            )  # fmt: skip
            vec = np.empty((len(state), 10), dtype=np.float32)
            for r, race in enumerate(self.races):
                sl = self._slice(r)
                vec[sl] = race.observer.vector(state[sl], proj[sl])
            obs = np.concatenate([rays, vec], axis=1)
        if cfg.ray_noise_std > 0.0:  # each race's noise from its own np_random, as a race alone draws it
            for r, race in enumerate(self.races):
                sl = self._slice(r)
                noise = race.np_random.normal(0.0, cfg.ray_noise_std, size=(n, N_RAYS))
                obs[sl, :N_RAYS] = np.clip(obs[sl, :N_RAYS] + noise, 0.0, 1.0)
        return obs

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
        state, dt = world.state(), 1.0 / cfg.control_hz
        timed = (a["in_infield"], a["spin"], a["stuck"], a["infield_time"])
        if self.same_track:  # the projection, progress term and timers of every car in one compiled call
            track = self.races[0].track
            proj, to_reset, _ = advance(state, self.proj[:, 0].copy(), track, self.length_of_car, world, timed, terms, cfg, rw, dt)  # noqa: E501  # fmt: skip
        else:  # one call per race, each on its own track (every array here a view of the race's cars)
            proj, to_reset = np.empty_like(self.proj), np.zeros(len(state), dtype=bool)
            for r, race in enumerate(self.races):
                sl = self._slice(r)
                race_timed = tuple(x[sl] for x in timed)
                proj[sl], to_reset[sl], _ = advance(state[sl], self.proj[sl, 0].copy(), race.track, self.length_of_car[sl], race.world, race_timed, self._race_terms[r], cfg, rw, dt)  # noqa: E501  # fmt: skip
        self.proj = proj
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
