"""Every setting of a race, and the checks on what a caller passes in.

:class:`RaceConfig` holds the keyword arguments of :func:`racing.parallel_env` (and
of the Gymnasium and SB3 views), :func:`check_action` one car's action and
:func:`check_order` a reset option's slot order. Each bad value raises a typed
error from :mod:`benchmarks.errors` naming the value and what was expected.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np
from numba import njit

from benchmarks.errors import ConfigError, InvalidActionError
from racing.catalogue import OBSERVATIONS
from racing.physics import CarParams
from racing.rewards import RewardConfig

MAX_START_JITTER = 1.0
"""Largest ``start_jitter`` [m]: grid slots are 7 m apart and cars 4.5 m long."""


def check_order(name: str, value: Any, n: int, slots: int) -> np.ndarray:
    """``value`` as ``n`` distinct slot indices in ``range(slots)``, or a :class:`ConfigError` naming it."""
    try:
        order = np.asarray(value)
        ok = order.shape == (n,) and np.issubdtype(order.dtype, np.integer) and len(set(order.tolist())) == n
        ok = ok and bool(((order >= 0) & (order < slots)).all())
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise ConfigError(
            f"reset option {name}={value!r} must be {n} distinct slot indices in 0..{slots - 1}, one per car"
        )
    return order.astype(np.int64)


@dataclass(frozen=True)
class RaceConfig:
    """Every setting of a race. Pass them as keyword arguments of :func:`parallel_env`.

    Attributes:
        track: a shipped track's name (:data:`racing.catalogue.TRACKS`: ``"oval"``,
            ``"circuit"``, ...), a path to a track JSON file, or a loaded
            :class:`racing.track.Track` (e.g. :func:`racing.generate_track`'s).
        observation: the observation version, ``"v0"`` (the published models') or
            ``"v1"`` (track-agnostic: the road's curvature ahead instead of the pose in
            the start line's frame); tables in :mod:`racing.observation`.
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

    track: Any = "oval"
    observation: str = "v0"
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
        if (
            not isinstance(cfg.start_jitter, int | float)
            or isinstance(cfg.start_jitter, bool)
            or not 0.0 <= cfg.start_jitter <= MAX_START_JITTER
        ):
            raise ConfigError(f"start_jitter must be a number in [0, {MAX_START_JITTER}] m, got {cfg.start_jitter!r}")
        if cfg.observation not in OBSERVATIONS:
            raise ConfigError(f"observation must be one of {list(OBSERVATIONS)}, got {cfg.observation!r}")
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


@njit(cache=True)
def _clipped(stacked):  # noqa: ANN001, ANN202
    """Actions of shape (k, 2) as float64 rows ``steer, throttle`` clipped to [-1, 1], and whether all were finite."""
    out = np.empty((2, stacked.shape[0]))
    for i in range(stacked.shape[0]):
        for j in range(2):
            v = float(stacked[i, j])
            if not math.isfinite(v):
                return out, False
            out[j, i] = min(max(v, -1.0), 1.0)
    return out, True


def check_actions(
    actions: dict[str, Any], agents: list[str], index: dict[str, int], n: int
) -> tuple[np.ndarray, np.ndarray]:
    """``(steer, throttle)`` per car from one action per live agent (``agents``), each checked and clipped.

    Raises:
        InvalidActionError: an action for a parked or unknown agent, a live agent without
            one, or a bad action (:func:`check_action`); the message names the agent.
    """
    if len(actions) == len(agents):  # the usual case, one array per live agent: checked and clipped at once
        try:
            stacked = np.array([actions[a] for a in agents])
        except (KeyError, TypeError, ValueError):  # a live agent without an action, or ragged ones: checked below
            stacked = None
        if stacked is not None and stacked.dtype.char in "fd" and stacked.shape == (len(agents), 2):
            clipped, finite = _clipped(stacked)
            if finite:
                if len(agents) == n:
                    return clipped[0], clipped[1]
                steer, throttle = np.zeros(n), np.zeros(n)
                cars = [index[a] for a in agents]
                steer[cars], throttle[cars] = clipped
                return steer, throttle
    steer, throttle = [0.0] * n, [0.0] * n
    live = set(agents)
    for agent, action in actions.items():
        if agent not in live:
            known = "has finished and is parked" if agent in index else "is not an agent of this race"
            raise InvalidActionError(
                f"action for {agent!r} with value {action!r}: {agent!r} {known}; live agents: {agents}"
            )
        steer[index[agent]], throttle[index[agent]] = check_action(agent, action)
    if len(actions) != len(live):  # every key is a live agent, so only then is one missing
        missing = live - set(actions)
        raise InvalidActionError(
            f"no action for live agent(s) {sorted(missing)}; send one action per agent in env.agents"
        )
    return np.array(steer), np.array(throttle)


def checked_track(track: Any, num_agents: int) -> Any:
    """``track`` loaded (:func:`racing.track.load_track`), refused if it has fewer grid or pit slots than cars.

    Raises:
        ConfigError: an unknown track, or too few slots.
    """
    from racing.track import load_track

    loaded = load_track(track)
    slots = min(len(loaded.grid_slots), len(loaded.pit_slots))
    if num_agents > slots:
        raise ConfigError(f"num_agents={num_agents} but track {loaded.name!r} has {slots} grid/pit slots")
    return loaded
