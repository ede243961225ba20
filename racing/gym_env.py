"""One car of a race as a Gymnasium env, the others driven by opponents."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from benchmarks.errors import ConfigError
from racing.catalogue import PROCEDURAL_ENV_ID, env_id
from racing.env import RacingEnv
from racing.heuristic import HeuristicDriver
from racing.metrics import GapMeter, episode_metrics, race_metrics
from racing.track import Track, track_file


class RacingGymEnv(gym.Env):
    """One car of a race, as a Gymnasium env: ``racing/Oval-v0``, ``racing/Circuit-v0`` (one per track).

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
    ``position`` (car 0's finishing position) and the race's own figures over the same
    cars (:func:`racing.metrics.race_metrics`): ``cars_finished``, ``all_finished``,
    ``race_overtakes``, ``border_per_lap``, ``car_per_lap`` and ``gap_m`` (the mean
    along-track gap to the nearest other racing car, over steps and racing cars). On a
    generated track (``racing/Procedural-v1``, ``-v2``) it also holds ``track_seed``, the
    track's seed (``reset(options={"track_seed": n})`` races that track again).

    ## Arguments

    ``opponents`` (default ``"heuristic"``), ``batch_opponents`` (default ``None``)
    and every keyword of :class:`RaceConfig`.

    ``batch_opponents=True`` asks the opponents' ``predict`` once per step for all of
    them (one batch of rows) instead of once per car: several times fewer calls for a
    learned policy, but not bit-identical. A torch policy's batched forward pass rounds
    differently from its one-row pass (for the published sac_s0 and ppo_s0 about 2
    actions in 3 differ in the last bits), so trajectories drift apart. ``None``
    batches with observation ``"v1"`` and keeps one call per car with ``"v0"``, whose
    published leaderboard evaluations it reproduces, and falls back to one call per car
    for an agent whose ``predict`` takes one observation only (``random``). The racing protocol
    (:mod:`racing.protocol`) always asks one ``predict`` per step for every car. The
    heuristic is always batched: it is row-independent, so that is exact.

    ## Version History

    - v1: observation v1 (``racing/Oval-v1``, ``racing/Circuit-v1``; table in
      :mod:`racing.observation`): values 37-40 are the centreline curvature 10, 25,
      45 and 70 m ahead instead of the pose in the start line's frame. Opponents are
      batched by default (``batch_opponents=None``). A race on a loaded
      :class:`racing.track.Track` has the env ID ``racing/Procedural-v1``.
    - v0: initial release (the published models'). Wall friction and the training
      wall penalties changed during its development, before the published models were
      trained (see :class:`racing.env.RacingEnv`).

    Example:
        >>> import gymnasium as gym, racing
        >>> env = gym.make("racing/Oval-v0", opponents="heuristic")
        >>> obs, info = env.reset(seed=0)
        >>> obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        >>> obs.shape
        (44,)
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 20}

    def __init__(
        self,
        opponents: Any = "heuristic",
        render_mode: str | None = None,
        batch_opponents: bool | None = None,
        **kwargs: Any,
    ) -> None:
        if batch_opponents is not None and not isinstance(batch_opponents, bool):
            raise ConfigError(f"batch_opponents must be True, False or None, got {batch_opponents!r}")
        self.race = self._make_race(render_mode=render_mode, **kwargs)
        self._batch_requested = batch_opponents is True
        if batch_opponents is None:  # v0 keeps its published evaluations' one call per car
            batch_opponents = self.race.config.observation != "v0"
        self.batch_opponents = batch_opponents
        self.render_mode = render_mode
        self.observation_space = self.race.observation_space("car_0")
        self.action_space = self.race.action_space("car_0")
        self.env_id = self._env_id()
        self.self_play = isinstance(opponents, str) and opponents == "self"
        self._opponent: Any = None if self.self_play else self._make_opponent(opponents)
        self._obs: dict[str, np.ndarray] = {}

    def _make_race(self, **kwargs: Any) -> RacingEnv:
        """The race behind the view (:class:`racing.trackgen_env.ProceduralGymEnv` makes another)."""
        return RacingEnv(**kwargs)

    def _env_id(self) -> str:
        """The env ID of the race: a loaded :class:`Track` races as ``racing/Procedural-v1``, a track file by its name and observation."""
        track, observation = self.race.config.track, self.race.config.observation
        if isinstance(track, Track):
            return PROCEDURAL_ENV_ID
        path = track_file(track)
        name = env_id(path.stem, observation)
        if name not in gym.registry:  # a track file outside racing/tracks: register its directory's tracks
            import racing

            racing.register_tracks(path.parent)
        return name

    def _make_opponent(self, opponents: Any) -> Any:
        """The opponents' agent: a registered agent's name (made for :attr:`env_id`) or an object with ``predict``."""
        if isinstance(opponents, str) and opponents != "self":
            from benchmarks import agents

            return agents.make(opponents, self.env_id, seed=0, action_space=self.action_space)
        if callable(getattr(opponents, "predict", None)):
            return opponents
        raise ConfigError(
            f"opponents must be a registered agent name (e.g. 'heuristic'), 'self', or an object with predict(); got {opponents!r}"
        )

    def bind_agent(self, agent: Any) -> None:
        """With ``opponents="self"``, drive the other cars with ``agent`` (else a no-op)."""
        if self.self_play:
            self._opponent = agent

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start a new race."""
        super().reset(seed=seed)
        if self._opponent is None:
            raise RuntimeError(
                "opponents='self' needs the agent under test: call env.unwrapped.bind_agent(agent) first"
            )
        if seed is None and not hasattr(self, "_seeded"):
            seed = int(self.np_random.integers(2**31))
        self._seeded = True
        self._obs, infos = self.race.reset(seed=seed, options=options)
        self._gap = GapMeter()
        return self._obs["car_0"], infos["car_0"]

    def _opponent_actions(self) -> dict[str, np.ndarray]:
        others = [a for a in self.race.agents if a != "car_0"]
        if not others:
            return {}
        if self.batch_opponents or isinstance(self._opponent, HeuristicDriver):
            batch, _ = self._opponent.predict(np.stack([self._obs[a] for a in others]), deterministic=True)
            batch = np.asarray(batch)
            if batch.shape == (len(others), 2):
                return dict(zip(others, batch, strict=True))
            if self._batch_requested:
                raise ConfigError(
                    f"batch_opponents=True but {type(self._opponent).__name__}.predict returned shape {batch.shape} "
                    f"for {len(others)} observations, not ({len(others)}, 2); pass batch_opponents=False"
                )
            self.batch_opponents = False  # an agent of one observation at a time (e.g. random): ask per car
        return {a: self._opponent.predict(self._obs[a], deterministic=True)[0] for a in others}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Step car 0 with ``action`` and the opponents with their policy."""
        if "car_0" not in self.race.agents:
            raise RuntimeError("step() called after car 0's episode ended; call reset()")
        actions = self._opponent_actions()
        actions["car_0"] = action
        obs, rewards, terms, truncs, infos = self.race.step(actions)
        self._obs = obs
        self._gap.add(self.race)
        info = dict(infos["car_0"])
        terminated, truncated = terms["car_0"], truncs["car_0"]
        if terminated or truncated:
            cars = [0]
            if self.self_play:
                while self.race.agents:  # run the rest of the race: metrics over all cars
                    self._obs, _, _, _, _ = self.race.step(self._opponent_actions())
                    self._gap.add(self.race)
                cars = list(range(self.race.config.num_agents))
            info["outcome"] = "finished" if terminated else "timeout"
            metrics = {**episode_metrics(self.race, cars), **race_metrics(self.race, cars, self._gap)}
            state = self.race.race_state
            metrics["position"] = float(state.finish_rank[0]) if state.finished[0] else float("nan")
            if getattr(self.race, "track_seeds", None) is not None:  # a generated track: the seed that replays it
                metrics["track_seed"] = int(self.race.track_seed)
            info["episode_metrics"] = metrics
        return obs["car_0"], rewards["car_0"], terminated, truncated, info

    def render(self) -> np.ndarray | None:
        """Render the race (see :meth:`RacingEnv.render`)."""
        return self.race.render()

    def close(self) -> None:
        """Close the renderer."""
        self.race.close()
