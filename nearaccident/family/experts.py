"""Scripted drivers of the near-accident family: two modes, their random and rule-based switchers.

Both modes drive one time-to-collision law (the seed's ``"ttc"`` law of
:mod:`nearaccident.experts`, generalised to a list of predicted hazard windows) and
differ in what they *believe* about what they cannot see, as H-ReIL's modes do:

- **timid** acts as if every hidden hazard were real. A visible ado will run at its
  observed speed unless it has stopped. An occluded stretch of the ado's road holds a
  "phantom" car at its nearest hidden point, driving at the scenario's top ado speed.
  Margin 2 s, cruise 10 m/s.
- **aggressive** acts as if none were. A visible ado that could still stop at its
  line braking no harder than ``ado_yield_decel`` (x 1.2) will; occluded road is
  empty. It reacts only to what it sees, within its 0.5 s margin. Cruise 20 m/s.

Each step, with ``to_entry`` the ego's distance to the conflict zone (``R`` = 4 m
around the crossing centre, as the seed's experts), a mode: goes (tracks its cruise
speed) if no hazard window is predicted; applies full throttle once committed
(inside the zone or unable to stop before it); at the decision point (one more step
of going and it could no longer stop ``STOP_BUFFER`` before the zone) goes only if
every window clears with ``COMMIT_MARGIN`` along the full-throttle profile; elsewhere
goes if every window clears with its own margin, and brakes fully otherwise, except
that behind a hidden road (phantom windows only) it creeps on at the speed from which
half braking stops it ``STOP_BUFFER`` before the zone, until it sees the road.

Neither mode reads hidden state: only the observation (:mod:`.observation`) and the
scenario's config (:func:`nearaccident.family.config.env_config`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from benchmarks.errors import ConfigError
from nearaccident.experts import CONFLICT_HALF_WIDTH, travel_time
from nearaccident.family.config import env_config
from nearaccident.family.observation import EGO_D, EGO_V, VIS, ado_acceleration, ado_along, frames
from nearaccident.family.occlusion import box_corners, boxes_visible, polygon_edges
from nearaccident.scenario import StraightPath, crossing_point

MODES: tuple[str, ...] = ("timid", "aggressive")
"""The family's two driving modes, in index order (H-ReIL uses two)."""

COMMIT_MARGIN = 0.25  # [s] at the decision point, every mode alike
STOP_BUFFER = 2.0  # [m] the modes plan to stop this far before the zone
YIELD_BELIEF = 1.2  # aggressive believes an ado yields if it can stop braking <= 1.2 x ado_yield_decel
BRAKING = -2.0  # [m/s^2]: an ado decelerating harder than this has shown it yields
STOPPED = 0.5  # [m/s]: an ado slower than this before its line is waiting
CREEP_DECEL = 0.5  # behind a hidden road, keep able to stop at this share of full braking
HISTORY_DT_FRAMES = 4  # frames used for the acceleration estimate


@dataclass(frozen=True)
class Mode:
    """One driving mode.

    Attributes:
        margin: TTC safe margin [s] between the ego's and a hazard's zone windows.
        cruise_speed: speed it drives at when it goes [m/s].
        believes_hazards: timid's belief (hidden hazards are real) or aggressive's (they are not).
    """

    margin: float
    cruise_speed: float
    believes_hazards: bool


MODE_PARAMS: dict[str, Mode] = {
    "timid": Mode(margin=2.0, cruise_speed=10.0, believes_hazards=True),
    "aggressive": Mode(margin=0.5, cruise_speed=20.0, believes_hazards=False),
}


class Scene:
    """What a family agent knows from the scenario's config: geometry, limits, the phantom's road."""

    def __init__(self, config: dict[str, Any]) -> None:
        self.config = config
        ego, ado = (
            StraightPath.from_approach(config["ego_approach"]),
            StraightPath.from_approach(config["ado_approach"]),
        )
        self.crossing = crossing_point(ego, ado)
        self.ado_dir = ado.direction
        self.ego_dir = ego.direction
        self.accel = float(config["throttle_accel"])
        self.max_speed = float(config["ego_speed_range"][1])
        self.dt = 1.0 / config["policy_frequency"]
        self.stop_at = -float(config["ado_stop_distance"])
        self.yield_decel = float(config["ado_yield_decel"])
        self.ado_top_speed = float(config["ado_speed_range"][1])
        self.edges = polygon_edges(config["occluders"])
        # Candidate phantom positions: the ado's road before the zone, nearest first.
        self._phantom_a = -np.arange(CONFLICT_HALF_WIDTH + 1.0, float(config["sensor_range"]), 1.0)
        centres = self.crossing + self._phantom_a[:, None] * self.ado_dir
        corner = box_corners(np.zeros(2), ado.heading, 5.0, 2.0)
        self._phantom_corners = centres[:, None, :] + corner[None, :, :]

    def phantom(self, ego_distance: float) -> float | None:
        """``a`` of the nearest point of the ado's road the ego cannot see (``None``: all visible)."""
        if self.edges.shape[0] == 0:
            return None
        eye = self.crossing + ego_distance * -self.ego_dir
        hidden = ~boxes_visible(eye, self._phantom_corners, self.edges)
        if not hidden.any():
            return None
        return float(self._phantom_a[int(np.argmax(hidden))])


def _window(a: float, v: float, r: float = CONFLICT_HALF_WIDTH) -> tuple[float, float] | None:
    """Times [s] a constant-speed ado enters and leaves the zone, ``None`` if it never does."""
    if a > r:
        return None
    if v <= 1e-6:
        return (-math.inf, math.inf) if a >= -r else None
    return (-r - a) / v, (r - a) / v


def hazards(obs: Any, scene: Scene, believes_hazards: bool) -> tuple[list[tuple[float, float]], bool]:
    """The zone windows a mode predicts from one observation, and whether they are all phantoms."""
    f = frames(obs)
    windows: list[tuple[float, float]] = []
    if f[0, VIS] > 0.5:
        a_hist, v_hist = ado_along(f, scene.ado_dir)
        a, v = a_hist[0], max(v_hist[0], 0.0)
        if a < scene.stop_at + 1.0 and v < STOPPED:
            return [], False  # waiting at its line
        if believes_hazards:
            w = _window(a, v)
        else:
            to_stop = scene.stop_at - a
            can_yield = to_stop > 0 and v * v / (2 * to_stop) <= YIELD_BELIEF * scene.yield_decel
            w = None if can_yield else _window(a, v)
        if w is not None:
            windows.append(w)
        return windows, False
    if believes_hazards:
        a = scene.phantom(f[0, EGO_D])
        if a is not None:
            windows.append(_window(a, scene.ado_top_speed))
    return windows, True


def mode_throttle(obs: Any, mode: str, scene: Scene) -> float:
    """The throttle in [-1, 1] of ``mode`` ("timid" or "aggressive") at ``obs``."""
    p = MODE_PARAMS[mode]
    f = frames(obs)
    d, v = f[0, EGO_D], f[0, EGO_V]
    r, a_max, dt = CONFLICT_HALF_WIDTH, scene.accel, scene.dt
    cruise = min(p.cruise_speed, scene.max_speed)
    go = float(np.clip((cruise - v) / (a_max * dt), -1.0, 1.0))
    windows, phantom = hazards(obs, scene, p.believes_hazards)
    if not windows:
        return go
    to_entry = d - r
    if to_entry <= 0.0 or v * v / (2.0 * a_max) >= to_entry:
        return 1.0  # committed: clear the zone fast
    v_next = min(v + a_max * dt, scene.max_speed)

    def clear(speed: float, margin: float) -> bool:
        t_in = travel_time(to_entry, v, speed, a_max)
        t_out = travel_time(d + r, v, speed, a_max)
        return all(t_out + margin <= w_in or t_in >= w_out + margin for w_in, w_out in windows)

    if to_entry - STOP_BUFFER <= 0.5 * (v + v_next) * dt + v_next * v_next / (2.0 * a_max):
        return 1.0 if clear(scene.max_speed, COMMIT_MARGIN) else -1.0  # decision point
    if clear(cruise, p.margin):
        return go
    if phantom:
        # Nobody seen, but the road is hidden: creep on, able to stop at half braking.
        creep = math.sqrt(max(0.0, 2.0 * CREEP_DECEL * a_max * (to_entry - STOP_BUFFER)))
        return float(np.clip((min(creep, cruise) - v) / (a_max * dt), -1.0, 1.0))
    return -1.0


class _FamilyAgent:
    """Base of the family's scripted agents: the scene from the env's config, SB3-shaped ``predict``."""

    def __init__(self, env_id: str | None = None, config: dict[str, Any] | None = None) -> None:
        if config is None:
            if env_id is None:
                raise ConfigError("a family agent needs env_id (a registered family scenario) or its config")
            config = env_config(env_id)
        self.scene = Scene(config)
        self.reset()

    def reset(self) -> None:
        """Start an episode."""

    def throttle(self, observation: Any) -> float:
        raise NotImplementedError

    def predict(
        self, observation: Any, state: Any = None, episode_start: np.ndarray | None = None, deterministic: bool = True
    ) -> tuple[np.ndarray, Any]:
        """Return the throttle as a ``(1,)`` float32 array."""
        if episode_start is not None and bool(np.asarray(episode_start).reshape(-1)[0]):
            self.reset()
        return np.array([self.throttle(observation)], dtype=np.float32), state


class ModeExpert(_FamilyAgent):
    """One mode held for the whole episode (``expert-timid``, ``expert-aggressive``)."""

    def __init__(self, mode: str, env_id: str | None = None, config: dict[str, Any] | None = None) -> None:
        if mode not in MODES:
            raise ConfigError(f"unknown mode {mode!r}; use one of {MODES}")
        self.mode = mode
        super().__init__(env_id, config)

    def throttle(self, observation: Any) -> float:
        return mode_throttle(observation, self.mode, self.scene)


class _Switcher(_FamilyAgent):
    """A mode chosen every ``interval`` steps; reports ``mode_share_<mode>``."""

    interval = 1

    def reset(self) -> None:
        self._t = 0
        self._mode = 0
        self._counts = np.zeros(len(MODES), dtype=np.int64)

    def choose(self, observation: Any) -> int:
        raise NotImplementedError

    def throttle(self, observation: Any) -> float:
        if self._t % self.interval == 0:
            self._mode = self.choose(observation)
        self._t += 1
        self._counts[self._mode] += 1
        return mode_throttle(observation, MODES[self._mode], self.scene)

    def episode_metrics(self) -> dict[str, float]:
        """Share of steps driven in each mode this episode."""
        total = max(int(self._counts.sum()), 1)
        return {f"mode_share_{m}": float(self._counts[i]) / total for i, m in enumerate(MODES)}


class RandomSwitch(_Switcher):
    """H-ReIL's Random baseline: a uniformly random mode every 0.5 s (``expert-switch``)."""

    def __init__(self, env_id: str | None = None, config: dict[str, Any] | None = None, seed: int = 0) -> None:
        self.rng = np.random.default_rng(seed)
        super().__init__(env_id, config)
        self.interval = max(1, round(0.5 / self.scene.dt))

    def choose(self, observation: Any) -> int:
        return int(self.rng.integers(len(MODES)))


class SwitchRule(_Switcher):
    """``switch-rule``: aggressive, except timid while an unresolved hazard is near (observation only).

    A hazard is unresolved while a visible ado before the crossing has neither stopped
    nor been seen braking (speed slope below -2 m/s^2 over the last 5 frames), or while
    part of the ado's road is hidden, no ado is in sight, and a car at the nearest
    hidden point at the top ado speed could reach the zone before the ego, at full
    throttle, has left it with ``COMMIT_MARGIN`` to spare. It is near when another
    ``NEAR_S`` of driving on would take the ego past the point where full braking
    still stops it ``STOP_BUFFER`` + 3 m before the zone. Re-decided every step.
    """

    NEAR_S = 0.6  # [s]

    def choose(self, observation: Any) -> int:
        f = frames(observation)
        d, v = f[0, EGO_D], f[0, EGO_V]
        scene, r = self.scene, CONFLICT_HALF_WIDTH
        near = d - r - STOP_BUFFER <= v * v / (2 * scene.accel) + v * self.NEAR_S + 3.0
        if not near or d < -r:
            return MODES.index("aggressive")
        if f[0, VIS] > 0.5:
            a_hist, v_hist = ado_along(f, scene.ado_dir)
            n = HISTORY_DT_FRAMES + 1
            acc = ado_acceleration(v_hist[:n], f[:n, VIS], scene.dt)
            resolved = a_hist[0] > r or v_hist[0] < STOPPED or acc < BRAKING
        else:
            a = scene.phantom(d)
            t_out = travel_time(d + r, v, scene.max_speed, scene.accel)
            resolved = a is None or t_out + COMMIT_MARGIN <= (-r - a) / scene.ado_top_speed
        return MODES.index("aggressive" if resolved else "timid")
