"""Scripted drivers of the near-accident family: two modes, their random and rule-based switchers.

Both modes drive the seed's time-to-collision law over a list of predicted hazard
windows (:func:`nearaccident.experts.ttc_law`, the one mode law of every scenario) and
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
of going and it could no longer stop ``ego_stop_buffer`` (2 m) before the zone) goes only if
every window clears with ``COMMIT_MARGIN`` along the full-throttle profile; elsewhere
goes if every window clears with its own margin, and brakes fully otherwise, except
that behind a hidden road (phantom windows only) it creeps on at the speed from which
half braking stops it ``ego_stop_buffer`` before the zone, until it sees the road.

Neither mode reads hidden state: only the observation, decoded once per step into a
:class:`View` (:func:`view`; the switchers and the expert data pass it on), and the
scenario's config (:func:`nearaccident.family.config.env_config`). The switchers are
:class:`nearaccident.experts.ModeSwitchingAgent` s, as the seed's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from benchmarks.errors import ConfigError
from nearaccident.experts import COMMIT_MARGIN, CONFLICT_HALF_WIDTH, ModeSwitchingAgent, travel_time, ttc_law
from nearaccident.family.config import env_config
from nearaccident.family.observation import ADO_X, ADO_Y, EGO_D, EGO_V, VIS, ado_acceleration, ado_along, frames
from nearaccident.family.occlusion import box_corners, boxes_visible, polygon_edges
from nearaccident.family.routes import geometry
from nearaccident.scenario import StraightPath

MODES: tuple[str, ...] = ("timid", "aggressive")
"""The family's two driving modes, in index order (H-ReIL uses two)."""


YIELD_BELIEF = 1.2  # aggressive believes an ado yields if it can stop braking <= 1.2 x ado_yield_decel
BRAKING = -2.0  # [m/s^2]: an ado decelerating harder than this has shown it yields
STOPPED = 0.5  # [m/s]: an ado slower than this before its line is waiting
CREEP_DECEL = 0.5  # behind a hidden road, keep able to stop at this share of full braking
HISTORY_DT_FRAMES = 4  # frames used for the acceleration estimate
HEADWAY_S = 0.5  # [s] aggressive's time gap to a lead it has not seen braking
FOLLOW_BUFFER = 1.0  # [m] bumper gap aggressive keeps when stopped behind a lead
FOLLOW_BUFFER_TIMID = 2.5  # [m] timid's
CLEAR_SHARE = 0.55  # a swerving ado is out of the ego's lane after this share of its swerve (shift <= 1.8 m of 4)
HEAD_ON_BUFFER = 1.0  # [m] extra gap kept to a wrong-way ado's clearing point
NEAR_LEAD_S = 1.5  # [s] switch-rule: a lead this close (in time) to where it could start braking is near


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
        geo = geometry(config)
        self.geometry = geo
        self.kind = geo.kind
        self.crossing = geo.reference
        self.ado_dir = ado.direction
        self.ado_left = geo.line.left
        self.ego_dir = ego.direction
        self.ego_zone = geo.ego_zone
        self.ado_zone = geo.ado_zone
        self.accel = float(config["throttle_accel"])
        self.max_speed = float(config["ego_speed_range"][1])
        self.dt = 1.0 / config["policy_frequency"]
        self.stop_buffer = float(config["ego_stop_buffer"])  # [m] the modes plan to stop this far before the zone
        self.stop_at = -float(config["ado_stop_distance"])
        self.yield_decel = float(config["ado_yield_decel"])
        self.ado_top_speed = float(config["ado_speed_range"][1])
        self.edges = polygon_edges(config["occluders"])
        # lead: where a halting lead can stop; head-on: the wrong-way lane and the latest swerve.
        self.halt_decel = float(config["ado_halt_decel"])
        self.halt_range = tuple(float(x) for x in config["ado_halt_at"])
        self.lane_offset = float(config["ado_lane_offset"])
        self.lane_centre = float((geo.line.position(0.0) - geo.reference) @ geo.line.left)  # ado lane, on its left axis
        self.latest_swerve = -float(config["ado_swerve_late_at"][0])  # largest a at which a swerve can start
        self.swerve_length = float(config["ado_swerve_length"])
        # Candidate phantom positions: the ado's road before the zone, nearest first.
        w_lo = geo.ado_zone[0] if geo.ado_zone is not None else -CONFLICT_HALF_WIDTH
        self._phantom_a = np.arange(w_lo - 1.0, -float(config["sensor_range"]), -1.0)
        centres = geo.line.position(self._phantom_a)
        corner = box_corners(np.zeros(2), ado.heading, 5.0, 2.0)
        self._phantom_corners = centres[:, None, :] + corner[None, :, :]

    def eye(self, ego_distance: float) -> np.ndarray:
        """The ego's position [m] at ``ego_distance`` before the reference point, on its route."""
        if self.geometry.straight:
            return self.crossing + ego_distance * -self.ego_dir
        return self.geometry.route.pose(self.geometry.s_ref - ego_distance)[0]

    def phantom(self, ego_distance: float) -> float | None:
        """``a`` of the nearest point of the ado's road the ego cannot see (``None``: all visible)."""
        if self.edges.shape[0] == 0:
            return None
        hidden = ~boxes_visible(self.eye(ego_distance), self._phantom_corners, self.edges)
        if not hidden.any():
            return None
        return float(self._phantom_a[int(np.argmax(hidden))])


def _window(
    a: float, v: float, zone: tuple[float, float] = (-CONFLICT_HALF_WIDTH, CONFLICT_HALF_WIDTH)
) -> tuple[float, float] | None:
    """Times [s] a constant-speed ado enters and leaves its ``zone`` ``(w_lo, w_hi)``, ``None`` if it never does."""
    lo, hi = zone
    if a > hi:
        return None
    if v <= 1e-6:
        return (-math.inf, math.inf) if a >= lo else None
    return (lo - a) / v, (hi - a) / v


@dataclass(frozen=True)
class View:
    """One family observation, decoded once per step for a scene: what the modes, ``switch-rule`` and the
    expert data read (:func:`view`).

    Attributes:
        frames: ``(history, 7)`` frames in SI units, newest first (:func:`.observation.frames`).
        d, v: the ego's distance before the reference point [m] and its speed [m/s], newest frame.
        visible: ``(history,)`` whether the ado was seen in each frame (1 or 0).
        a, va: ``(history,)`` the ado's signed distance past the crossing centre [m] and speed [m/s] along its lane.
        shift: ``(history,)`` its sideways shift from its lane centre [m].
    """

    frames: np.ndarray
    d: float
    v: float
    visible: np.ndarray
    a: np.ndarray
    va: np.ndarray
    shift: np.ndarray


def view(obs: Any, scene: Scene) -> View:
    """The :class:`View` of observation ``obs`` in ``scene`` (``obs`` itself if it is one)."""
    if isinstance(obs, View):
        return obs
    f = frames(obs)
    a, va = ado_along(f, scene.ado_dir)
    shift = f[:, ADO_X] * scene.ado_left[0] + f[:, ADO_Y] * scene.ado_left[1] - scene.lane_centre
    return View(f, f[0, EGO_D], f[0, EGO_V], f[:, VIS], a, va, shift)


def hazards(w: View, scene: Scene, believes_hazards: bool) -> tuple[list[tuple[float, float]], bool]:
    """The zone windows a mode predicts from one observation, and whether they are all phantoms."""
    windows: list[tuple[float, float]] = []
    if w.visible[0] > 0.5:
        a, v = w.a[0], max(w.va[0], 0.0)
        if a < scene.stop_at + 1.0 and v < STOPPED:
            return [], False  # waiting at its line
        if believes_hazards:
            window = _window(a, v, scene.ado_zone)
        else:
            to_stop = scene.stop_at - a
            can_yield = to_stop > 0 and v * v / (2 * to_stop) <= YIELD_BELIEF * scene.yield_decel
            window = None if can_yield else _window(a, v, scene.ado_zone)
        if window is not None:
            windows.append(window)
        return windows, False
    if believes_hazards:
        a = scene.phantom(w.d)
        if a is not None:
            windows.append(_window(a, scene.ado_top_speed, scene.ado_zone))
    return windows, True


def swerving(w: View, scene: Scene) -> bool:
    """A visible wrong-way ado has started back into its lane (shift down by 1 m, newest two frames)."""
    return bool(w.visible[0] > 0.5 and w.visible[1] > 0.5 and w.shift[:2].mean() < scene.lane_offset - 1.0)


def head_on_zone(w: View, scene: Scene, believes_hazards: bool) -> tuple[float, float] | None:
    """A wrong-way ado's blocked stretch of the ego's route: ``(z_lo, t_clear)``, or ``None`` if it is no hazard.

    Until the ado is out of the ego's lane (its shift below ``lane_offset - W - 0.3`` m, at
    ``CLEAR_SHARE`` of its swerve) the ego's centre must stay behind ``z_lo`` (past the
    reference point) = where the ado then is, less a car length. Timid believes the swerve
    starts at the latest point the config allows; aggressive that it starts now.
    """
    if w.visible[0] < 0.5 or swerving(w, scene):
        return None
    a, v = w.a[0], max(w.va[0], 0.1)
    e = -w.d
    if -a < e:  # it has passed the ego
        return None
    start = max(scene.latest_swerve, a) if believes_hazards else a
    a_clear = start + CLEAR_SHARE * scene.swerve_length
    return -a_clear - 5.0 - HEAD_ON_BUFFER, (a_clear - a) / v


def follow_throttle(w: View, mode: str, scene: Scene) -> float:
    """Car following behind a lead ado (``lead`` scenarios): the speed from which the ego can still stop behind it.

    Timid believes the lead may brake at ``ado_halt_decel`` at any moment; aggressive
    keeps a ``HEADWAY_S`` time gap to a lead it has not seen braking, and once it sees it
    braking predicts its stop from the observed deceleration.
    """
    p = MODE_PARAMS[mode]
    d, v = w.d, w.v
    a_max, dt = scene.accel, scene.dt
    cruise = min(p.cruise_speed, scene.max_speed)
    target = cruise
    if w.visible[0] > 0.5:
        a_l, v_l = w.a[0], max(w.va[0], 0.0)
        gap = a_l - (-d) - 5.0 - (FOLLOW_BUFFER_TIMID if p.believes_hazards else FOLLOW_BUFFER)
        if p.believes_hazards:
            room = gap + v_l * v_l / (2.0 * scene.halt_decel)
        else:
            n = HISTORY_DT_FRAMES + 1
            acc = ado_acceleration(w.va[:n], w.visible[:n], dt)
            if acc < BRAKING or v_l < STOPPED:
                room = gap + v_l * v_l / (2.0 * max(-acc, 1.0))
            else:
                room = math.inf
                target = min(target, max(gap, 0.0) / HEADWAY_S)
        if room < math.inf:
            tau = dt
            v_safe = -a_max * tau + math.sqrt(max((a_max * tau) ** 2 + 2.0 * a_max * max(room, 0.0), 0.0))
            target = min(target, v_safe)
    return float(np.clip((target - v) / (a_max * dt), -1.0, 1.0))


def mode_throttle(obs: Any, mode: str, scene: Scene) -> float:
    """The throttle in [-1, 1] of ``mode`` ("timid" or "aggressive") at ``obs`` (an observation or its :class:`View`)."""
    w = view(obs, scene)
    if scene.kind == "lead":
        return follow_throttle(w, mode, scene)
    p = MODE_PARAMS[mode]
    d, v = w.d, w.v
    a_max, dt = scene.accel, scene.dt
    cruise = min(p.cruise_speed, scene.max_speed)
    go = float(np.clip((cruise - v) / (a_max * dt), -1.0, 1.0))
    if scene.kind == "head_on":
        zone = head_on_zone(w, scene, p.believes_hazards)
        if zone is None:
            return go
        z_lo, z_hi = zone[0], math.inf
        windows, phantom = [(-math.inf, zone[1])], False
    else:
        windows, phantom = hazards(w, scene, p.believes_hazards)
        z_lo, z_hi = scene.ego_zone
    to_entry = d + z_lo
    u = ttc_law(
        v,
        to_entry,
        to_entry,
        d + z_hi,
        windows,
        go=go,
        cruise=cruise,
        margin=p.margin,
        accel=a_max,
        max_speed=scene.max_speed,
        dt=dt,
        stop_buffer=scene.stop_buffer,
        # committed: clear a crossing fast; in a wrong-way car's path there is nothing to clear, so brake.
        committed=-1.0 if scene.kind == "head_on" else 1.0,
    )
    if u is not None:
        return u
    if phantom:
        # Nobody seen, but the road is hidden: creep on, able to stop at half braking.
        creep = math.sqrt(max(0.0, 2.0 * CREEP_DECEL * a_max * (to_entry - scene.stop_buffer)))
        return float(np.clip((min(creep, cruise) - v) / (a_max * dt), -1.0, 1.0))
    return -1.0


def _scene(env_id: str | None, config: dict[str, Any] | None) -> Scene:
    if config is None:
        if env_id is None:
            raise ConfigError("a family agent needs env_id (a registered family scenario) or its config")
        config = env_config(env_id)
    return Scene(config)


class _Switcher(ModeSwitchingAgent):
    """A family mode chosen every ``interval`` steps (:class:`nearaccident.experts.ModeSwitchingAgent`), driven
    by :func:`mode_throttle`; ``predict`` also starts an episode at ``episode_start``."""

    def __init__(self, env_id: str | None = None, config: dict[str, Any] | None = None, interval: int = 1) -> None:
        self.scene = _scene(env_id, config)
        super().__init__(interval, MODES)

    def predict(
        self, observation: Any, state: Any = None, episode_start: np.ndarray | None = None, deterministic: bool = True
    ) -> tuple[np.ndarray, Any]:
        """Return the throttle as a ``(1,)`` float32 array."""
        if episode_start is not None and bool(np.asarray(episode_start).reshape(-1)[0]):
            self.reset()
        return super().predict(view(observation, self.scene), state, episode_start, deterministic)

    def throttle(self, observation: Any, mode: int) -> float:
        """The throttle of family mode ``mode`` (an index of :data:`MODES`)."""
        return mode_throttle(observation, MODES[mode], self.scene)


class ModeExpert:
    """One mode held for the whole episode (``expert-timid``, ``expert-aggressive``)."""

    def __init__(self, mode: str, env_id: str | None = None, config: dict[str, Any] | None = None) -> None:
        if mode not in MODES:
            raise ConfigError(f"unknown mode {mode!r}; use one of {MODES}")
        self.mode = mode
        self.scene = _scene(env_id, config)

    def reset(self) -> None:
        """Start an episode (nothing to forget)."""

    def predict(
        self, observation: Any, state: Any = None, episode_start: np.ndarray | None = None, deterministic: bool = True
    ) -> tuple[np.ndarray, Any]:
        """Return the mode's throttle as a ``(1,)`` float32 array."""
        return np.array([mode_throttle(observation, self.mode, self.scene)], dtype=np.float32), state


class RandomSwitch(_Switcher):
    """H-ReIL's Random baseline: a uniformly random mode every 0.5 s (``expert-switch``)."""

    def __init__(self, env_id: str | None = None, config: dict[str, Any] | None = None, seed: int = 0) -> None:
        self.rng = np.random.default_rng(seed)
        scene = _scene(env_id, config)
        super().__init__(config=scene.config, interval=max(1, round(0.5 / scene.dt)))

    def choose_mode(self, observation: Any, deterministic: bool) -> int:
        return int(self.rng.integers(len(MODES)))


class SwitchRule(_Switcher):
    """``switch-rule``: aggressive, except timid while an unresolved hazard is near (observation only).

    A hazard is unresolved while a visible ado before the crossing has neither stopped
    nor been seen braking (speed slope below -2 m/s^2 over the last 5 frames), or while
    part of the ado's road is hidden, no ado is in sight, and a car at the nearest
    hidden point at the top ado speed could reach the zone before the ego, at full
    throttle, has left it with ``COMMIT_MARGIN`` to spare. It is near when another
    ``NEAR_S`` of driving on would take the ego past the point where full braking
    still stops it ``ego_stop_buffer`` + 3 m before the zone. Re-decided every step.
    """

    NEAR_S = 0.6  # [s]

    def choose_mode(self, observation: Any, deterministic: bool) -> int:
        scene = self.scene
        w = view(observation, scene)
        if scene.kind == "lead":
            return MODES.index("timid" if self._lead_near(w) else "aggressive")
        d, v = w.d, w.v
        if scene.kind == "head_on":
            zone = head_on_zone(w, scene, believes_hazards=True)
            if zone is None:
                return MODES.index("aggressive")
            z_lo, z_hi = zone[0], math.inf
        else:
            z_lo, z_hi = scene.ego_zone
        near = d + z_lo - scene.stop_buffer <= v * v / (2 * scene.accel) + v * self.NEAR_S + 3.0
        if not near or d < -z_hi:
            return MODES.index("aggressive")
        if scene.kind == "head_on":
            return MODES.index("timid")  # an un-swerved wrong-way car, near
        w_lo, w_hi = scene.ado_zone
        if w.visible[0] > 0.5:
            n = HISTORY_DT_FRAMES + 1
            acc = ado_acceleration(w.va[:n], w.visible[:n], scene.dt)
            resolved = w.a[0] > w_hi or w.va[0] < STOPPED or acc < BRAKING
        else:
            a = scene.phantom(d)
            t_out = travel_time(d + z_hi, v, scene.max_speed, scene.accel)
            resolved = a is None or t_out + COMMIT_MARGIN <= (w_lo - a) / scene.ado_top_speed
        return MODES.index("aggressive" if resolved else "timid")

    def _lead_near(self, w: View) -> bool:
        """A lead that could still halt ahead is within ``NEAR_LEAD_S`` of where it could start braking."""
        if w.visible[0] < 0.5:
            return False
        a, v = w.a[0], max(w.va[0], 0.0)
        lo, hi = self.scene.halt_range
        if a > hi + 1.0:
            return False  # past every point where it could halt
        brake_from = lo - v * v / (2.0 * self.scene.halt_decel)
        return a >= brake_from - v * NEAR_LEAD_S
