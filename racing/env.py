"""The race as a PettingZoo ParallelEnv: five cars, one action each per step.

A thin adapter: the world is :class:`racing.physics.World`, the settings
:class:`racing.config.RaceConfig`, the bookkeeping :class:`racing.race.RaceState`,
the rewards :mod:`racing.rewards`, the observations :class:`racing.observation.Observer`
and the infos :mod:`racing.metrics`. The Gymnasium view is
:class:`racing.gym_env.RacingGymEnv`, the SB3 VecEnv :class:`racing.sb3_vec_env.RacingVecEnv`.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from pettingzoo import ParallelEnv

from racing.config import RaceConfig, check_actions, checked_track
from racing.metrics import step_infos
from racing.observation import Observer
from racing.physics import CarParams, World
from racing.race import RaceState, draw_start
from racing.rewards import REWARD_TERMS, ContactScorer, RewardConfig, term_dicts, term_table
from racing.track import Track


def _race_attribute(name: str, doc: str) -> property:
    """``env.<name>``: the race state's array (see :class:`racing.race.RaceState`)."""
    return property(lambda self: getattr(self.race_state, name), doc=doc)


class RaceAttributes:
    """A race's :class:`racing.race.RaceState` arrays as attributes (``env.laps``, ...).

    Of :class:`RacingEnv` and of each race of a :func:`racing.vec_env`
    (:class:`racing.shared_space.SharedRace`); both hold the state in ``race_state``.
    """

    laps = _race_attribute("laps", "Laps completed, per car.")
    passed = _race_attribute("passed", "Checkpoints passed in order this lap, per car.")
    started = _race_attribute("started", "Whether each car's race has started.")
    lap_start = _race_attribute("lap_start", "When each car's current lap started [s].")
    lap_times = _race_attribute("lap_times", "Each car's completed lap times [s].")
    finished = _race_attribute("finished", "Whether each car completed its laps.")
    race_time = _race_attribute("race_time", "When each car finished [s] (NaN until then).")
    finish_rank = _race_attribute("finish_rank", "Each car's finishing position (0 until finished).")
    resets = _race_attribute("resets", "Pit resets, per car.")
    overtakes = _race_attribute("overtakes", "Overtakes, per car.")
    infield_time = _race_attribute("infield_time", "Seconds in the infield, per car.")
    returns = _race_attribute("returns", "Undiscounted return so far, per car.")


class RacingEnv(RaceAttributes, ParallelEnv):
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

    With ``observation="v1"`` (the ``-v1`` env IDs) values 37-40 are instead the
    centreline curvature 10, 25, 45 and 70 m ahead (x 20 m, in [-2, 2]), so that
    nothing locates the car on a particular track; the table of both versions is in
    :mod:`racing.observation`.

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
    | track | "oval" | a track of racing/tracks ("oval", "circuit", ...), a path to a track JSON, or a loaded :class:`racing.track.Track` (e.g. :func:`racing.generate_track`) |
    | observation | "v0" | observation version: "v0" (the published models') or "v1" (track-agnostic; see Observation Space) |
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
    :meth:`set_track` moves the env to another track from the next reset on.

    ## Version History

    - v1: observation v1, track-agnostic: values 37-40 (the pose in the start line's
      frame) replaced by the centreline curvature 10, 25, 45 and 70 m ahead. Physics,
      rewards and the other 40 values are v0's. IDs ``racing/Oval-v1``,
      ``racing/Circuit-v1`` and ``racing/Procedural-v1`` (a new generated track at every reset).
    - v0: initial release, the published models' observation. During its development,
      before the published models were trained, the border walls' pymunk friction rose
      from 0.3 to 2.0 (``CarParams.wall_friction``; a car's contact with them from 0.12
      to 0.8) and the training configs' wall penalties were raised to 3x and set back
      to the :class:`racing.rewards.RewardConfig` defaults.
    - 2026-12-17, both versions: the optional progress shaping (``progress_per_m``, 0 by
      default, so the default reward is unchanged) pays nothing for a step faster than
      200 m/s (:data:`racing.rewards.MAX_PROGRESS_SPEED`), a jump of the projection to
      another part of the track; the published v0 models were trained before this, and
      none of their recorded rollouts changed.

    Example:
        >>> import racing
        >>> env = racing.parallel_env(track="oval")
        >>> obs, infos = env.reset(seed=0)
        >>> obs, rewards, terms, truncs, infos = env.step({a: env.action_space(a).sample() for a in env.agents})
        >>> obs["car_0"].shape
        (44,)
    """

    metadata = {
        "name": "racing_v0",
        "render_modes": ["human", "rgb_array"],
        "render_fps": 20,
        "is_parallelizable": True,
    }

    def __init__(self, **kwargs: Any) -> None:
        self.config = RaceConfig.from_kwargs(kwargs)
        cfg = self.config
        self.track: Track = checked_track(cfg.track, cfg.num_agents)
        n = cfg.num_agents
        self.reward_config = RewardConfig.from_dict(cfg.rewards)
        self.car = replace(CarParams(), **cfg.car)
        self.render_mode = cfg.render_mode
        self.possible_agents = [f"car_{i}" for i in range(n)]
        self.agents: list[str] = []
        self.dt = 1.0 / cfg.control_hz
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        self.np_random, self.np_random_seed = seeding.np_random(None)
        self.world: World | None = None
        self.race_state: RaceState | None = None
        self._renderer: Any = None
        self._observer = Observer(self.track, cfg, self.car)
        self._act_space = spaces.Box(-1.0, 1.0, (2,), dtype=np.float32)

    def set_track(self, track: str | Path | Track) -> None:
        """Race on ``track`` (a shipped track's name, a JSON path or a loaded :class:`Track`) from the next reset on.

        The current race ends (call :meth:`reset` before stepping again). The
        observation and action spaces stay the same objects, as PettingZoo asks; a
        renderer framing the old track is closed and rebuilt on the next render.

        Raises:
            ConfigError: an unknown track, or one with fewer grid or pit slots than cars.
        """
        loaded = checked_track(track, self.config.num_agents)
        space = self._observer.space
        self.track = loaded
        self.config = replace(self.config, track=track)
        self._observer = Observer(loaded, self.config, self.car)
        self._observer.space = space
        self.world, self.race_state, self.agents = None, None, []
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def observation_space(self, agent: str) -> spaces.Box:
        """``Box(44,) float32`` (see the class docstring); the same object on every call."""
        return self._observer.space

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

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, dict[str, Any]]]:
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
        self.grid_order, self.pit_order, poses = draw_start(self.track, n, cfg.start_jitter, self.np_random, options)
        for i, pose in enumerate(poses):
            self.world.place(i, pose)
        self.agents = list(self.possible_agents)
        self.steps = 0
        self.race_state = RaceState(self.track, cfg, self.reward_config)
        self._contacts = ContactScorer(self.reward_config, n)
        self._table, self._terms = term_table(n)  # one step's reward terms, zeroed at every step
        state = self.world.state()
        self._proj = self.track.project(state[:, :2])
        self.race_state.start_order(self._proj[:, 0], self.world.active)
        obs = self._observe(state)
        zero = dict.fromkeys(REWARD_TERMS, 0.0)
        infos = dict(zip(self.agents, step_infos(self, list(range(n)), [zero] * n), strict=True))
        if self.render_mode == "human":
            self.render()
        return {a: obs[i] for i, a in enumerate(self.agents)}, infos

    def step(
        self, actions: dict[str, Any]
    ) -> tuple[dict[str, np.ndarray], dict[str, float], dict[str, bool], dict[str, bool], dict[str, dict[str, Any]]]:
        """Advance the race by one control step (``substeps`` physics substeps)."""
        if self.world is None or not self.agents:
            raise RuntimeError("step() called before reset() or after every car finished; call reset()")
        steer, throttle = check_actions(actions, self.agents, self._index, self.config.num_agents)
        world, race, rw = self.world, self.race_state, self.reward_config
        world.events.clear()
        world.step(steer, throttle)
        self.steps += 1
        table, terms = self._table, self._terms  # one row per reward term
        table.fill(0.0)
        if world.events:
            race.process_events(world.events, terms)
        self._contacts.score(world, terms)
        state = world.state()
        # the projection, the progress term, and the infield, spin-out and stuck timers
        self._proj, to_reset, n_reset = race.advance(state, world, self._proj[:, 0].copy(), terms, self.dt)
        if n_reset:  # spin-outs and stuck cars go back to their pit slot
            for i in np.nonzero(to_reset)[0]:
                self._reset_to_pit(int(i))
                terms["reset"][i] += rw.reset
            state = world.state()
            self._proj = self.track.project(state[:, :2])
        race.update_order(self._proj[:, 0], world.active, to_reset)
        obs = self._observe(state)
        reward = table.sum(axis=0)
        race.returns += reward
        return self._outputs(obs, table, reward)

    def _outputs(self, obs: np.ndarray, table: np.ndarray, reward: np.ndarray) -> tuple[dict[str, Any], ...]:
        """The step's dicts keyed by live agent; finished and timed-out cars are parked."""
        out_obs, out_rew, out_term, out_trunc = {}, {}, {}, {}
        truncate = self.steps >= self.config.max_steps
        finished = self.race_state.finished.tolist()
        rewards = reward.tolist()
        ended = []
        cars = []
        for agent in self.agents:
            i = self._index[agent]
            done = finished[i]
            out_obs[agent] = obs[i]
            out_rew[agent] = rewards[i]
            out_term[agent] = done
            out_trunc[agent] = truncate and not done
            cars.append(i)
            if done or truncate:
                ended.append(agent)
        out_info = dict(zip(self.agents, step_infos(self, cars, term_dicts(table, cars)), strict=True))
        if ended:
            for agent in ended:
                self.world.park(self._index[agent])
            self.agents = [a for a in self.agents if a not in ended]
        if self.render_mode == "human":
            self.render()
        return out_obs, out_rew, out_term, out_trunc, out_info

    def _reset_to_pit(self, i: int) -> None:
        """Car ``i`` back to its pit slot ``pit_order[i]`` (see :meth:`racing.race.RaceState.to_pit`)."""
        self.race_state.to_pit(i, self.world, self.track.pit_slots[self.pit_order[i]])

    @property
    def race_distance(self) -> np.ndarray:
        """Per car, metres of centreline covered since its race start, laps included (a copy).

        Negative before the start line; kept at the finish distance once parked. This
        orders the cars (the positions and overtakes in ``info``).
        """
        return np.array(self.race_state.dist, dtype=float)

    @property
    def racing(self) -> np.ndarray:
        """Per car, whether it is on track, past the start line and not finished."""
        race = self.race_state
        return np.asarray(self.world.active, dtype=bool) & ~race.finished & race.started

    def _observe(self, state: np.ndarray) -> np.ndarray:
        """Every car's observation, shape (N, 44) (see :class:`racing.observation.Observer`)."""
        return self._observer.observe(self.world, state, self._proj, self.np_random)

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
