"""The race as a PettingZoo ParallelEnv, its Gymnasium single-car view, and an SB3 VecEnv."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field, fields, replace
from typing import Any

import gymnasium as gym
import numpy as np
import pymunk
from gymnasium import spaces
from gymnasium.utils import seeding
from numba import njit
from pettingzoo import ParallelEnv

from benchmarks.errors import ConfigError, InvalidActionError
from racing.physics import CAR_MASK, CONTACT_COLUMNS, OBSTACLE_MASK, CarParams, World
from racing.rewards import REWARD_TERMS, RewardConfig
from racing.sensors import lidar, pymunk_lidar
from racing.track import Track, _heading_at, load_track

OBS_SIZE = 44
N_RAYS = 34
SPEED_SCALE = 40.0  # [m/s]
YAW_SCALE = 4.0  # [rad/s]
LOOKAHEAD = 40.0  # [m] of centreline for the upcoming-turn value
VECTOR_NAMES: tuple[str, ...] = (
    "v_forward", "v_lateral", "yaw_rate", "sin_heading", "cos_heading",
    "x_start", "y_start", "heading_error", "lateral_offset", "turn_ahead",
)
OUTCOMES: tuple[str, ...] = ("finished", "timeout")


MAX_START_JITTER = 1.0
"""Largest ``start_jitter`` [m]: grid slots are 7 m apart and cars 4.5 m long."""


def _permutation(name: str, value: Any, n: int, slots: int) -> np.ndarray:
    """``value`` as ``n`` distinct slot indices in ``range(slots)``, or a :class:`ConfigError` naming it."""
    try:
        order = np.asarray(value)
        ok = order.shape == (n,) and np.issubdtype(order.dtype, np.integer) and len(set(order.tolist())) == n
        ok = ok and bool(((order >= 0) & (order < slots)).all())
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise ConfigError(f"reset option {name}={value!r} must be {n} distinct slot indices in 0..{slots - 1}, one per car")
    return order.astype(np.int64)


@dataclass(frozen=True)
class RaceConfig:
    """Every setting of a race. Pass them as keyword arguments of :func:`parallel_env`.

    Attributes:
        track: ``"oval"``, ``"circuit"`` or a path to a track JSON file.
        num_agents: cars in the race (at most the track's 5 grid and pit slots).
        laps: laps to finish.
        max_steps: control steps before every running car is truncated.
        control_hz: control rate [Hz] (one action per 1/control_hz s).
        substeps: physics substeps per control step (physics at control_hz x substeps Hz).
        obstacle_range: obstacle-sensor ray length [m].
        car_range: car-sensor ray length [m].
        ray_noise_std: Gaussian noise on the normalised rays (0 = none).
        lidar_backend: ``"numba"`` (batched, the default) or ``"pymunk"`` (one
            ``segment_query_first`` per ray: the slow reference, same readings).
        spin_yaw_rate: yaw rate above which a car counts as spinning [rad/s].
        spin_time: spinning this long resets the car to its pit slot [s].
        stuck_speed: below this speed [m/s] ...
        stuck_time: ... while touching a wall or building for this long [s], the car
            is reset to its pit slot.
        start_jitter: each car's grid position is moved by up to this much along and
            across the track, uniformly at random (``self.np_random``) [m], at most 1
            (grid slots are 7 m apart). 0 (the default) starts every race on the exact
            slots, so identical deterministic drivers race identically up to the slot
            permutation; the evaluation protocol uses 0.5.
        rewards: overrides of :class:`racing.rewards.RewardConfig`.
        car: overrides of :class:`racing.physics.CarParams`.
        render_mode: ``None``, ``"human"`` or ``"rgb_array"``.
        render_rays: draw the rays when rendering.
    """

    track: str = "oval"
    num_agents: int = 5
    laps: int = 5
    max_steps: int = 10_000
    control_hz: float = 20.0
    substeps: int = 3
    obstacle_range: float = 60.0
    car_range: float = 40.0
    ray_noise_std: float = 0.0
    lidar_backend: str = "numba"
    spin_yaw_rate: float = 3.0
    spin_time: float = 0.5
    stuck_speed: float = 0.5
    stuck_time: float = 3.0
    start_jitter: float = 0.0
    rewards: dict[str, float] = field(default_factory=dict)
    car: dict[str, float] = field(default_factory=dict)
    render_mode: str | None = None
    render_rays: bool = False

    @classmethod
    def from_kwargs(cls, kwargs: dict[str, Any]) -> RaceConfig:
        """Validate keyword arguments.

        Raises:
            ConfigError: an unknown key (the message lists the allowed ones) or a bad value.
        """
        allowed = [f.name for f in fields(cls)]
        unknown = sorted(set(kwargs) - set(allowed))
        if unknown:
            raise ConfigError(f"unknown racing config key(s) {unknown}; allowed keys: {allowed}")
        cfg = cls(**kwargs)
        for name in ("num_agents", "laps", "max_steps", "substeps"):
            value = getattr(cfg, name)
            if not isinstance(value, int | np.integer) or isinstance(value, bool) or value < 1:
                raise ConfigError(f"{name} must be a positive integer, got {value!r}")
        for name in ("control_hz", "obstacle_range", "car_range", "spin_yaw_rate", "spin_time", "stuck_time"):
            value = getattr(cfg, name)
            if not isinstance(value, int | float) or not value > 0 or not math.isfinite(value):
                raise ConfigError(f"{name} must be a positive number, got {value!r}")
        if not isinstance(cfg.start_jitter, int | float) or isinstance(cfg.start_jitter, bool) or not 0.0 <= cfg.start_jitter <= MAX_START_JITTER:
            raise ConfigError(f"start_jitter must be a number in [0, {MAX_START_JITTER}] m, got {cfg.start_jitter!r}")
        if cfg.lidar_backend not in ("numba", "pymunk"):
            raise ConfigError(f"lidar_backend must be 'numba' or 'pymunk', got {cfg.lidar_backend!r}")
        if cfg.render_mode not in (None, "human", "rgb_array"):
            raise ConfigError(f"render_mode {cfg.render_mode!r} is not supported; use None, 'human' or 'rgb_array'")
        RewardConfig.from_dict(cfg.rewards)
        car_fields = [f.name for f in fields(CarParams)]
        bad = sorted(set(cfg.car) - set(car_fields))
        if bad:
            raise ConfigError(f"unknown car key(s) {bad}; allowed car keys: {car_fields}")
        return cfg


@njit(cache=True)
def _timers(state, active, infield_count, in_infield, contact_active, spin, stuck, infield_time, infield_reward, dt, spin_rate, spin_time, stuck_speed, stuck_time, infield_w, infield_rate):  # noqa: ANN001, ANN202
    """Infield reward and time, spin and stuck timers (updated in place); returns (in_infield, to_reset)."""
    n = state.shape[0]
    inside_now = np.zeros(n, dtype=np.bool_)
    to_reset = np.zeros(n, dtype=np.bool_)
    for i in range(n):
        inside = infield_count[i] > 0
        if inside and not in_infield[i]:
            infield_reward[i] += infield_w
        elif in_infield[i] and not inside:
            infield_reward[i] -= infield_w
        if inside:
            infield_reward[i] += infield_rate * dt
            infield_time[i] += dt
        inside_now[i] = inside
        spin[i] = spin[i] + dt if abs(state[i, 5]) > spin_rate else 0.0
        touching = contact_active[i, 1] > 0 or contact_active[i, 2] > 0 or contact_active[i, 3] > 0
        slow = math.hypot(state[i, 3], state[i, 4]) < stuck_speed
        stuck[i] = stuck[i] + dt if (slow and touching) else 0.0
        to_reset[i] = active[i] and (spin[i] >= spin_time or stuck[i] >= stuck_time)
    return inside_now, to_reset


@njit(cache=True)
def _race_order(s, laps, started, passed, finished, finish_rank, length, n_laps, ahead, active, was_reset, overtakes):  # noqa: ANN001, ANN202
    """Race distance [m] and position of every car; counts overtakes in place.

    A car's race distance is laps x length plus its arc length (negative before the
    line until the lap's first checkpoint). Car i overtakes j when its distance gets
    2 m ahead of j's (the hysteresis keeps side-by-side cars from counting every
    step). Positions lost by a car reset to the pit, finished or parked are not
    overtakes for the others.
    """
    n = s.shape[0]
    dist = np.empty(n)
    for i in range(n):
        if finished[i]:
            dist[i] = (n_laps + 1) * length - finish_rank[i]
        else:
            pos = s[i] if (started[i] and passed[i] > 0) else (s[i] - length if s[i] > length / 2 else s[i])
            dist[i] = laps[i] * length + pos
    ranks = np.ones(n, dtype=np.int64)
    for i in range(n):
        for j in range(n):
            if i == j:
                continue
            if dist[j] > dist[i]:
                ranks[i] += 1
            gap = dist[i] - dist[j]
            now = True if gap > 2.0 else (False if gap < -2.0 else ahead[i, j])
            if now and not ahead[i, j] and active[i] and active[j] and not finished[j] and not was_reset[j]:
                overtakes[i] += 1
            ahead[i, j] = now
    return dist, ranks


@njit(cache=True)
def _vector_obs(state, proj, s_at, headings, length, lookahead, start_xy, start_heading, pos_scale, bound):  # noqa: ANN001, ANN202
    """Observation values 34-43 of every car (see :class:`RacingEnv`), clipped to +-bound."""
    n = state.shape[0]
    turn = _heading_at(s_at, headings, length, proj[:, 0] + lookahead) - _heading_at(s_at, headings, length, proj[:, 0].copy())
    out = np.empty((n, 10), dtype=np.float32)
    cs, ss = math.cos(start_heading), math.sin(start_heading)
    for i in range(n):
        h = state[i, 2]
        c, s = math.cos(h), math.sin(h)
        vx, vy = state[i, 3], state[i, 4]
        dx, dy = state[i, 0] - start_xy[0], state[i, 1] - start_xy[1]
        err = (h - proj[i, 2] + math.pi) % (2 * math.pi) - math.pi
        values = (
            (vx * c + vy * s) / SPEED_SCALE, (-vx * s + vy * c) / SPEED_SCALE, state[i, 5] / YAW_SCALE,
            math.sin(h - start_heading), math.cos(h - start_heading),
            (dx * cs + dy * ss) / pos_scale, (-dx * ss + dy * cs) / pos_scale,
            err / math.pi, proj[i, 1] / proj[i, 3], turn[i] / (math.pi / 2),
        )
        for k in range(10):
            out[i, k] = min(max(values[k], -bound[k]), bound[k])
    return out


def check_action(agent: str, action: Any) -> tuple[float, float]:
    """Validate one car's action and clip it to [-1, 1].

    Returns:
        ``(steer, throttle)``.

    Raises:
        InvalidActionError: not a finite array of shape (2,); the message names the agent.
    """
    if isinstance(action, np.ndarray) and action.shape == (2,) and action.dtype.kind == "f":
        a0, a1 = float(action[0]), float(action[1])  # fast path: the usual case
        if math.isfinite(a0) and math.isfinite(a1):
            return min(max(a0, -1.0), 1.0), min(max(a1, -1.0), 1.0)
    try:
        a = np.asarray(action, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidActionError(f"action for {agent!r} must be 2 numbers [steer, throttle], got {action!r}") from exc
    if a.shape != (2,):
        raise InvalidActionError(
            f"action for {agent!r} must have shape (2,) = [steer, throttle], got shape {a.shape}: {action!r}"
        )
    if not np.all(np.isfinite(a)):
        raise InvalidActionError(f"action for {agent!r} must be finite, got {action!r}; check the policy for NaN/inf")
    return float(np.clip(a[0], -1.0, 1.0)), float(np.clip(a[1], -1.0, 1.0))


class RacingEnv(ParallelEnv):
    """Five cars race laps of a top-down pymunk track: the racing paper's Unity racer in 2-D.

    ## Description

    A PettingZoo ParallelEnv. Cars (4.5 m x 1.9 m, 1200 kg boxes with a sliding tyre
    model, see :mod:`racing.physics`) start on random slots of the starting grid
    behind the start line and race ``laps`` laps counter-clockwise. A lap counts
    only after the car has entered every checkpoint in order and then the start
    line; the lap time is interpolated at the line. The race of a car starts when
    it first crosses the start line. Spinning (yaw rate above ``spin_yaw_rate`` for
    ``spin_time``) or being stuck against a wall or building (slower than
    ``stuck_speed`` for ``stuck_time``) resets the car to its pit slot with a
    penalty, the 2-D stand-in for the paper's toppling; the current lap restarts,
    laps already completed are kept. A car that finishes is parked: it leaves the
    world (no contacts, invisible to rays) until the race ends.

    Agents are ``"car_0"`` ... ``"car_{n-1}"``.

    ## Action Space

    ``Box(-1, 1, (2,), float32)`` per car: ``[steer, throttle]``. Steer +1 turns
    left by ``max_steer`` (0.45 rad); throttle > 0 drives, < 0 brakes and, once
    nearly stopped, reverses (up to 8 m/s). Finite values are clipped to [-1, 1].
    NaN, inf, a wrong shape, or a key that is not a live agent raise
    :class:`benchmarks.errors.InvalidActionError` naming the agent and the value.

    ## Observation Space

    ``Box(44,) float32`` per car. Rays are hit distance / range (1 = nothing in range).

    | index | meaning | unit | range |
    |---|---|---|---|
    | 0 | obstacle ray straight ahead | / obstacle_range (60 m) | [0, 1] |
    | 1, 2 | obstacle rays at +21.2, -21.2 deg (left, right) | same | [0, 1] |
    | 3-16 | obstacle rays at +-k x 21.2 deg, k = 2..8 (pairs, left first) | same | [0, 1] |
    | 17 | car ray straight ahead | / car_range (40 m) | [0, 1] |
    | 18-33 | car rays at +-k x 17.5 deg, k = 1..8 (pairs, left first) | same | [0, 1] |
    | 34 | forward speed in the car frame | / 40 m/s | [-1.5, 1.5] |
    | 35 | lateral speed in the car frame (left +) | / 40 m/s | [-1.5, 1.5] |
    | 36 | yaw rate (left +) | / 4 rad/s | [-2, 2] |
    | 37 | sin of the heading relative to the start line's direction | - | [-1, 1] |
    | 38 | cos of the same | - | [-1, 1] |
    | 39 | position along the start line's direction, from the line | / track extent | [-1, 1] |
    | 40 | position across it (left +) | / track extent | [-1, 1] |
    | 41 | heading error to the centreline tangent (left +) | / pi | [-1, 1] |
    | 42 | lateral offset from the centreline (left, infield side +) | / half width (7 m) | [-3, 3] |
    | 43 | centreline heading change over the next 40 m (left +) | / (pi/2) | [-2, 2] |

    The obstacle sensor sees walls and buildings through cars; the car sensor sees
    only other cars, through walls. Neither sees the trigger zones. Rays start at
    the car's centre, so a wall touching the car's side reads about 0.95 m.

    ## Rewards

    The terms of :class:`racing.rewards.RewardConfig`, reported by name in
    ``info["rewards"]`` (``lap``, ``checkpoint``, ``collision``, ``contact``,
    ``infield``, ``reset``, ``progress``) and summed. Entering a checkpoint pays
    with the velocity along its axis; entering at >= 90 degrees or reversing costs
    ``wrong_way``; leaving a checkpoint through the side it was entered from takes
    its entry reward back (and un-passes it), which closes the paper's
    reverse-exploit. Car, outer-border, inner-border and building contacts cost per
    contact begin and per second of contact. Entering the infield costs
    ``infield`` and leaving it pays it back.

    ## Starting State

    Cars are dealt a random permutation of the 5 grid slots (``self.np_random``),
    moved by up to ``start_jitter`` metres along and across the track, at rest,
    heading along the track. ``reset(options=...)`` can fix the grid order and the
    pit slots (``{"grid_order": [...], "pit_order": [...] | "random"}``).

    ## Episode End

    - Termination: the car completes ``laps`` laps (it is then parked).
    - Truncation: ``max_steps`` control steps for every car still racing.

    ## Arguments

    | key | default | meaning |
    |---|---|---|
    | track | "oval" | "oval", "circuit" or a path to a track JSON |
    | num_agents | 5 | cars |
    | laps | 5 | laps to finish |
    | max_steps | 10000 | control steps before truncation (500 s at 20 Hz) |
    | control_hz, substeps | 20, 3 | control rate [Hz], physics substeps per action (60 Hz physics) |
    | obstacle_range, car_range | 60, 40 | ray lengths [m] |
    | ray_noise_std | 0.0 | Gaussian noise on the normalised rays |
    | lidar_backend | "numba" | "numba" (batched) or "pymunk" (one query per ray, the slow reference) |
    | spin_yaw_rate, spin_time | 3.0, 0.5 | spin-out rule [rad/s], [s] |
    | stuck_speed, stuck_time | 0.5, 3.0 | stuck rule [m/s], [s] |
    | start_jitter | 0.0 | grid positions moved by up to this along and across [m], at most 1 |
    | rewards | {} | overrides of RewardConfig |
    | car | {} | overrides of CarParams |
    | render_mode | None | "human" or "rgb_array" (pygame-ce) |
    | render_rays | False | draw the rays |

    An unknown key raises :class:`benchmarks.errors.ConfigError` listing the allowed keys.

    ## Version History

    - v0: initial release.

    Example:
        >>> import racing
        >>> env = racing.parallel_env(track="oval")
        >>> obs, infos = env.reset(seed=0)
        >>> obs, rewards, terms, truncs, infos = env.step({a: env.action_space(a).sample() for a in env.agents})
        >>> obs["car_0"].shape
        (44,)
    """

    metadata = {"name": "racing_v0", "render_modes": ["human", "rgb_array"], "render_fps": 20, "is_parallelizable": True}

    def __init__(self, **kwargs: Any) -> None:
        self.config = RaceConfig.from_kwargs(kwargs)
        cfg = self.config
        self.track: Track = load_track(cfg.track)
        n = cfg.num_agents
        slots = min(len(self.track.grid_slots), len(self.track.pit_slots))
        if n > slots:
            raise ConfigError(f"num_agents={n} but track {self.track.name!r} has {slots} grid/pit slots")
        self.reward_config = RewardConfig.from_dict(cfg.rewards)
        self.car = replace(CarParams(), **cfg.car)
        self.render_mode = cfg.render_mode
        self.possible_agents = [f"car_{i}" for i in range(n)]
        self.agents: list[str] = []
        self.dt = 1.0 / cfg.control_hz
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        self._static_segments = self.track.static_segments()[0]
        start = self.track.pose_at(0.0)
        self._start_xy = start[:2].copy()
        self._start_heading = float(start[2])
        self._pos_scale = float(np.ceil(np.max(np.linalg.norm(self.track.centreline - self._start_xy, axis=1)) + 20.0))
        n_cp = len(self.track.checkpoints)
        self._n_between = n_cp - 1  # checkpoints between two line crossings
        self.np_random, self.np_random_seed = seeding.np_random(None)
        self.world: World | None = None
        self._renderer: Any = None
        self._obs_space = spaces.Box(*self._obs_bounds(), dtype=np.float32)
        self._obstacle_filter = pymunk.ShapeFilter(mask=OBSTACLE_MASK)
        self._car_filters = [pymunk.ShapeFilter(group=i + 1, mask=CAR_MASK) for i in range(n)]
        self._act_space = spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)

    # ------------------------------------------------------------------ spaces
    @staticmethod
    def _obs_bounds() -> tuple[np.ndarray, np.ndarray]:
        low = np.zeros(OBS_SIZE, dtype=np.float32)
        high = np.ones(OBS_SIZE, dtype=np.float32)
        vec_hi = np.array([1.5, 1.5, 2.0, 1.0, 1.0, 1.0, 1.0, 1.0, 3.0, 2.0], dtype=np.float32)
        low[N_RAYS:], high[N_RAYS:] = -vec_hi, vec_hi
        return low, high

    def observation_space(self, agent: str) -> spaces.Box:
        """``Box(44,) float32`` (see the class docstring); the same object on every call."""
        return self._obs_space

    def action_space(self, agent: str) -> spaces.Box:
        """``Box(-1, 1, (2,), float32)``: [steer, throttle]; the same object on every call."""
        return self._act_space

    @property
    def num_agents(self) -> int:
        """Cars still racing."""
        return len(self.agents)

    @property
    def max_num_agents(self) -> int:
        """Cars in the race."""
        return len(self.possible_agents)

    # ------------------------------------------------------------------ reset
    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[dict[str, np.ndarray], dict[str, dict[str, Any]]]:
        """Start a new race on a fresh world.

        Cars take a random permutation of the grid slots, moved by up to
        ``start_jitter`` metres. Car ``i`` resets to pit slot ``pit_order[i]``
        (``i`` unless given).

        Args:
            seed: seeds ``self.np_random`` (slots and jitter).
            options: ``{"grid_order": [...], "pit_order": [...]}``, each a sequence of
                distinct slot indices, one per car; ``"pit_order": "random"`` draws a
                permutation from ``self.np_random``. Other keys are ignored, as the
                PettingZoo API test requires.
        """
        if seed is not None:
            self.np_random, self.np_random_seed = seeding.np_random(seed)
        options = dict(options or {})
        cfg, n = self.config, self.config.num_agents
        self.world = World(self.track, n, self.car, dt=self.dt, substeps=cfg.substeps)
        n_grid, n_pit = len(self.track.grid_slots), len(self.track.pit_slots)
        order = self.np_random.permutation(n_grid)[:n]
        if "grid_order" in options:
            order = _permutation("grid_order", options["grid_order"], n, n_grid)
        self.grid_order = order
        pits = options.get("pit_order")
        if isinstance(pits, str) and pits == "random":
            pits = self.np_random.permutation(n_pit)[:n]
        self.pit_order = np.arange(n) if pits is None else _permutation("pit_order", pits, n, n_pit)
        for i in range(n):
            pose = self.track.grid_slots[order[i]].copy()
            if cfg.start_jitter > 0:
                along, across = self.np_random.uniform(-cfg.start_jitter, cfg.start_jitter, 2)
                c, s_ = np.cos(pose[2]), np.sin(pose[2])
                pose[:2] += (along * c - across * s_, along * s_ + across * c)
            self.world.place(i, pose)
        self.agents = list(self.possible_agents)
        self.steps = 0
        self.laps = np.zeros(n, dtype=np.int64)
        self.passed = np.zeros(n, dtype=np.int64)  # checkpoints passed in order this lap
        self.started = np.zeros(n, dtype=bool)
        self.lap_start = np.zeros(n)
        self.lap_times: list[list[float]] = [[] for _ in range(n)]
        self.finished = np.zeros(n, dtype=bool)
        self.race_time = np.full(n, np.nan)
        self.finish_rank = np.zeros(n, dtype=np.int64)
        self.resets = np.zeros(n, dtype=np.int64)
        self.overtakes = np.zeros(n, dtype=np.int64)
        self.infield_time = np.zeros(n)
        self.returns = np.zeros(n)
        self._spin = np.zeros(n)
        self._stuck = np.zeros(n)
        self._inside: list[dict[int, tuple[float, int, tuple[Any, ...]]]] = [{} for _ in range(n)]
        self._in_infield = np.zeros(n, dtype=bool)
        self._prev_begins = np.zeros((n, 4), dtype=np.int64)
        self._prev_n_begins, self._was_touching = 0, False
        self._prev_contact_time = np.zeros((n, 4))
        state = self.world.state()
        self._proj = self.track.project(state[:, :2])
        self._ahead = np.zeros((n, n), dtype=np.bool_)
        self._update_order(np.zeros(n, dtype=np.bool_))
        self._ahead = self._dist[:, None] > self._dist[None, :]  # the grid order
        self.overtakes[:] = 0  # taking the grid order is not overtaking
        rw = self.reward_config
        self._begin_weights = np.array([rw.car_collision, rw.border_collision, rw.inner_border_collision, rw.building_collision])
        self._contact_weights = np.array([rw.car_contact_per_s, rw.contact_per_s, rw.contact_per_s, rw.contact_per_s])
        obs = self._observe(state)
        zero = dict.fromkeys(REWARD_TERMS, 0.0)
        infos = {a: self._info(i, zero) for i, a in enumerate(self.agents)}
        if self.render_mode == "human":
            self.render()
        return {a: obs[i] for i, a in enumerate(self.agents)}, infos

    # ------------------------------------------------------------------ step
    def step(self, actions: dict[str, Any]) -> tuple[dict[str, np.ndarray], dict[str, float], dict[str, bool], dict[str, bool], dict[str, dict[str, Any]]]:
        """Advance the race by one control step (``substeps`` physics substeps)."""
        if self.world is None or not self.agents:
            raise RuntimeError("step() called before reset() or after every car finished; call reset()")
        n = self.config.num_agents
        steer, throttle = np.zeros(n), np.zeros(n)
        live = set(self.agents)
        for agent, action in actions.items():
            if agent not in live:
                known = "has finished and is parked" if agent in self._index else "is not an agent of this race"
                raise InvalidActionError(f"action for {agent!r} with value {action!r}: {agent!r} {known}; live agents: {self.agents}")
            a = check_action(agent, action)
            i = self._index[agent]
            steer[i], throttle[i] = a
        missing = live - set(actions)
        if missing:
            raise InvalidActionError(f"no action for live agent(s) {sorted(missing)}; send one action per agent in env.agents")
        world = self.world
        world.events.clear()
        world.step(steer, throttle)
        self.steps += 1
        rw = self.reward_config
        table = np.zeros((len(REWARD_TERMS), n))  # one row per reward term
        terms = dict(zip(REWARD_TERMS, table, strict=True))  # row views, by name
        if world.events:
            self._process_events(terms)
        # Collisions: per contact begin and per second of contact.
        if world.n_begins != self._prev_n_begins or world.n_touching or self._was_touching:
            self._prev_n_begins, self._was_touching = world.n_begins, world.n_touching > 0
            begins = world.contact_begins - self._prev_begins
            self._prev_begins = world.contact_begins.copy()
            contact = world.contact_time - self._prev_contact_time
            self._prev_contact_time = world.contact_time.copy()
            terms["collision"] += begins @ self._begin_weights
            terms["contact"] += contact @ self._contact_weights
        state = world.state()
        proj = self.track.project(state[:, :2])
        if rw.progress_per_m:
            ds = (proj[:, 0] - self._proj[:, 0] + self.track.length / 2) % self.track.length - self.track.length / 2
            terms["progress"] += np.where(world.active, ds * rw.progress_per_m, 0.0)
        self._proj = proj
        # Infield (a penalty on entry, paid back on exit, a rate inside); spin-out and stuck timers.
        cfg = self.config
        self._in_infield, to_reset = _timers(
            state, world.active, world.infield_count, self._in_infield, world.contact_active, self._spin,
            self._stuck, self.infield_time, terms["infield"], self.dt, cfg.spin_yaw_rate, cfg.spin_time,
            cfg.stuck_speed, cfg.stuck_time, rw.infield, rw.infield_per_s,
        )
        if to_reset.any():  # spin-outs and stuck cars go back to their pit slot
            for i in np.nonzero(to_reset)[0]:
                self._reset_to_pit(int(i))
                terms["reset"][i] += rw.reset
            state = world.state()
            self._proj = self.track.project(state[:, :2])
        self._update_order(to_reset)
        obs = self._observe(state)
        reward = table.sum(axis=0)
        self.returns += reward
        out_obs, out_rew, out_term, out_trunc, out_info = {}, {}, {}, {}, {}
        truncate = self.steps >= self.config.max_steps
        lists = self._info_lists()
        rows = table.T.tolist()
        rewards = reward.tolist()
        for agent in self.agents:
            i = self._index[agent]
            out_obs[agent] = obs[i]
            out_rew[agent] = rewards[i]
            out_term[agent] = bool(self.finished[i])
            out_trunc[agent] = bool(truncate and not self.finished[i])
            out_info[agent] = self._info(i, dict(zip(REWARD_TERMS, rows[i], strict=True)), lists)
        for agent in list(self.agents):
            i = self._index[agent]
            if out_term[agent] or out_trunc[agent]:
                world.park(i)
        self.agents = [a for a in self.agents if not (out_term[a] or out_trunc[a])]
        if self.render_mode == "human":
            self.render()
        return out_obs, out_rew, out_term, out_trunc, out_info

    # ------------------------------------------------------------------ race logic
    def _snapshot(self, i: int) -> tuple[Any, ...]:
        return (int(self.passed[i]), int(self.laps[i]), bool(self.started[i]), float(self.lap_start[i]), len(self.lap_times[i]), bool(self.finished[i]))

    def _restore(self, i: int, snap: tuple[Any, ...]) -> None:
        self.passed[i], self.laps[i], self.started[i], self.lap_start[i], n_laps, self.finished[i] = snap
        del self.lap_times[i][n_laps:]

    def _process_events(self, terms: dict[str, np.ndarray]) -> None:
        rw, track = self.reward_config, self.track
        for event in self.world.events:
            if event[0] == "cp_enter":
                _, i, k, t, v_along, v_forward, cos_angle, lead = event
                if self.finished[i]:
                    continue
                snap = self._snapshot(i)
                entry_side = -1 if v_along >= 0 else 1
                if cos_angle <= 0.0 or v_forward < 0.0:
                    r, term = rw.wrong_way, "checkpoint"
                elif k == 0:
                    t_cross = t - max(lead, 0.0) / max(v_along, 0.1)
                    term = "lap"
                    if not self.started[i]:
                        r = 0.0
                        self.started[i] = True
                    else:
                        lap_time = max(t_cross - self.lap_start[i], 1e-3)
                        frac = self.passed[i] / self._n_between
                        r = rw.lap * frac * min(2.0, track.lap_time_ref / lap_time)
                        if self.passed[i] == self._n_between:
                            self.laps[i] += 1
                            self.lap_times[i].append(float(lap_time))
                            if self.laps[i] >= self.config.laps:
                                self.finished[i] = True
                                self.race_time[i] = t_cross
                                self.finish_rank[i] = int(self.finished.sum())
                    self.lap_start[i] = t_cross
                    self.passed[i] = 0
                elif self.started[i] and k == self.passed[i] + 1:
                    self.passed[i] += 1
                    r, term = rw.checkpoint * min(max(v_along / track.speed_ref, 0.0), 2.0), "checkpoint"
                else:
                    r, term = 0.0, "checkpoint"
                terms[term][i] += r
                self._inside[i][k] = (r, entry_side, snap, term)
            else:
                _, i, k, t, side = event
                entry = self._inside[i].pop(k, None)
                if entry is None or self.finished[i]:
                    continue
                r, entry_side, snap, term = entry
                exit_side = 1 if side >= 0 else -1
                if exit_side == entry_side:  # left through the side it came in: undo the entry
                    terms[term][i] -= r
                    self._restore(i, snap)

    def _reset_to_pit(self, i: int) -> None:
        self.world.place(i, self.track.pit_slots[self.pit_order[i]])
        self.resets[i] += 1
        self.started[i] = False
        self.passed[i] = 0
        self._inside[i].clear()
        self._spin[i] = self._stuck[i] = 0.0

    @property
    def race_distance(self) -> np.ndarray:
        """Per car, metres of centreline covered since its race start, laps included (a copy).

        Negative before the start line; kept at the finish distance once parked. This
        orders the cars (the positions and overtakes in ``info``).
        """
        return np.array(self._dist, dtype=float)

    @property
    def racing(self) -> np.ndarray:
        """Per car, whether it is on track, past the start line and not finished."""
        return np.asarray(self.world.active, dtype=bool) & ~self.finished & self.started

    def _update_order(self, was_reset: np.ndarray) -> None:
        """Race distances, positions and overtakes (see :func:`_race_order`)."""
        self._dist, self._ranks = _race_order(
            self._proj[:, 0], self.laps, self.started, self.passed, self.finished, self.finish_rank,
            self.track.length, self.config.laps, self._ahead, self.world.active, was_reset, self.overtakes,
        )

    # ------------------------------------------------------------------ observation
    def _observe(self, state: np.ndarray) -> np.ndarray:
        cfg, world = self.config, self.world
        if cfg.lidar_backend == "numba":
            rays = lidar(
                state[:, :3], self._static_segments, self.car.length, self.car.width, world.active,
                cfg.obstacle_range, cfg.car_range, self.np_random, cfg.ray_noise_std,
            )
        else:
            rays = pymunk_lidar(
                world.space, state[:, :3], world.active, cfg.obstacle_range, cfg.car_range,
                self._obstacle_filter, self._car_filters,
            )
            if cfg.ray_noise_std > 0.0:
                rays = np.clip(rays + self.np_random.normal(0.0, cfg.ray_noise_std, rays.shape), 0.0, 1.0).astype(np.float32)
        t = self.track
        vec = _vector_obs(
            state, self._proj, t.s, t.headings, t.length, LOOKAHEAD, self._start_xy, self._start_heading,
            self._pos_scale, self._obs_space.high[N_RAYS:],
        )
        return np.concatenate([rays, vec], axis=1)

    def _info(self, i: int, terms: dict[str, float], lists: dict[str, list[Any]] | None = None) -> dict[str, Any]:
        lists = lists or self._info_lists()
        b = lists["begins"][i]
        info: dict[str, Any] = {
            "laps": lists["laps"][i],
            "lap_times": list(self.lap_times[i]),
            "progress": min(max(lists["dist"][i] / (self.config.laps * self.track.length), 0.0), 1.0),
            "border_collisions": b[1] + b[2],
            "outer_border_collisions": b[1],
            "inner_border_collisions": b[2],
            "car_collisions": b[0],
            "building_collisions": b[3],
            "contact_time": dict(zip(CONTACT_COLUMNS, lists["contact_time"][i], strict=True)),
            "infield_time": lists["infield_time"][i],
            "resets": lists["resets"][i],
            "overtakes": lists["overtakes"][i],
            "position": lists["ranks"][i],
            "rewards": terms,
        }
        if self.finished[i]:
            info["race_time"] = float(self.race_time[i])
        return info

    def _info_lists(self) -> dict[str, list[Any]]:
        """The per-car arrays behind ``info``, as Python lists (converted once per step)."""
        w = self.world
        return {
            "begins": w.contact_begins.tolist(), "laps": self.laps.tolist(), "dist": self._dist.tolist(),
            "contact_time": w.contact_time.tolist(), "infield_time": self.infield_time.tolist(),
            "resets": self.resets.tolist(), "overtakes": self.overtakes.tolist(), "ranks": self._ranks.tolist(),
        }

    # ------------------------------------------------------------------ rendering
    def render(self) -> np.ndarray | None:
        """Draw the race with pygame-ce (``rgb_array`` returns the frame)."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' or 'human'")
            return None
        if self._renderer is None:
            from racing.render import Renderer

            self._renderer = Renderer(self.track, human=self.render_mode == "human", fps=self.metadata["render_fps"])
        return self._renderer.draw(self)

    def close(self) -> None:
        """Close the window, if any."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def parallel_env(**kwargs: Any) -> RacingEnv:
    """Make the PettingZoo ParallelEnv of a race; keyword arguments as :class:`RaceConfig`."""
    return RacingEnv(**kwargs)


# ====================================================================== Gymnasium view
TRACK_ENV_IDS: dict[str, str] = {"oval": "racing/Oval-v0", "circuit": "racing/Circuit-v0"}


def _metrics(env: RacingEnv, cars: list[int]) -> dict[str, float]:
    """Race metrics of ``cars``, averaged over them (one car: its own values)."""
    w = env.world
    per_car = []
    for i in cars:
        b = w.contact_begins[i]
        laps = env.lap_times[i]
        per_car.append({
            "race_time_s": float(env.race_time[i]),
            "lap_time_s": float(np.mean(laps)) if laps else float("nan"),
            "best_lap_s": float(np.min(laps)) if laps else float("nan"),
            "laps": float(env.laps[i]),
            "dnf": float(not env.finished[i]),
            "border_collisions": float(b[1] + b[2]),
            "outer_border_collisions": float(b[1]),
            "inner_border_collisions": float(b[2]),
            "car_collisions": float(b[0]),
            "building_collisions": float(b[3]),
            "infield_time_s": float(env.infield_time[i]),
            "resets": float(env.resets[i]),
            "overtakes": float(env.overtakes[i]),
        })
    out: dict[str, float] = {}
    for key in per_car[0]:
        values = np.array([m[key] for m in per_car])
        finite = values[np.isfinite(values)]
        out[key] = float(finite.mean()) if len(finite) else float("nan")
    out["cars"] = float(len(cars))
    return out


class RacingGymEnv(gym.Env):
    """One car of a race, as a Gymnasium env: ``racing/Oval-v0`` and ``racing/Circuit-v0``.

    ## Description

    The race of :class:`RacingEnv` with car 0 controlled and the other cars driven
    by ``opponents``: a registered agent name (default ``"heuristic"``), an object
    with an SB3-shaped ``predict``, or ``"self"``: copies of the agent under test,
    bound by :func:`benchmarks.evaluation.evaluate` through :meth:`bind_agent` (the
    paper's evaluation protocol of 5 identical agents).

    ## Action Space

    ``Box(-1, 1, (2,), float32)``: car 0's ``[steer, throttle]`` (see :class:`RacingEnv`).

    ## Observation Space

    Car 0's ``Box(44,) float32`` observation (table in :class:`RacingEnv`).

    ## Rewards

    Car 0's reward; ``info["rewards"]`` holds its terms by name.

    ## Starting State

    As :class:`RacingEnv`: a random permutation of the grid slots; ``options`` are
    :meth:`RacingEnv.reset`'s.

    ## Episode End

    - Termination, outcome ``"finished"``: car 0 completes its laps.
    - Truncation, outcome ``"timeout"``: ``max_steps`` control steps.

    With ``opponents="self"`` the last step also runs the rest of the race (the other
    cars until they finish or time out), so that the metrics cover all cars.
    ``info["episode_metrics"]`` on the last step holds ``race_time_s`` (NaN if not
    finished), ``lap_time_s`` (mean lap), ``best_lap_s``, ``laps``, ``dnf``,
    ``border_collisions`` (outer + inner), ``outer_border_collisions``,
    ``inner_border_collisions``, ``car_collisions``, ``building_collisions``,
    ``infield_time_s``, ``resets``, ``overtakes`` and ``cars``: car 0's values, or,
    with ``opponents="self"``, **means over all cars** (``dnf`` is then the fraction
    of cars that did not finish; ``race_time_s`` the mean over finishers), plus
    ``position`` (car 0's finishing position).

    ## Arguments

    ``opponents`` (default ``"heuristic"``) and every keyword of :class:`RaceConfig`.

    ## Version History

    - v0: initial release.

    Example:
        >>> import gymnasium as gym, racing
        >>> env = gym.make("racing/Oval-v0", opponents="heuristic")
        >>> obs, info = env.reset(seed=0)
        >>> obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        >>> obs.shape
        (44,)
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 20}

    def __init__(self, opponents: Any = "heuristic", render_mode: str | None = None, **kwargs: Any) -> None:
        self.race = RacingEnv(render_mode=render_mode, **kwargs)
        self.render_mode = render_mode
        self.observation_space = self.race.observation_space("car_0")
        self.action_space = self.race.action_space("car_0")
        self.env_id = TRACK_ENV_IDS.get(self.race.track.name, "racing/Custom-v0")
        self.self_play = isinstance(opponents, str) and opponents == "self"
        if self.self_play:
            self._opponent: Any = None
        elif isinstance(opponents, str):
            from benchmarks import agents

            self._opponent = agents.make(opponents, self.env_id, seed=0, action_space=self.action_space)
        elif callable(getattr(opponents, "predict", None)):
            self._opponent = opponents
        else:
            raise ConfigError(
                f"opponents must be a registered agent name (e.g. 'heuristic'), 'self', or an object with predict(); got {opponents!r}"
            )
        self._obs: dict[str, np.ndarray] = {}

    def bind_agent(self, agent: Any) -> None:
        """With ``opponents="self"``, drive the other cars with ``agent`` (else a no-op)."""
        if self.self_play:
            self._opponent = agent

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Start a new race."""
        super().reset(seed=seed)
        if self._opponent is None:
            raise RuntimeError("opponents='self' needs the agent under test: call env.unwrapped.bind_agent(agent) first")
        if seed is None and not hasattr(self, "_seeded"):
            seed = int(self.np_random.integers(2**31))
        self._seeded = True
        self._obs, infos = self.race.reset(seed=seed, options=options)
        return self._obs["car_0"], infos["car_0"]

    def _opponent_actions(self) -> dict[str, np.ndarray]:
        others = [a for a in self.race.agents if a != "car_0"]
        if not others:
            return {}
        from racing.heuristic import HeuristicDriver

        if isinstance(self._opponent, HeuristicDriver):
            batch, _ = self._opponent.predict(np.stack([self._obs[a] for a in others]))
            return dict(zip(others, batch, strict=True))
        return {a: self._opponent.predict(self._obs[a], deterministic=True)[0] for a in others}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Step car 0 with ``action`` and the opponents with their policy."""
        if "car_0" not in self.race.agents:
            raise RuntimeError("step() called after car 0's episode ended; call reset()")
        actions = self._opponent_actions()
        actions["car_0"] = action
        obs, rewards, terms, truncs, infos = self.race.step(actions)
        self._obs = obs
        info = dict(infos["car_0"])
        terminated, truncated = terms["car_0"], truncs["car_0"]
        if terminated or truncated:
            cars = [0]
            if self.self_play:
                while self.race.agents:  # run the rest of the race: metrics over all cars
                    self._obs, _, _, _, _ = self.race.step(self._opponent_actions())
                cars = list(range(self.race.config.num_agents))
            info["outcome"] = "finished" if terminated else "timeout"
            metrics = _metrics(self.race, cars)
            metrics["position"] = float(self.race.finish_rank[0]) if self.race.finished[0] else float("nan")
            info["episode_metrics"] = metrics
        return obs["car_0"], rewards["car_0"], terminated, truncated, info

    def render(self) -> np.ndarray | None:
        """Render the race (see :meth:`RacingEnv.render`)."""
        return self.race.render()

    def close(self) -> None:
        """Close the renderer."""
        self.race.close()


# ====================================================================== SB3 VecEnv
@functools.cache
def _vec_env_class() -> type:
    """Define :class:`RacingVecEnv` on first use: importing SB3 (and torch) takes seconds."""
    from stable_baselines3.common.vec_env.base_vec_env import VecEnv

    class RacingVecEnv(VecEnv):
        """``num_races`` independent races as one SB3 VecEnv with one slot per car.

        Slot ``r * num_agents + i`` is car ``i`` of race ``r``; one shared policy drives
        every car. Observations ``(num_envs, 44) float32``, actions ``(num_envs, 2)``
        in [-1, 1] (clipped; NaN/inf raise :class:`InvalidActionError` naming the slot).

        Finished cars never feed learning fake transitions. Two policies:

        - ``on_finish="reset_race"`` (default): when any car of a race finishes, or
          the race reaches ``max_steps``, the whole race ends at once. The finisher's
          slot gets ``done=True`` (a true termination); every other car of that race
          gets ``done=True`` with ``info["TimeLimit.truncated"] = True``, so SB3
          bootstraps their value instead of treating the cut as a terminal state. Every
          slot carries ``info["terminal_observation"]``, and the race restarts on a new
          random grid. No slot is ever parked, so stock SB3 PPO/SAC learn correctly.
        - ``on_finish="park"``: the paper's spawn manager. A finished car's slot gets
          ``done=True`` once; it then stays parked until every car of its race is done:
          ``reward = 0``, ``done = False``, the observation frozen at its last value, and
          ``info["parked"] = True``. Trainers must drop those transitions (stock SB3
          cannot mask them; use ``reset_race`` with stock SB3).

        Every info carries ``"parked"`` (bool), ``"race"`` and ``"car"``, and the car's
        race info (laps, collisions, reward terms; see :class:`RacingEnv`).

        Args:
            num_races: independent races (the paper trained on 4 races of 5 cars).
            on_finish: ``"reset_race"`` or ``"park"``.
            **kwargs: :class:`RaceConfig` keywords, shared by all races.
        """

        def __init__(self, num_races: int = 4, on_finish: str = "reset_race", **kwargs: Any) -> None:
            if not isinstance(num_races, int) or num_races < 1:
                raise ConfigError(f"num_races must be a positive integer, got {num_races!r}")
            if on_finish not in ("reset_race", "park"):
                raise ConfigError(f"on_finish must be 'reset_race' or 'park', got {on_finish!r}")
            self.races = [RacingEnv(**kwargs) for _ in range(num_races)]
            self.on_finish = on_finish
            self.cars = self.races[0].config.num_agents
            race0 = self.races[0]
            super().__init__(num_races * self.cars, race0.observation_space("car_0"), race0.action_space("car_0"))
            self._obs = np.zeros((self.num_envs, OBS_SIZE), dtype=np.float32)
            self._actions = np.zeros((self.num_envs, 2), dtype=np.float32)
            self._rng = np.random.default_rng()

        # ------------------------------------------------------------------ helpers
        def _reset_race(self, r: int, seed: int | None) -> list[dict[str, Any]]:
            obs, infos = self.races[r].reset(seed=seed)
            base = r * self.cars
            out = []
            for i, agent in enumerate(self.races[r].possible_agents):
                self._obs[base + i] = obs[agent]
                out.append({**infos[agent], "parked": False, "race": r, "car": i})
            return out

        def _next_seed(self) -> int:
            return int(self._rng.integers(2**31))

        # ------------------------------------------------------------------ VecEnv API
        def reset(self) -> np.ndarray:
            """Reset every race; seeds set by :meth:`seed` are used once."""
            if self._seeds[0] is not None:
                self._rng = np.random.default_rng(self._seeds[0])
            self.reset_infos = []
            for r in range(len(self.races)):
                self.reset_infos.extend(self._reset_race(r, self._next_seed()))
            self._reset_seeds()
            self._reset_options()
            return self._obs.copy()

        def step_async(self, actions: np.ndarray) -> None:
            """Store the actions, shape (num_envs, 2)."""
            a = np.asarray(actions, dtype=np.float64)
            if a.shape != (self.num_envs, 2):
                raise InvalidActionError(f"actions must have shape ({self.num_envs}, 2), got {a.shape}")
            bad = ~np.isfinite(a).all(axis=1)
            if bad.any():
                slot = int(np.nonzero(bad)[0][0])
                raise InvalidActionError(
                    f"action for slot {slot} (race {slot // self.cars}, car_{slot % self.cars}) must be finite, got {a[slot].tolist()}"
                )
            self._actions = np.clip(a, -1.0, 1.0)

        def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
            """Step every race; see the class docstring for finished and parked cars."""
            n = self.num_envs
            rewards = np.zeros(n, dtype=np.float32)
            dones = np.zeros(n, dtype=bool)
            infos: list[dict[str, Any]] = [{} for _ in range(n)]
            for r, race in enumerate(self.races):
                base = r * self.cars
                live = list(race.agents)
                actions = {a: self._actions[base + race._index[a]] for a in live}
                obs, rew, terms, truncs, inf = race.step(actions)
                race_over = not race.agents or (self.on_finish == "reset_race" and any(terms.values()))
                for i, agent in enumerate(race.possible_agents):
                    k = base + i
                    if agent not in obs:  # parked earlier
                        infos[k] = {"parked": True, "race": r, "car": i}
                        continue
                    self._obs[k] = obs[agent]
                    rewards[k] = rew[agent]
                    info = inf[agent]  # a fresh dict every step: extend it in place
                    info["parked"], info["race"], info["car"] = False, r, i
                    ended = terms[agent] or truncs[agent] or race_over
                    if ended:
                        dones[k] = True
                        info["terminal_observation"] = obs[agent].copy()
                        info["TimeLimit.truncated"] = not terms[agent]
                    infos[k] = info
                if race_over:
                    self._reset_race(r, self._next_seed())
            return self._obs.copy(), rewards, dones, infos

        def close(self) -> None:
            """Close every race."""
            for race in self.races:
                race.close()

        def _races_of(self, indices: Any) -> list[RacingEnv]:
            return [self.races[k // self.cars] for k in self._get_indices(indices)]

        def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
            """Attribute of the race behind each slot."""
            return [getattr(race, attr_name) for race in self._races_of(indices)]

        def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
            """Set an attribute on the race behind each slot."""
            for race in self._races_of(indices):
                setattr(race, attr_name, value)

        def env_method(self, method_name: str, *method_args: Any, indices: Any = None, **method_kwargs: Any) -> list[Any]:
            """Call a method of the race behind each slot."""
            return [getattr(race, method_name)(*method_args, **method_kwargs) for race in self._races_of(indices)]

        def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: Any = None) -> list[bool]:
            """Races are never wrapped."""
            return [False for _ in self._get_indices(indices)]

    return RacingVecEnv


def __getattr__(name: str) -> Any:
    """``racing.env.RacingVecEnv``, defined lazily (see :func:`_vec_env_class`)."""
    if name == "RacingVecEnv":
        return _vec_env_class()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
