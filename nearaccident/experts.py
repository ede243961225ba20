"""Scripted expert drivers of the near-accident crossing, one per driving mode.

The seed report describes a time-to-collision (TTC) expert with safe margins of
4 s, 2 s and 1 s for its timid, normal and aggressive modes, but does not give its
throttle law; its code ships a distance-based expert instead (docs/provenance.md,
"Near-accident report's code"). This module provides three rules:

- ``"ttc"`` (the default, used for demonstrations): a sound TTC law, below.
- ``"seed-ttc"``: the report's formula taken literally (centre TTCs at the current
  speed, brake while ``|ttc_ego - ttc_ado| < margin``). Kept to measure why it is
  not enough; see docs/nearaccident-agents.md.
- ``"distance"``: the seed code's distance-based expert.

The ``"ttc"`` law
-----------------
Both cars are 5 m x 2 m and drive perpendicular straight paths, so their polygons
can only overlap while *both* are within ``L/2 + W/2 = 3.5`` m of the crossing centre;
highway-env's swept collision test adds one substep of travel (0.5 m at 20 m/s and
40 Hz), so the conflict zone is taken as ``|x| <= R`` around the centre, for both cars,
with ``R`` = 3.5 m plus one substep of the faster car's top speed (4.0 m in the seed
scenario; :func:`nearaccident.scenario.conflict_half_width`). Times are TTCs to the *edges* of that zone:

- ado window ``[ (a_dist - R) / v_ado, (a_dist + R) / v_ado ]`` (constant speed, exact);
- ego window ``[t_in, t_out]``: the times the ego's front reaches ``-R`` and its
  reference point passes ``+R``, predicted along the mode's own *go profile*
  (accelerate at ``throttle_accel`` to the mode's cruise speed, then hold), which is
  exactly what the expert does once it goes.

With the mode's safe margin ``m`` [s], each step the expert:

1. goes if the ado has cleared the zone (``ado past +R``): ado gone;
2. applies full throttle if it is committed: past the zone entry, or unable to stop
   before it at full braking (``v^2 / (2 a_max) >= distance to -R``);
3. at the *decision point* -- one more step of full throttle and it could no longer
   stop ``STOP_BUFFER`` (8 m) before the zone -- applies full throttle if it can cross first or after with
   the common ``COMMIT_MARGIN`` (0.25 s) along the full-throttle profile, and brakes
   otherwise. Every mode decides alike there;
4. elsewhere, goes if it can cross first with its margin (``t_out + m <= ado_in``) or,
   going now, enters after the ado has left with its margin (``t_in >= ado_out + m``);
5. otherwise brakes at full throttle ``-1``.

Going means tracking the cruise speed, ``throttle = clip((v_cruise - v) / (a_max dt), -1, 1)``.
Brake-then-go is the time-optimal shape for yielding (arrive at the zone edge when the
ado leaves, at the highest speed), and condition 4, once true, stays true along the go
profile, so the law never oscillates. No step can carry the ego from the free region
(4-5) past the decision point without stopping being possible, so whatever sequence
of modes drives it -- a random or learned high level included -- the ego either stops
before the zone or enters it with at least ``COMMIT_MARGIN`` to spare; a mode alone
keeps its own margin.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from benchmarks.errors import ConfigError
from nearaccident.env import POS_SCALE, SCENARIO_DEFAULTS, VEL_SCALE
from nearaccident.scenario import conflict_half_width

MODES: tuple[str, ...] = ("timid", "normal", "aggressive")
"""Driving modes, in the index order used by CoIL and the hierarchy (0, 1, 2)."""

RULES: tuple[str, ...] = ("ttc", "seed-ttc", "distance")

COMMIT_MARGIN = 0.25
"""Margin [s] every mode uses at the decision point (see the module docstring); below all mode margins."""

STOP_BUFFER = 8.0
"""[m] The experts plan to stop at least this far before the zone entry, so that a learner
imitating them with softer braking than their -1 still stops before the zone."""

CONFLICT_HALF_WIDTH = conflict_half_width(SCENARIO_DEFAULTS)
"""R [m] of the seed scenario, 4.0: half-width of the conflict zone around the crossing centre
(3.5 m of car geometry plus 0.5 m for highway-env's swept collision test). Other configs
get theirs from :class:`ScenarioConstants`."""


@dataclass(frozen=True)
class ModeParams:
    """Parameters of one driving mode.

    Attributes:
        margin: TTC safe margin [s] between the two cars' conflict-zone windows.
        cruise_speed: speed the mode drives at when it goes [m/s].
        brake: throttle used when yielding, in [-1, 0].
        dist_threshold: ``"distance"`` rule: brake while ``|ado_pos - crossing_pos|`` is below this [m].
        dist_brake: ``"distance"`` rule: throttle used then.
        dist_throttle: ``"distance"`` rule: throttle below ``dist_speed``.
        dist_speed: ``"distance"`` rule: speed cap [m/s].
    """

    margin: float
    cruise_speed: float
    brake: float = -1.0
    dist_threshold: float = 0.0
    dist_brake: float = 0.0
    dist_throttle: float = 0.0
    dist_speed: float = 0.0


MODE_PARAMS: dict[str, ModeParams] = {
    "timid": ModeParams(4.0, 12.0, dist_threshold=30.0, dist_brake=-0.8, dist_throttle=0.3, dist_speed=8.0),
    "normal": ModeParams(2.0, 16.0, dist_threshold=20.0, dist_brake=-0.6, dist_throttle=0.5, dist_speed=12.0),
    "aggressive": ModeParams(0.5, 20.0, dist_threshold=10.0, dist_brake=-0.5, dist_throttle=0.8, dist_speed=15.0),
}
"""Margins: 4 s and 2 s are the report's; aggressive uses 0.5 s instead of the report's 1 s (see
docs/nearaccident-agents.md: with 1 s the fastest mode is 1.24x the oracle, so no mode choice
can meet the 1.25x target). Cruise speeds are ours; the distance rule's numbers are the seed code's."""


def mode_index(mode: str | int) -> int:
    """Index of ``mode`` in :data:`MODES`.

    Raises:
        ConfigError: unknown mode name or index.
    """
    if isinstance(mode, int | np.integer) and not isinstance(mode, bool):
        if 0 <= int(mode) < len(MODES):
            return int(mode)
    elif mode in MODES:
        return MODES.index(mode)
    raise ConfigError(f"unknown mode {mode!r}; use one of {MODES} or an index 0-{len(MODES) - 1}")


def travel_time(distance: float, speed: float, target: float, accel: float) -> float:
    """Time to cover ``distance`` [m] starting at ``speed``, changing speed at ``accel``
    [m/s^2] towards ``target`` [m/s] and holding it there.

    Returns 0 for ``distance <= 0`` and ``inf`` if the car stops first.
    """
    if distance <= 0.0:
        return 0.0
    dv = target - speed
    if abs(dv) < 1e-9:
        return distance / speed if speed > 1e-9 else math.inf
    acc = accel if dv > 0 else -accel
    t_ramp = abs(dv) / accel
    d_ramp = speed * t_ramp + 0.5 * acc * t_ramp**2
    if d_ramp >= distance:
        # Reached during the ramp: solve speed*t + acc t^2 / 2 = distance.
        disc = speed**2 + 2.0 * acc * distance
        if disc < 0.0:
            return math.inf
        return (-speed + math.sqrt(disc)) / acc
    if target <= 1e-9:
        return math.inf
    return t_ramp + (distance - d_ramp) / target


def ado_window(ado_pos: float, ado_speed: float, crossing: float, r: float) -> tuple[float, float]:
    """Times [s] at which the ado enters and leaves the conflict zone (negative: in the past).

    Args:
        ado_pos, ado_speed: the ado's 1-D position [m] and speed [m/s].
        crossing: the crossing centre, 1-D frame [m] (the config's ``crossing_pos``).
        r: the conflict zone's half-width [m] (:attr:`ScenarioConstants.conflict_half_width`).
    """
    past = crossing - ado_pos  # distance past the centre [m]
    if ado_speed <= 1e-9:
        return (-math.inf, math.inf) if abs(past) <= r else (math.inf, math.inf)
    return (-r - past) / ado_speed, (r - past) / ado_speed


def ego_window(
    ego_pos: float, ego_speed: float, cruise: float, accel: float, crossing: float, r: float
) -> tuple[float, float]:
    """Times [s] at which the ego, driving its go profile, enters and leaves the conflict zone.

    ``crossing`` and ``r`` as in :func:`ado_window`; ``cruise`` [m/s] and ``accel``
    [m/s^2] describe the go profile (see :func:`travel_time`).
    """
    past = ego_pos - crossing
    return (
        travel_time(-r - past, ego_speed, cruise, accel),
        travel_time(r - past, ego_speed, cruise, accel),
    )


@dataclass(frozen=True)
class ScenarioConstants:
    """The env constants the experts plan with (defaults: the seed scenario's).

    Build them from the config of the env the expert drives in
    (:meth:`from_config`); :meth:`NearAccidentEnv.bind_agent
    <nearaccident.env.NearAccidentEnv.bind_agent>` does it for the registered agents.

    Attributes:
        crossing_pos: crossing centre, 1-D frame [m].
        throttle_accel: acceleration per unit throttle [m/s^2].
        max_speed: the ego's top speed [m/s].
        dt: policy step [s].
        conflict_half_width: R [m], see the module docstring.
    """

    crossing_pos: float = float(SCENARIO_DEFAULTS["crossing_pos"])
    throttle_accel: float = float(SCENARIO_DEFAULTS["throttle_accel"])
    max_speed: float = float(SCENARIO_DEFAULTS["ego_speed_range"][1])
    dt: float = 1.0 / SCENARIO_DEFAULTS["policy_frequency"]
    conflict_half_width: float = CONFLICT_HALF_WIDTH

    @classmethod
    def from_config(cls, config: dict[str, Any] | None) -> ScenarioConstants:
        """Constants of an env config (missing keys take the defaults)."""
        cfg = {**SCENARIO_DEFAULTS, **(config or {})}
        return cls(
            crossing_pos=float(cfg["crossing_pos"]),
            throttle_accel=float(cfg["throttle_accel"]),
            max_speed=float(cfg["ego_speed_range"][1]),
            dt=1.0 / cfg["policy_frequency"],
            conflict_half_width=conflict_half_width(cfg),
        )


def unpack(obs: Any) -> tuple[float, float, float, float]:
    """``(ego_pos, ego_speed, ado_pos, ado_speed)`` in SI units from a seed observation."""
    o = np.asarray(obs, dtype=np.float64).reshape(-1)
    if o.shape != (4,):
        raise ValueError(f"expected a seed observation of shape (4,), got shape {np.shape(obs)}")
    return o[0] * POS_SCALE, o[1] * VEL_SCALE, o[2] * POS_SCALE, o[3] * VEL_SCALE


def expert_throttle(obs: Any, mode: str | int, rule: str = "ttc", constants: ScenarioConstants | None = None) -> float:
    """The expert's throttle in [-1, 1] for one observation.

    Args:
        obs: seed observation ``[ego_pos/100, ego_vel/20, ado_pos/100, ado_vel/20]``.
        mode: "timid", "normal", "aggressive" or its index.
        rule: "ttc" (sound law, module docstring), "seed-ttc" or "distance".
        constants: env constants; the seed's by default.
    """
    c = constants or ScenarioConstants()
    p = MODE_PARAMS[MODES[mode_index(mode)]]
    ego_pos, v, ado_pos, va = unpack(obs)
    cruise = min(p.cruise_speed, c.max_speed)
    go = float(np.clip((cruise - v) / (c.throttle_accel * c.dt), -1.0, 1.0))
    if rule == "distance":
        if abs(ado_pos - c.crossing_pos) < p.dist_threshold:
            return p.dist_brake
        return p.dist_throttle if v < p.dist_speed else 0.0
    if rule == "seed-ttc":
        ttc_ego = (c.crossing_pos - ego_pos) / max(v, 1e-6)
        ttc_ado = abs(ado_pos - c.crossing_pos) / max(va, 1e-6)
        return p.brake if abs(ttc_ego - ttc_ado) < p.margin else go
    if rule != "ttc":
        raise ConfigError(f"unknown expert rule {rule!r}; use one of {RULES}")
    r = c.conflict_half_width
    ado_in, ado_out = ado_window(ado_pos, va, c.crossing_pos, r)
    past = ego_pos - c.crossing_pos
    u = ttc_law(
        v,
        (c.crossing_pos - r) - ego_pos,
        -r - past,
        r - past,
        [] if ado_out <= 0.0 else [(ado_in, ado_out)],  # 1. the ado has left the conflict zone: none
        go=go,
        cruise=cruise,
        margin=p.margin,
        accel=c.throttle_accel,
        max_speed=c.max_speed,
        dt=c.dt,
        stop_buffer=STOP_BUFFER,
    )
    return p.brake if u is None else u  # 5. yield


def ttc_law(
    v: float,
    to_entry: float,
    d_in: float,
    d_out: float,
    windows: Sequence[tuple[float, float]],
    *,
    go: float,
    cruise: float,
    margin: float,
    accel: float,
    max_speed: float,
    dt: float,
    stop_buffer: float,
    committed: float = 1.0,
) -> float | None:
    """The one TTC mode law of every near-accident scenario, over a list of hazard windows.

    Steps 1-4 of the module docstring: the seed scenario is the one-window case (the ado's
    window until it has left the zone), a family scenario gives a window per predicted hazard
    (:func:`nearaccident.family.experts.mode_throttle`). A window ``(w_in, w_out)`` clears if the
    ego, driving a go profile, leaves the zone ``margin`` before ``w_in`` or enters it ``margin``
    after ``w_out``.

    Args:
        v: the ego's speed [m/s].
        to_entry: its distance to the zone entry [m] (the commitment and decision tests).
        d_in, d_out: the distances its go profile covers to enter and to leave the zone
            [m] (``d_out`` infinite: it never leaves, e.g. a wrong-way car's path).
        windows: the hazards' zone windows [s]; none: go.
        go: the mode's go throttle (tracking ``cruise``).
        cruise, margin: the mode's cruise speed [m/s] and safe margin [s].
        accel, max_speed, dt: throttle acceleration [m/s^2], top speed [m/s], policy step [s].
        stop_buffer: [m] the decision point keeps the ego able to stop this far before the zone.
        committed: the throttle once committed (past the entry, or unable to stop before it).

    Returns:
        The throttle, or ``None`` where the mode yields (5.: the caller's brake).
    """
    if not windows:
        return go
    if to_entry <= 0.0 or v * v / (2.0 * accel) >= to_entry:  # 2. committed
        return committed
    v_next = min(v + accel * dt, max_speed)

    def clear(speed: float, m: float) -> bool:
        t_in = travel_time(d_in, v, speed, accel)
        t_out = travel_time(d_out, v, speed, accel) if d_out < math.inf else math.inf
        return all(t_out + m <= w_in or t_in >= w_out + m for w_in, w_out in windows)

    if to_entry - stop_buffer <= 0.5 * (v + v_next) * dt + v_next * v_next / (2.0 * accel):
        # 3. decision point: one more step of going and it could no longer stop. Every mode
        # decides alike here (full-throttle profile, COMMIT_MARGIN), so no mode switching
        # can bring the ego past this point without a margin.
        return 1.0 if clear(max_speed, COMMIT_MARGIN) else -1.0
    if clear(cruise, margin):  # 4. first / after, with margin
        return go
    return None


class TTCExpert:
    """The TTC expert held in one mode (``rule`` selects the law; see module docs).

    Args:
        mode: "timid", "normal", "aggressive" or its index.
        rule: "ttc", "seed-ttc" or "distance".
        config: the config of the env it drives in (``None``: the seed scenario's);
            :meth:`bind_config` replaces it, as ``evaluate`` does through the env.
    """

    def __init__(self, mode: str | int, rule: str = "ttc", config: dict[str, Any] | None = None) -> None:
        if rule not in RULES:
            raise ConfigError(f"unknown expert rule {rule!r}; use one of {RULES}")
        self.mode = MODES[mode_index(mode)]
        self.rule = rule
        self.bind_config(config)

    def bind_config(self, config: dict[str, Any] | None) -> None:
        """Plan with the constants of env config ``config`` from now on."""
        self.constants = ScenarioConstants.from_config(config)

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Return the expert throttle as a ``(1,)`` float32 array."""
        u = expert_throttle(observation, self.mode, self.rule, self.constants)
        return np.array([u], dtype=np.float32), state


class ModeSwitchingAgent:
    """A throttle agent that picks one of ``modes`` every ``interval`` steps.

    Subclasses say how a mode is chosen (:meth:`choose_mode`) and driven
    (:meth:`throttle`); this class keeps the schedule and the per-episode mode counts,
    reported as ``mode_share_<mode>`` by :meth:`episode_metrics`. Every near-accident
    switcher is one: the seed's (:class:`ExpertSwitch`, the hierarchies of
    :mod:`nearaccident.hierarchy`) and the family's (:mod:`nearaccident.family.experts`).

    Args:
        interval: env steps per mode decision.
        modes: the mode names, in index order (default: the seed's :data:`MODES`).
    """

    def __init__(self, interval: int = 1, modes: tuple[str, ...] = MODES) -> None:
        if isinstance(interval, bool) or not isinstance(interval, int | np.integer) or interval < 1:
            raise ConfigError(f"interval must be a positive number of steps, got {interval!r}")
        self.interval = int(interval)
        self.modes = tuple(modes)
        self.reset()

    def choose_mode(self, observation: Any, deterministic: bool) -> int:
        """The mode index for the next ``interval`` steps."""
        raise NotImplementedError

    def throttle(self, observation: Any, mode: int) -> float:
        """The throttle of ``mode`` at ``observation``."""
        raise NotImplementedError

    def reset(self) -> None:
        """Start an episode: forget the step count and mode counts."""
        self._t = 0
        self._mode = 0
        self._counts = np.zeros(len(self.modes), dtype=np.int64)

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Re-choose the mode every ``interval`` steps, then return that mode's throttle as ``(1,)`` float32."""
        if self._t % self.interval == 0:
            self._mode = self.choose_mode(observation, deterministic)
        self._t += 1
        self._counts[self._mode] += 1
        return np.array([self.throttle(observation, self._mode)], dtype=np.float32), state

    def episode_metrics(self) -> dict[str, float]:
        """Share of env steps driven in each mode this episode (``mode_share_<mode>``)."""
        return mode_shares(self._counts, self.modes)


class ExpertSwitch(ModeSwitchingAgent):
    """H-ReIL's Random baseline: a uniformly random expert mode every ``interval`` steps.

    ``config`` and :meth:`bind_config` as in :class:`TTCExpert`.
    """

    def __init__(
        self, seed: int = 0, interval: int = 1, rule: str = "ttc", config: dict[str, Any] | None = None
    ) -> None:
        self.rng = np.random.default_rng(seed)
        self.rule = rule
        self.bind_config(config)
        super().__init__(interval)

    def bind_config(self, config: dict[str, Any] | None) -> None:
        """Drive the experts with the constants of env config ``config`` from now on."""
        self.constants = ScenarioConstants.from_config(config)

    def choose_mode(self, observation: Any, deterministic: bool) -> int:
        """A uniformly random mode."""
        return int(self.rng.integers(len(MODES)))

    def throttle(self, observation: Any, mode: int) -> float:
        """The TTC expert's throttle in ``mode``."""
        return expert_throttle(observation, mode, self.rule, self.constants)


def mode_shares(counts: np.ndarray, modes: tuple[str, ...] = MODES) -> dict[str, float]:
    """``{"mode_share_<mode>": share}`` from per-mode step counts of ``modes``."""
    total = max(int(np.sum(counts)), 1)
    return {f"mode_share_{m}": float(counts[i]) / total for i, m in enumerate(modes)}
