"""``nearaccident/Intersection-v0``: the seed report's crossing, on highway-env's intersection."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from highway_env.envs.common.action import ContinuousAction
from highway_env.envs.common.observation import ObservationType
from highway_env.envs.intersection_env import IntersectionEnv
from highway_env.road.road import Road, RoadNetwork
from highway_env.vehicle.kinematics import Vehicle

from benchmarks.errors import ConfigError, InvalidActionError, UnknownEnvError
from nearaccident.scenario import APPROACHES, SeedFrame, time_to_crossing

OUTCOMES: tuple[str, ...] = ("success", "collision", "timeout")

# Normalisers of the seed's observation: [ego_pos/100, ego_vel/20, ado_pos/100, ado_vel/20].
POS_SCALE = 100.0  # [m]
VEL_SCALE = 20.0  # [m/s]

# Our config keys, their defaults, and the type each must have. These are the seed
# report's parameters, read off its code (docs/provenance.md, "Near-accident report's code").
SCENARIO_DEFAULTS: dict[str, Any] = {
    "ego_approach": "south",
    "ego_start_pos": 0.0,  # [m], seed 1-D frame
    "ego_start_speed": 10.0,  # [m/s]
    "ego_speed_range": (0.0, 20.0),  # [m/s], hard clamp: no reversing
    "throttle_accel": 5.0,  # [m/s^2] per unit throttle
    "ado_approach": "west",
    "ado_pos_range": (60.0, 100.0),  # [m], seed 1-D frame, drawn uniformly
    "ado_speed_range": (4.0, 8.0),  # [m/s], drawn uniformly, then constant
    "crossing_pos": 50.0,  # [m]
    "success_pos": 60.0,  # [m]
    "max_steps": 200,  # policy steps before truncation
    "collision_reward": -20.0,
    "success_reward": 50.0,
    "time_bonus": 0.2,  # per policy step left at success
    "progress_reward": 0.1,  # x ego_pos / success_pos, every non-terminal step
    "speed_reward": 0.05,  # x (ego_vel - reference_speed), every non-terminal step
    "reference_speed": 5.0,  # [m/s]
    "simulation_frequency": 40,  # [Hz]: 4 substeps per policy step, for collision accuracy
    "policy_frequency": 10,  # [Hz]
}

# highway-env keys the viewer and the base class read; all may be set.
RENDER_DEFAULTS: dict[str, Any] = {
    "screen_width": 600,  # [px]
    "screen_height": 600,  # [px]
    "scaling": 5.0,  # [px/m]: the 600 px view spans 120 m around the crossing
    "centering_position": [0.5, 0.5],
    "show_trajectories": False,
    "render_agent": True,
    "offscreen_rendering": None,
    "manual_control": False,
    "real_time_rendering": False,
    "neighbour_vehicles_connected_lanes": False,
}

EGO_COLOR = (50, 200, 0)  # highway-env's ego green
ADO_COLOR = (100, 200, 255)  # highway-env's blue

_RANGE_KEYS = ("ego_speed_range", "ado_pos_range", "ado_speed_range")
_INT_KEYS = ("max_steps", "simulation_frequency", "policy_frequency")
_STRING_KEYS = ("ego_approach", "ado_approach")


class _RouteVehicle(Vehicle):
    """highway-env's plain kinematic vehicle (no IDM), driving a known straight route.

    Its only change is bookkeeping: ``on_state_update`` follows the lanes of the route
    instead of searching all 20 lanes of the intersection every substep, which took
    90 % of a step (profiled). Kinematics, polygons and collisions are highway-env's.
    """

    def __init__(self, road: Road, position: np.ndarray, heading: float, speed: float, route: list) -> None:
        self._route = route
        self._route_index = 0
        super().__init__(road, position, heading=heading, speed=speed)
        self.lane_index = route[0]
        self.lane = road.network.get_lane(route[0])

    def on_state_update(self) -> None:
        """Advance to the route's next lane once past the end of the current one."""
        network = self.road.network
        while self._route_index < len(self._route) - 1:
            longitudinal, _ = self.lane.local_coordinates(self.position)
            if longitudinal <= self.lane.length:
                break
            self._route_index += 1
            self.lane_index = self._route[self._route_index]
            self.lane = network.get_lane(self.lane_index)


class _EgoVehicle(_RouteVehicle):
    """The route vehicle, with its speed clamped to a range after each step."""

    def __init__(self, *args: Any, speed_range: tuple[float, float], **kwargs: Any) -> None:
        self.speed_range = speed_range
        super().__init__(*args, **kwargs)

    def step(self, dt: float) -> None:
        """Integrate one substep, then clamp the speed (``Vehicle.MIN_SPEED`` is -40)."""
        super().step(dt)
        low, high = self.speed_range
        self.speed = min(max(self.speed, low), high)


class _SeedObservation(ObservationType):
    """The seed's 4-value observation, built straight from the two vehicles (no pandas)."""

    def __init__(self, env: NearAccidentEnv) -> None:
        super().__init__(env)
        self._env = env

    def space(self) -> spaces.Box:
        return self._env._observation_space()

    def observe(self) -> np.ndarray:
        return self._env._observe()


class NearAccidentEnv(IntersectionEnv):
    """An ego car crosses an intersection while a scripted car crosses its path.

    ## Description

    The near-accident scenario of the drivebench seed report, on highway-env's real
    four-way intersection. The ego car approaches from the south and drives straight
    through. A scripted "ado" car approaches on the perpendicular road (from the
    west by default) at a constant speed and never yields: it is a plain
    ``highway_env.vehicle.kinematics.Vehicle`` on a plain ``Road``, with no IDM and no
    right-of-way regulation. The agent controls only the ego's throttle. Collisions
    are highway-env's vehicle-polygon intersections (5 m x 2 m cars), which replace
    the seed code's 48-52 m collision zone.

    Positions are reported in the seed's 1-D frame: ``ego_pos`` is 0 m at the ego's
    start and 50 m at the crossing centre; ``ado_pos`` is 50 m at the crossing and
    decreases as the ado drives on. With real car sizes the cars overlap while both
    are within 3.5 m (half a length plus half a width) of the crossing centre.

    ## Action Space

    ``Box(-1, 1, (1,), float32)``: throttle. Acceleration is
    ``throttle_accel x throttle`` (5 m/s^2 x throttle), applied through highway-env's
    ``ContinuousAction``; speed is then clamped to ``ego_speed_range`` (0-20 m/s), so
    the car never reverses. Finite values outside [-1, 1] are clipped to it. An action
    that is NaN, infinite or not of shape ``(1,)`` raises
    :class:`benchmarks.errors.InvalidActionError`.

    ## Observation Space

    ``Box(4,) float32``, the seed's observation:

    | index | meaning | unit | range |
    |---|---|---|---|
    | 0 | ego position / 100 | m / 100 | [ego_start_pos, success_pos + max step] / 100 |
    | 1 | ego speed / 20 | (m/s) / 20 | [0, 1] |
    | 2 | ado position / 100 | m / 100 | [lowest reachable, ado_pos_range max] / 100 |
    | 3 | ado speed / 20 | (m/s) / 20 | ado_speed_range / 20, i.e. [0.2, 0.4] |

    ## Rewards

    With ``t`` the number of steps taken, this one included:

    - collision: ``collision_reward`` (-20);
    - success: ``success_reward + time_bonus x (max_steps - t)`` (50 + 0.2 x (200 - t));
    - otherwise: ``progress_reward x ego_pos / success_pos + speed_reward x (ego_vel - reference_speed)``
      (0.1 x ego_pos / 60 + 0.05 x (ego_vel - 5)).

    ``info["rewards"]`` holds the four terms by name (``collision``, ``success``,
    ``progress``, ``speed``); they sum to the reward.

    ## Starting State

    The ego is at ``ego_pos = 0`` m (50 m before the crossing centre) at 10 m/s. The ado
    position is drawn from U(60, 100) m, i.e. 10-50 m before the crossing, and its
    constant speed from U(4, 8) m/s, in that order, from ``self.np_random``.

    ## Episode End

    - Termination, outcome ``"collision"``: the two car polygons intersect (checked
      first).
    - Termination, outcome ``"success"``: ``ego_pos > success_pos`` (60 m).
    - Truncation, outcome ``"timeout"``: ``max_steps`` (200) steps, i.e. 20 s.

    ``info["outcome"]`` is one of these, or ``None`` while running. The last step's
    info also carries ``episode_metrics`` (``time_s``, ``ego_pos``).

    ## Arguments

    Pass ``config={...}`` to ``gymnasium.make``. A key that does not exist raises
    :class:`benchmarks.errors.ConfigError` naming it.

    | key | default | meaning |
    |---|---|---|
    | ego_approach | "south" | approach of the ego ("south", "west", "north", "east") |
    | ego_start_pos | 0.0 | ego start, 1-D frame [m] |
    | ego_start_speed | 10.0 | ego start speed [m/s] |
    | ego_speed_range | (0, 20) | speed clamp [m/s] |
    | throttle_accel | 5.0 | acceleration per unit throttle [m/s^2] |
    | ado_approach | "west" | approach of the ado; must cross the ego's path |
    | ado_pos_range | (60, 100) | ado start, 1-D frame [m] |
    | ado_speed_range | (4, 8) | ado constant speed [m/s] |
    | crossing_pos | 50.0 | crossing centre, 1-D frame [m] |
    | success_pos | 60.0 | success when ego_pos exceeds it [m] |
    | max_steps | 200 | steps before truncation |
    | collision_reward, success_reward, time_bonus, progress_reward, speed_reward, reference_speed | -20, 50, 0.2, 0.1, 0.05, 5.0 | reward terms above |
    | simulation_frequency, policy_frequency | 40, 10 | [Hz]; the policy acts every 0.1 s, as in the seed |

    Rendering keys of highway-env (``screen_width``, ``screen_height``, ``scaling``,
    ``centering_position``, ...) are accepted too. The camera is fixed on the crossing.
    ``render_mode="rgb_array"`` draws real frames even with ``SDL_VIDEODRIVER=dummy``,
    where highway-env's own viewer would return black ones (HighwayEnv issue #384).

    **Simulation rate.** The policy acts at 10 Hz (dt = 0.1 s), as in the seed; the
    simulation runs 4 substeps per action (40 Hz). highway-env's collision test also
    checks the two polygons displaced by one substep of velocity, and that swept test
    is conservative: it flags some near misses as collisions, more so for longer
    substeps. Over 750 episodes (150 seeds x 5 constant throttles), outcomes differed
    from a 160 Hz reference in 23 episodes at 10 Hz, 9 at 20 Hz, 5 at 40 Hz and 2 at
    80 Hz. 40 Hz keeps the error under 1 % and the env fast (see ``drivebench perf
    nearaccident``); ``tests/nearaccident/test_env.py`` checks the agreement.

    ## Version History

    - v0: initial release, seed-faithful parameters.

    Example:
        >>> import gymnasium as gym, nearaccident
        >>> env = gym.make("nearaccident/Intersection-v0")
        >>> obs, info = env.reset(seed=0)
        >>> obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        >>> obs.shape
        (4,)
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 10}
    OUTCOMES = OUTCOMES

    @classmethod
    def default_config(cls) -> dict[str, Any]:
        """Complete default config: scenario keys, then highway-env's rendering keys."""
        return {**SCENARIO_DEFAULTS, **RENDER_DEFAULTS}

    def __init__(self, config: dict[str, Any] | None = None, render_mode: str | None = None) -> None:
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ConfigError(f"render_mode {render_mode!r} is not supported; use None, 'human' or 'rgb_array'")
        # AbstractEnv.__init__ ends by calling reset(): set our attributes first.
        self._network: RoadNetwork | None = None
        self._frame: SeedFrame | None = None
        self._t = 0
        self._outcome: str | None = None
        self.ado: Vehicle | None = None
        super().__init__(config=config, render_mode=render_mode)

    # ----------------------------------------------------------------- config
    def configure(self, config: dict[str, Any] | None) -> None:
        """Merge ``config`` into the current config, rejecting unknown keys and bad values."""
        config = dict(config or {})
        allowed = self.default_config()
        unknown = sorted(set(config) - set(allowed))
        if unknown:
            raise ConfigError(
                f"unknown config key(s) {unknown} for nearaccident/Intersection-v0. Allowed keys: {sorted(allowed)}"
            )
        merged = {**self.config, **config}
        _validate(merged)
        self.config = merged
        if self.config["offscreen_rendering"] is None:
            self.config["offscreen_rendering"] = self.render_mode != "human"
        self._frame = SeedFrame.build(merged["ego_approach"], merged["ado_approach"], float(merged["crossing_pos"]))

    @property
    def dt(self) -> float:
        """Policy step [s]."""
        return 1.0 / self.config["policy_frequency"]

    # ----------------------------------------------------------------- spaces
    def define_spaces(self) -> None:
        """Our throttle action and seed observation, through highway-env's action/obs types."""
        cfg = self.config
        self.action_type = ContinuousAction(
            self,
            acceleration_range=(-cfg["throttle_accel"], cfg["throttle_accel"]),
            longitudinal=True,
            lateral=False,
            clip=True,
        )
        self.action_space = self.action_type.space()
        self.observation_type = _SeedObservation(self)
        self.observation_space = self.observation_type.space()

    def _observation_space(self) -> spaces.Box:
        cfg = self.config
        v_lo, v_hi = cfg["ego_speed_range"]
        horizon = cfg["max_steps"] / cfg["policy_frequency"]  # [s]
        a_lo, a_hi = cfg["ado_pos_range"]
        s_lo, s_hi = cfg["ado_speed_range"]
        low = np.array(
            [cfg["ego_start_pos"] / POS_SCALE, v_lo / VEL_SCALE, (a_lo - s_hi * horizon) / POS_SCALE, s_lo / VEL_SCALE],
            dtype=np.float32,
        )
        high = np.array(
            [
                (cfg["success_pos"] + v_hi * self.dt) / POS_SCALE + 0.01,
                v_hi / VEL_SCALE,
                a_hi / POS_SCALE,
                s_hi / VEL_SCALE,
            ],
            dtype=np.float32,
        )
        return spaces.Box(low=low, high=high, dtype=np.float32)

    # ------------------------------------------------------------------ scene
    def _make_road(self) -> None:
        """The stock intersection's lanes (built once), on a plain, unregulated Road."""
        if self._network is None:
            IntersectionEnv._make_road(self)
            self._network = self.road.network
        self.road = Road(network=self._network, np_random=self.np_random, record_history=False)

    def _make_vehicles(self, n_vehicles: int = 2) -> None:
        """Place the ego and the ado. Overrides the stock spawner (and its class-attribute mutation)."""
        cfg, frame = self.config, self._frame
        ado_pos = float(self.np_random.uniform(*cfg["ado_pos_range"]))
        ado_speed = float(self.np_random.uniform(*cfg["ado_speed_range"]))
        ego = _EgoVehicle(
            self.road,
            frame.ego_world(cfg["ego_start_pos"]),
            heading=frame.ego_path.heading,
            speed=float(cfg["ego_start_speed"]),
            route=frame.ego_path.route,
            speed_range=tuple(cfg["ego_speed_range"]),
        )
        ado = _RouteVehicle(
            self.road,
            frame.ado_world(ado_pos),
            heading=frame.ado_path.heading,
            speed=ado_speed,
            route=frame.ado_path.route,
        )
        ego.color, ado.color = EGO_COLOR, ADO_COLOR
        self.road.vehicles.extend([ego, ado])
        self.controlled_vehicles = [ego]
        self.ado = ado

    def _reset(self) -> None:
        self._make_road()
        self._make_vehicles()

    def bind_agent(self, agent: Any) -> None:
        """Tell an agent the config it acts in: ``agent.bind_config(config)``, if it has that method.

        :func:`benchmarks.evaluation.evaluate` calls this once before the first episode,
        so the scripted agents (experts, ``expert-switch``, ``oracle``) plan with this
        env's dynamics and ranges, not the seed defaults. Agents without
        ``bind_config`` (learned ones) are left alone.
        """
        bind = getattr(agent, "bind_config", None)
        if callable(bind):
            bind(dict(self.config))

    # ----------------------------------------------------------------- gym API
    UPDATES_METADATA = True
    """Whether :meth:`reset` calls highway-env's ``update_metadata`` (the seed env does, the family's does not)."""

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode. ``options={"config": {...}}`` reconfigures first."""
        gym.Env.reset(self, seed=seed)
        if options and "config" in options:
            self.configure(options["config"])
            self.define_spaces()
        if self.UPDATES_METADATA:
            self.update_metadata()
        self.time = self.steps = 0
        self._t = 0
        self._outcome = None
        self.done = False
        self._reset()
        obs = self._first_observation()
        info = self._make_info(self._reward_terms())
        if self.render_mode == "human":
            self.render()
        return obs, info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Apply one throttle for one policy step (``simulation_frequency/policy_frequency`` substeps)."""
        if self._outcome is not None:
            raise RuntimeError(
                f"step() called after the episode ended with outcome {self._outcome!r}; call reset() first"
            )
        throttle = self._check_action(action)
        cfg = self.config
        self._t += 1
        self.time += self.dt
        self.action_type.act(throttle)
        frames = int(cfg["simulation_frequency"] // cfg["policy_frequency"])
        sim_dt = 1.0 / cfg["simulation_frequency"]
        for _ in range(frames):
            self.road.act()
            self.road.step(sim_dt)
            self.steps += 1
            if self.vehicle.crashed:
                break
        terms, terminated, truncated = self._end_and_rewards()
        obs = self._next_observation()
        info = self._make_info(terms)
        if self._outcome is not None:
            info["episode_metrics"] = self._episode_metrics(info)
        if self.render_mode == "human":
            self.render()
        return obs, float(sum(terms.values())), terminated, truncated, info

    # Per-scenario hooks of reset() and step(): the seed scenario's observation and shaped reward.
    def _reward_terms(self) -> dict[str, float]:
        """The reward's terms, all zero."""
        return {"collision": 0.0, "success": 0.0, "progress": 0.0, "speed": 0.0}

    def _first_observation(self) -> np.ndarray:
        return self._observe()

    def _next_observation(self) -> np.ndarray:
        return self._observe()

    def _end_and_rewards(self) -> tuple[dict[str, float], bool, bool]:
        """After a step: the reward terms, ``terminated``, ``truncated`` (and ``self._outcome`` set if it ended)."""
        cfg = self.config
        ego_pos = self._frame.ego_pos(self.vehicle.position)
        terminated = truncated = False
        terms = self._reward_terms()
        if self.vehicle.crashed:
            self._outcome, terminated = "collision", True
            terms["collision"] = float(cfg["collision_reward"])
        elif ego_pos > cfg["success_pos"]:
            self._outcome, terminated = "success", True
            terms["success"] = float(cfg["success_reward"] + cfg["time_bonus"] * (cfg["max_steps"] - self._t))
        else:
            terms["progress"] = float(cfg["progress_reward"] * ego_pos / cfg["success_pos"])
            terms["speed"] = float(cfg["speed_reward"] * (self.vehicle.speed - cfg["reference_speed"]))
            if self._t >= cfg["max_steps"]:
                self._outcome, truncated = "timeout", True
        return terms, terminated, truncated

    def _episode_metrics(self, info: dict[str, Any]) -> dict[str, Any]:
        """``info["episode_metrics"]`` of the last step."""
        return {"time_s": self._t * self.dt, "ego_pos": info["ego_pos"]}

    def _check_action(self, action: Any) -> np.ndarray:
        try:
            array = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise InvalidActionError(
                f"action {action!r} is not numeric; expected a float array of shape (1,): [throttle] in [-1, 1]"
            ) from exc
        if array.shape != (1,):
            raise InvalidActionError(
                f"action {action!r} has shape {array.shape}; expected shape (1,): [throttle] in [-1, 1]. "
                "Wrap a scalar as np.array([throttle])."
            )
        if not np.isfinite(array).all():
            raise InvalidActionError(
                f"action {action!r} is not finite; expected a finite throttle in [-1, 1] "
                "(check your policy for NaN outputs)"
            )
        return np.clip(array, -1.0, 1.0)

    # ------------------------------------------------------- observation, info
    def _observe(self) -> np.ndarray:
        frame, ego, ado = self._frame, self.vehicle, self.ado
        obs = np.array(
            [
                frame.ego_pos(ego.position) / POS_SCALE,
                ego.speed / VEL_SCALE,
                frame.ado_pos(ado.position) / POS_SCALE,
                ado.speed / VEL_SCALE,
            ],
            dtype=np.float32,
        )
        space = self.observation_space
        return np.clip(obs, space.low, space.high)

    def _make_info(self, terms: dict[str, float]) -> dict[str, Any]:
        frame, ego, ado = self._frame, self.vehicle, self.ado
        crossing = self.config["crossing_pos"]
        ego_pos = frame.ego_pos(ego.position)
        ado_pos = frame.ado_pos(ado.position)
        return {
            "outcome": self._outcome,
            "ego_pos": ego_pos,
            "ego_speed": float(ego.speed),
            "ado_pos": ado_pos,
            "ado_speed": float(ado.speed),
            "ttc_ego": time_to_crossing(crossing - ego_pos, ego.speed),
            "ttc_ado": time_to_crossing(ado_pos - crossing, ado.speed),
            "crashed": bool(ego.crashed),
            "rewards": terms,
            "step": self._t,
        }

    # --------------------------------------------------------------- rendering
    def render(self) -> np.ndarray | None:
        """Draw the scene with highway-env's viewer, camera fixed on the crossing.

        ``rgb_array`` frames are drawn offscreen on a pygame Surface, which works with
        any SDL video driver, so drawing is re-enabled when ``SDL_VIDEODRIVER=dummy``
        made highway-env's viewer disable it.
        """
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' to make()")
            return None
        if self.viewer is None:
            from highway_env.envs.common.graphics import EnvViewer

            self.viewer = EnvViewer(self)
            centre = self._camera_centre().copy()
            self.viewer.window_position = lambda: centre  # fixed camera, not ego-following
            if self.render_mode == "rgb_array":
                self.viewer.enabled = True
        self.viewer.display()
        if self._draw_overlay(self.viewer.sim_surface) and not self.viewer.offscreen:
            import pygame

            self.viewer.screen.blit(self.viewer.sim_surface, (0, 0))
            pygame.display.flip()
        if not self.viewer.offscreen:
            self.viewer.handle_events()
        if self.render_mode == "rgb_array":
            return self.viewer.get_image()
        return None

    def _camera_centre(self) -> np.ndarray:
        """Where the fixed camera looks: the crossing centre."""
        return self._frame.crossing

    def _draw_overlay(self, surface: Any) -> bool:
        """Draw a scenario's extras on the viewer's ``surface`` after highway-env's scene; whether it drew any."""
        return False


def scenario_config(env_id: str | None = None, overrides: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The scenario config an env ID makes: :data:`SCENARIO_DEFAULTS`, its registered ``config``, then ``overrides``.

    What an agent built for ``env_id`` plans with before an env binds it
    (:meth:`NearAccidentEnv.bind_agent`); ``None`` gives the seed scenario.

    Raises:
        UnknownEnvError: ``env_id`` is not a registered Gymnasium ID.
    """
    cfg = dict(SCENARIO_DEFAULTS)
    if env_id is not None:
        if env_id not in gym.registry:
            raise UnknownEnvError(
                f"unknown env {env_id!r}; near-accident envs: {sorted(i for i in gym.registry if i.startswith('nearaccident/'))}"
            )
        registered = (gym.spec(env_id).kwargs or {}).get("config") or {}
        cfg.update({k: v for k, v in registered.items() if k in SCENARIO_DEFAULTS})
    cfg.update({k: v for k, v in (overrides or {}).items() if k in SCENARIO_DEFAULTS})
    return cfg


def _validate(cfg: dict[str, Any]) -> None:
    """Type and range checks of the scenario keys; raise ConfigError naming the key."""
    for key in _STRING_KEYS:
        if cfg[key] not in APPROACHES:
            raise ConfigError(f"config {key}={cfg[key]!r} is not an approach; use one of {sorted(APPROACHES)}")
    for key in _RANGE_KEYS:
        value = cfg[key]
        ok = (
            isinstance(value, list | tuple)
            and len(value) == 2
            and all(isinstance(v, int | float) and math.isfinite(v) for v in value)
            and value[0] <= value[1]
        )
        if not ok:
            raise ConfigError(f"config {key}={value!r} must be a (low, high) pair of finite numbers with low <= high")
    for key in _INT_KEYS:
        if not isinstance(cfg[key], int) or isinstance(cfg[key], bool) or cfg[key] < 1:
            raise ConfigError(f"config {key}={cfg[key]!r} must be a positive integer")
    if cfg["simulation_frequency"] % cfg["policy_frequency"]:
        raise ConfigError(
            f"simulation_frequency={cfg['simulation_frequency']} must be a multiple of "
            f"policy_frequency={cfg['policy_frequency']}"
        )
    for key, value in cfg.items():
        if key in SCENARIO_DEFAULTS and key not in (*_STRING_KEYS, *_RANGE_KEYS, *_INT_KEYS):
            if not isinstance(value, int | float) or isinstance(value, bool) or not math.isfinite(value):
                raise ConfigError(f"config {key}={value!r} must be a finite number")
    if cfg["ego_speed_range"][0] < 0:
        raise ConfigError(
            f"config ego_speed_range={cfg['ego_speed_range']!r}: the ego cannot reverse; low must be >= 0"
        )
