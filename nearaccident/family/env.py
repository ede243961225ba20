"""The near-accident family env: one ego, one scripted ado with a hidden behaviour, occluders."""

from __future__ import annotations

import math
from collections import deque
from dataclasses import replace
from typing import Any

import numpy as np
from gymnasium import spaces
from highway_env.envs.common.action import ContinuousAction
from highway_env.road.road import Road

from nearaccident.env import (
    EGO_COLOR,
    OUTCOMES,
    POS_SCALE,
    VEL_SCALE,
    NearAccidentEnv,
    _EgoVehicle,
    _RouteVehicle,
)
from nearaccident.experts import travel_time
from nearaccident.family import behaviours
from nearaccident.family.behaviours import AdoParams
from nearaccident.family.config import (
    FAMILY_DEFAULTS,
    allowed_keys,
    check_keys,
    load_scenario,
    validate,
)
from nearaccident.family.observation import FRAME_SIZE
from nearaccident.family.occlusion import box_corners, box_visible, polygon_edges
from nearaccident.family.routes import AdoLine, Route, geometry, pocket_network
from nearaccident.scenario import StraightPath

ADO_COLOR = (100, 200, 255)
OCCLUDER_COLOR = (120, 110, 100)
UNSEEN_COLOR = (230, 40, 40)


class _Ado(_RouteVehicle):
    """A scripted ado: acceleration from its behaviour model each substep, on its (possibly shifted) lane.

    In its own lane it is integrated by highway-env's kinematics; a wrong-way ado
    (``lane_offset`` > 0) is placed on its behaviour's sideways profile instead
    (:func:`~nearaccident.family.behaviours.lateral`), heading along its path's tangent.
    """

    def __init__(
        self, road: Any, params: AdoParams, path: StraightPath, crossing: np.ndarray, route: list | None = None
    ) -> None:
        self.params = params
        self._dir = path.direction
        self._crossing = crossing
        self._line = AdoLine(path, crossing)
        self.clock = 0.0
        if params.lane_offset or abs(float(np.dot(path.point - crossing, self._line.left))) > 1e-9:
            position = self._line.position(params.start, behaviours.lateral(params, params.start))
        else:  # the reference point lies on the ado's lane (a crossing)
            position = crossing + params.start * path.direction
        route = list(route) if route is not None else path.route
        super().__init__(road, position, heading=path.heading, speed=params.speed, route=route)
        self._place(params.start)

    @property
    def along(self) -> float:
        """Signed distance past the crossing centre along the route [m]."""
        return float(np.dot(self.position - self._crossing, self._dir))

    def _place(self, a: float) -> None:
        if self.params.lane_offset:
            self.position = self._line.position(a, behaviours.lateral(self.params, a))
            self.heading = self._line.path.heading - float(np.arctan(behaviours.lateral_slope(self.params, a)))

    def act(self, action: Any = None) -> None:
        acc = behaviours.acceleration(self.params, self.along, self.speed, self.clock)
        self.action = {"steering": 0.0, "acceleration": acc}

    def step(self, dt: float) -> None:
        if self.params.lane_offset:
            a = self.along + self.speed * dt
            self.speed = max(self.speed + self.action["acceleration"] * dt, 0.0)
            self._place(a)
            self.on_state_update()
        else:
            super().step(dt)
            self.speed = max(self.speed, 0.0)
        self.clock += dt


class _PathEgo(_EgoVehicle):
    """The ego on a turning route: exact lane following by arc length (``s`` [m]), throttle only.

    Integrates as highway-env's ``Vehicle.step`` does (position with the old speed, then
    speed), then places the car on its route's centreline at ``s``, heading along it.
    """

    def __init__(self, road: Any, route: Route, s: float, speed: float, speed_range: tuple[float, float]) -> None:
        self.path_route = route
        self.s = s
        position, heading = route.pose(s)
        super().__init__(
            road, position, heading=float(heading), speed=speed, route=route.lanes, speed_range=speed_range
        )

    def step(self, dt: float) -> None:
        self.clip_actions()
        self.s += self.speed * dt
        low, high = self.speed_range
        self.speed = min(max(self.speed + self.action["acceleration"] * dt, low), high)
        position, heading = self.path_route.pose(self.s)
        self.position, self.heading = position, float(heading)
        self.on_state_update()


class FamilyEnv(NearAccidentEnv):
    """A near-accident scenario of the drivebench family, read from its data file.

    ## Description

    The ego drives a fixed route through highway-env's four-way intersection (from the
    south by default; ``ego_turn``: straight on, left or right, by exact lane following)
    under throttle control, and one scripted ado drives its own straight lane
    (:mod:`nearaccident.family.routes`). How they meet depends on the lanes: the ado
    crosses or joins the ego's route (a crossing car, an oncoming car across a left turn,
    a car in the lane a right turn merges into), drives ahead of it in its lane (a lead
    car), or comes down its lane towards it (a wrong-way car, ``ado_lane_offset`` 4 m).
    With ``ado_turn_pocket`` the ado's approach has a left-turn pocket: highway-env's
    incoming lane stays beside the centreline as a left-turn lane and the ado drives a
    through lane added one lane width outward, a real lane of the env's road network
    (:func:`~nearaccident.family.routes.pocket_network`), drawn when rendering.
    The ado's behaviour is drawn each episode from the scenario's ``ado_behaviours``
    (:mod:`nearaccident.family.behaviours`: ``run``, ``yield``, ``absent``, ``halt``,
    ``swerve_early``, ``swerve_late``). A crossing or oncoming ado's arrival is timed to
    conflict with a fast ego: it would reach the reference point ``ado_arrival_offset_s``
    after an ego accelerating to ``ado_arrival_speed``; a lead ado starts
    ``ado_start_gap`` ahead. Occluder polygons (buildings, a truck) block line of sight
    from the ego's centre to the ado's corners (:mod:`nearaccident.family.occlusion`).
    Collisions are highway-env's vehicle polygons (5 m x 2 m), as in
    ``nearaccident/Intersection-v0``, whose lanes, vehicles, action checks and rendering
    this env reuses.

    ## Action Space

    ``Box(-1, 1, (1,), float32)``: throttle, ``throttle_accel`` (5 m/s^2) per unit,
    speed clamped to ``ego_speed_range``. NaN, infinite or wrongly shaped actions raise
    :class:`benchmarks.errors.InvalidActionError`.

    ## Observation Space

    ``Box(7 * history,) float32``: ``history`` (5) stacked frames, newest first; the
    table is in :mod:`nearaccident.family.observation`. Ado fields carry Gaussian noise
    (``noise_position_m``, ``noise_speed_mps``); an unseen ado reads ``visible = 0``
    with zeros.

    ## Rewards

    ``-dt`` (-0.1 s) every step and ``-collision_cost_s`` on collision, so the return is
    the scenario's score ``-time_s - collision_cost_s * collision`` (a timeout counts its
    full time). ``info["rewards"]`` holds ``time`` and ``collision``.

    ## Starting State

    Ego ``ego_start_distance`` along its route before the reference point (where its
    route meets the ado's lane; for a lead or wrong-way ado, its point nearest the
    intersection centre) at ``ego_start_speed``. Drawn from ``self.np_random``, in order:
    the behaviour, the ado speed (``ado_speed_range``), then for a lead ado the start gap,
    halt point and wait (``ado_start_gap``, ``ado_halt_at``, ``ado_halt_wait_s``), else
    the arrival offset (``ado_arrival_offset_s``) and, for a wrong-way ado, its swerve
    point (``ado_swerve_early_at`` or ``ado_swerve_late_at``).

    ## Episode End

    - Termination, ``"collision"``: the polygons intersect.
    - Termination, ``"success"``: the ego is ``success_distance`` past the reference point.
    - Truncation, ``"timeout"``: ``max_steps`` steps.

    The last info carries ``episode_metrics``: ``time_s``, ``score``, ``collision``,
    ``ado_behaviour``.

    ## Arguments

    ``gymnasium.make(env_id, config={...})``; keys and defaults are
    :data:`nearaccident.family.config.FAMILY_DEFAULTS` (documented there), plus
    highway-env's rendering keys. Unknown keys raise :class:`benchmarks.errors.ConfigError`
    listing the allowed ones.

    ## Hidden state

    :meth:`hidden_state` returns the ado's behaviour and exact state: the oracle's only
    channel (:meth:`bind_agent` hands it to agents that ask, via ``bind_hidden_state``).

    ## Version History

    - v0: initial release. ``ado_turn_pocket`` and ``ego_stop_buffer`` added later for
      UnprotectedTurn (its oncoming through lane moved beside a left-turn pocket and its
      truck beside the centreline); the other scenarios' rollouts are unchanged.

    Example:
        >>> import gymnasium as gym, nearaccident.family
        >>> env = gym.make("nearaccident/HiddenIntent-v0")
        >>> obs, info = env.reset(seed=0)
        >>> obs.shape
        (35,)
    """

    OUTCOMES = OUTCOMES

    @classmethod
    def default_config(cls) -> dict[str, Any]:
        return allowed_keys()

    def __init__(
        self, scenario: str | None = None, config: dict[str, Any] | None = None, render_mode: str | None = None
    ) -> None:
        self.scenario = load_scenario(scenario) if scenario is not None else None
        self.env_name = self.scenario.env_id if self.scenario else "the family env"
        self._paths: tuple[StraightPath, StraightPath] | None = None
        self._crossing = np.zeros(2)
        self._edges = np.zeros((0, 2, 2))
        self._history: deque = deque()
        self._visible = False
        merged = {**(self.scenario.config if self.scenario else {}), **(config or {})}
        super().__init__(config=merged, render_mode=render_mode)

    def configure(self, config: dict[str, Any] | None) -> None:
        """Merge ``config``, rejecting unknown keys and bad values."""
        config = dict(config or {})
        check_keys(config, self.env_name)
        merged = {**self.config, **config}
        validate(merged)
        self.config = merged
        if self.config["offscreen_rendering"] is None:
            self.config["offscreen_rendering"] = self.render_mode != "human"
        self.geometry = geometry(merged)
        self._paths = (StraightPath.from_approach(merged["ego_approach"]), self.geometry.line.path)
        self._crossing = self.geometry.reference
        self._edges = polygon_edges(merged["occluders"])

    # ----------------------------------------------------------------- spaces
    def define_spaces(self) -> None:
        cfg = self.config
        self.action_type = ContinuousAction(
            self,
            acceleration_range=(-cfg["throttle_accel"], cfg["throttle_accel"]),
            longitudinal=True,
            lateral=False,
            clip=True,
        )
        self.action_space = self.action_type.space()
        low = np.array([-(cfg["success_distance"] + 2.0) / POS_SCALE, 0.0, 0.0, -2.0, -2.0, -2.0, -2.0])
        high = np.array(
            [
                (cfg["ego_start_distance"] + 1.0) / POS_SCALE,
                cfg["ego_speed_range"][1] / VEL_SCALE,
                1.0,
                2.0,
                2.0,
                2.0,
                2.0,
            ]
        )
        h = cfg["history"]
        self.observation_space = spaces.Box(
            np.tile(low, h).astype(np.float32), np.tile(high, h).astype(np.float32), dtype=np.float32
        )
        self.observation_type = None

    # ------------------------------------------------------------------ scene
    def _make_road(self) -> None:
        """The stock intersection (the seed env's), or with a left-turn pocket on the ado's approach."""
        if not self.geometry.pocket:
            super()._make_road()
            return
        network = pocket_network(self.config["ado_approach"])
        self.road = Road(network=network, np_random=self.np_random, record_history=False)

    def _draw_ado(self) -> AdoParams:
        cfg, rng = self.config, self.np_random
        names = list(cfg["ado_behaviours"])
        probs = np.array([cfg["ado_behaviours"][n] for n in names], dtype=np.float64)
        behaviour = names[int(rng.choice(len(names), p=probs / probs.sum()))]
        speed = float(rng.uniform(*cfg["ado_speed_range"]))
        if self.geometry.kind == "lead":
            return self._draw_lead(behaviour, speed)
        offset = float(rng.uniform(*cfg["ado_arrival_offset_s"]))
        t_ref = travel_time(
            cfg["ego_start_distance"],
            cfg["ego_start_speed"],
            min(cfg["ado_arrival_speed"], cfg["ego_speed_range"][1]),
            cfg["throttle_accel"],
        )
        arrival = max(t_ref + offset, 0.5)
        params = AdoParams(
            behaviour, -speed * arrival, speed, -float(cfg["ado_stop_distance"]), float(cfg["ado_yield_decel"])
        )
        if self.geometry.kind == "head_on":
            key = "ado_swerve_late_at" if behaviour == "swerve_late" else "ado_swerve_early_at"
            swerve_at = -float(rng.uniform(*cfg[key]))
            params = replace(
                params,
                lane_offset=float(cfg["ado_lane_offset"]),
                swerve_at=max(swerve_at, params.start) if behaviour.startswith("swerve") else math.inf,
                swerve_length=float(cfg["ado_swerve_length"]),
            )
        return params

    def _draw_lead(self, behaviour: str, speed: float) -> AdoParams:
        """A lead ado ``ado_start_gap`` ahead of the ego; a ``halt`` one stops at a drawn point and waits a drawn time."""
        cfg, rng = self.config, self.np_random
        gap = float(rng.uniform(*cfg["ado_start_gap"]))
        halt_at = float(rng.uniform(*cfg["ado_halt_at"]))
        wait = float(rng.uniform(*cfg["ado_halt_wait_s"]))
        params = AdoParams(
            behaviour,
            -float(cfg["ego_start_distance"]) + gap,
            speed,
            halt_at,
            float(cfg["ado_halt_decel"]),
            resume_accel=float(cfg["ado_resume_accel"]),
        )
        if behaviour == "halt":
            params = replace(params, resume_t=behaviours.stop_time(params, 1.0 / cfg["simulation_frequency"]) + wait)
        return params

    def _make_vehicles(self, n_vehicles: int = 2) -> None:
        cfg, geo = self.config, self.geometry
        ego_path, ado_path = self._paths
        speed_range = tuple(cfg["ego_speed_range"])
        if geo.straight:
            ego = _EgoVehicle(
                self.road,
                self._crossing - cfg["ego_start_distance"] * ego_path.direction,
                heading=ego_path.heading,
                speed=float(cfg["ego_start_speed"]),
                route=ego_path.route,
                speed_range=speed_range,
            )
        else:
            s0 = geo.s_ref - float(cfg["ego_start_distance"])
            ego = _PathEgo(self.road, geo.route, s0, float(cfg["ego_start_speed"]), speed_range)
        ego.color = EGO_COLOR
        self.road.vehicles.append(ego)
        self.controlled_vehicles = [ego]
        self.ado_params = self._draw_ado()
        self.ado = None
        if self.ado_params.behaviour != "absent":
            self.ado = _Ado(self.road, self.ado_params, ado_path, self._crossing, list(geo.ado_lanes))
            self.ado.color = ADO_COLOR
            self.road.vehicles.append(self.ado)

    # ----------------------------------------------------------------- gym API
    # Hooks of NearAccidentEnv.reset() and step(): stacked noisy frames, the time-and-collision score.
    UPDATES_METADATA = False

    def _reward_terms(self) -> dict[str, float]:
        return {"time": 0.0, "collision": 0.0}

    def _first_observation(self) -> np.ndarray:
        frame = self._frame_now()
        self._history = deque([frame] * self.config["history"], maxlen=self.config["history"])
        return self._stacked()

    def _next_observation(self) -> np.ndarray:
        self._history.appendleft(self._frame_now())
        return self._stacked()

    def _end_and_rewards(self) -> tuple[dict[str, float], bool, bool]:
        cfg = self.config
        terms = {"time": -self.dt, "collision": 0.0}
        terminated = truncated = False
        if self.vehicle.crashed:
            self._outcome, terminated = "collision", True
            terms["collision"] = -float(cfg["collision_cost_s"])
        elif self.ego_distance() < -cfg["success_distance"]:
            self._outcome, terminated = "success", True
        elif self._t >= cfg["max_steps"]:
            self._outcome, truncated = "timeout", True
        return terms, terminated, truncated

    def _episode_metrics(self, info: dict[str, Any]) -> dict[str, Any]:
        cfg = self.config
        return {
            "time_s": self._t * self.dt,
            "score": -self._t * self.dt - float(cfg["collision_cost_s"]) * (self._outcome == "collision"),
            "collision": float(self._outcome == "collision"),
            "ado_behaviour": self.ado_params.behaviour,
        }

    # ------------------------------------------------------- observation, info
    def ego_distance(self) -> float:
        """Ego distance along its route before the reference point (the crossing centre) [m] (negative past it)."""
        if not self.geometry.straight:
            return float(self.geometry.s_ref - self.vehicle.s)
        return float(-np.dot(self.vehicle.position - self._crossing, self._paths[0].direction))

    def ado_visible(self) -> bool:
        """Whether the ego can see the ado now: present, in sensor range, and in line of sight."""
        ado = self.ado
        if ado is None:
            return False
        eye = self.vehicle.position
        if np.linalg.norm(ado.position - eye) > self.config["sensor_range"]:
            return False
        if self._edges.shape[0] == 0:
            return True
        return box_visible(eye, box_corners(ado.position, ado.heading, ado.LENGTH, ado.WIDTH), self._edges)

    def _frame_now(self) -> np.ndarray:
        cfg = self.config
        noise = self.np_random.normal(size=4) * np.repeat([cfg["noise_position_m"], cfg["noise_speed_mps"]], 2)
        self._visible = self.ado_visible()
        frame = np.zeros(FRAME_SIZE)
        frame[0] = self.ego_distance() / POS_SCALE
        frame[1] = self.vehicle.speed / VEL_SCALE
        if self._visible:
            ado = self.ado
            frame[2] = 1.0
            frame[3:5] = (ado.position - self._crossing + noise[:2]) / POS_SCALE
            frame[5:7] = (ado.velocity + noise[2:]) / VEL_SCALE
        return frame

    def _stacked(self) -> np.ndarray:
        obs = np.concatenate(list(self._history)).astype(np.float32)
        return np.clip(obs, self.observation_space.low, self.observation_space.high)

    def _make_info(self, terms: dict[str, float]) -> dict[str, Any]:
        return {
            "outcome": self._outcome,
            "ego_distance": self.ego_distance(),
            "ego_speed": float(self.vehicle.speed),
            "ado_behaviour": self.ado_params.behaviour,
            "ado_visible": self._visible,
            "crashed": bool(self.vehicle.crashed),
            "rewards": terms,
            "step": self._t,
        }

    def hidden_state(self) -> dict[str, Any]:
        """What the ego cannot observe, exactly: the oracle's channel (not for other agents).

        Returns:
            ``ado``: its :class:`~nearaccident.family.behaviours.AdoParams`;
            ``ado_state``: ``(a, v)`` now (``None`` if absent); ``ado_clock``: its behaviour's
            clock [s]; ``ego_state``: exact
            ``(distance before the crossing centre, speed)``; ``step``: steps taken.
        """
        ado_state = None if self.ado is None else (self.ado.along, float(self.ado.speed))
        return {
            "ado": self.ado_params,
            "ado_state": ado_state,
            "ado_clock": 0.0 if self.ado is None else self.ado.clock,
            "ego_state": (self.ego_distance(), float(self.vehicle.speed)),
            "step": self._t,
        }

    def bind_agent(self, agent: Any) -> None:
        """Called by :func:`benchmarks.evaluation.evaluate`: give :meth:`hidden_state` to agents that ask for it."""
        if hasattr(agent, "bind_hidden_state"):
            agent.bind_hidden_state(self.hidden_state)

    # --------------------------------------------------------------- rendering
    def _camera_centre(self) -> np.ndarray:
        return self._crossing

    def _draw_overlay(self, surface: Any) -> bool:
        """The occluders (grey) and a red outline on an ado the ego cannot see."""
        import pygame

        for poly in self.config["occluders"]:
            pygame.draw.polygon(surface, OCCLUDER_COLOR, [surface.vec2pix(v) for v in poly])
        if self.ado is not None and not self._visible:
            ado = self.ado
            pts = [surface.vec2pix(c) for c in box_corners(ado.position, ado.heading, ado.LENGTH, ado.WIDTH)]
            pygame.draw.polygon(surface, UNSEEN_COLOR, pts, width=2)
            pygame.draw.line(surface, UNSEEN_COLOR, pts[0], pts[2], 2)
            pygame.draw.line(surface, UNSEEN_COLOR, pts[1], pts[3], 2)
        return True


__all__ = ["FAMILY_DEFAULTS", "OUTCOMES", "FamilyEnv"]
