"""``num_races`` races as one Stable-Baselines3 VecEnv, one slot per car.

Importing this module imports SB3 (and torch), which takes seconds: :func:`racing.vec_env`
imports it only when called.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from benchmarks.errors import ConfigError, InvalidActionError
from racing.env import RacingEnv
from racing.observation import OBS_SIZE
from racing.shared_space import MAX_RACES, SharedRaces

INFOS = ("every_step", "at_ends")
"""What ``RacingVecEnv(infos=...)`` accepts: a live slot's race info at every step, or only when it is done."""

SHARED_DEFAULT: bool | None = None
"""``shared_space``'s default: None picks the shared space whenever it can (numba lidar, no rendering, at most 32 races)."""


def _race_class(kwargs: dict[str, Any]) -> type[RacingEnv]:
    """:class:`RacingEnv`, or the procedural race when the keywords name track seeds."""
    if "track_seeds" in kwargs or "track_seed" in kwargs:
        from racing.trackgen_env import ProceduralRacingEnv

        return ProceduralRacingEnv
    return RacingEnv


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
    race info (laps, collisions, reward terms; see :class:`RacingEnv`): at every step with
    ``infos="every_step"`` (the default), or only at the step a slot is done with
    ``infos="at_ends"``. The race infos are the per-car Python that a VecEnv cannot share
    among its races (about a third of a step of 8 races); SB3's learners read them only at
    episode ends (``"episode"``, ``"terminal_observation"``, ``"TimeLimit.truncated"``), and
    the observations, rewards and dones do not depend on the choice.

    With ``track_seeds`` or ``track_seed`` among the keywords, every race is a
    :class:`racing.trackgen_env.ProceduralRacingEnv` (``racing/Procedural-v1``): each
    race reset draws a new generated track from the race's own ``np_random``, so the
    races of one VecEnv drive different tracks.

    The races share one pymunk space by default (:mod:`racing.shared_space`): each race
    has its own copy of its track, the physics, lidar, race bookkeeping and observation
    values of all cars are computed together, and each race's outputs are those of a race
    alone (bit for bit as long as Chipmunk solves each race's contacts in the same order;
    a car-car contact can make them part by rounding). ``shared_space=False`` gives every
    race its own :class:`RacingEnv` (the implementation the published models trained on).

    Args:
        num_races: independent races (the paper trained on 4 races of 5 cars).
        on_finish: ``"reset_race"`` or ``"park"``.
        shared_space: ``True`` (at most 32 races, ``lidar_backend="numba"``, no
            rendering), ``False`` (one env per race) or ``None``: shared whenever it can be.
        spacing: with the shared space, race r lies ``r x spacing`` m along x (0: all in
            their own tracks' coordinates, which keeps a race alone's floats).
        infos: ``"every_step"`` (every live slot's race info at every step) or ``"at_ends"``
            (only a done slot's; the others carry ``"parked"``, ``"race"`` and ``"car"`` alone).
        **kwargs: :class:`RaceConfig` keywords, shared by all races; or
            :class:`racing.trackgen_env.ProceduralRacingEnv`'s (``track_seeds``,
            ``track_seed``, ``track_params`` and the RaceConfig keywords but ``track``).
    """

    def __init__(
        self,
        num_races: int = 4,
        on_finish: str = "reset_race",
        shared_space: bool | None = SHARED_DEFAULT,
        spacing: float = 0.0,
        infos: str = "every_step",
        **kwargs: Any,
    ) -> None:
        if not isinstance(num_races, int) or num_races < 1:
            raise ConfigError(f"num_races must be a positive integer, got {num_races!r}")
        if on_finish not in ("reset_race", "park"):
            raise ConfigError(f"on_finish must be 'reset_race' or 'park', got {on_finish!r}")
        if shared_space not in (None, True, False):
            raise ConfigError(f"shared_space must be True, False or None (automatic), got {shared_space!r}")
        if infos not in INFOS:
            raise ConfigError(f"infos must be one of {list(INFOS)}, got {infos!r}")
        self.on_finish, self.every_step_infos = on_finish, infos == "every_step"
        template = _race_class(kwargs)(**kwargs)
        cfg = template.config
        shareable = cfg.lidar_backend == "numba" and cfg.render_mode is None and num_races <= MAX_RACES
        self.shared: SharedRaces | None = None
        if shared_space or (shared_space is None and shareable):
            self.shared = SharedRaces(num_races, template, spacing=spacing)
            self.races: list[Any] = self.shared.races
        else:
            self.races = [template] + [_race_class(kwargs)(**kwargs) for _ in range(num_races - 1)]
        self.cars = self.races[0].config.num_agents
        race0 = self.races[0]
        super().__init__(num_races * self.cars, race0.observation_space("car_0"), race0.action_space("car_0"))
        self._obs = np.zeros((self.num_envs, OBS_SIZE), dtype=np.float32)
        self._actions = np.zeros((self.num_envs, 2), dtype=np.float32)
        self._rng = np.random.default_rng()

    # ------------------------------------------------------------------ helpers
    def _reset_race(self, r: int, seed: int | None) -> list[dict[str, Any]]:
        base = r * self.cars
        if self.shared is not None:
            obs, infos = self.shared.reset_race(r, seed)
            self._obs[base : base + self.cars] = obs
            return [{**info, "parked": False, "race": r, "car": i} for i, info in enumerate(infos)]
        obs, infos = self.races[r].reset(seed=seed)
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
        bad = (
            np.zeros(0, dtype=bool) if np.isfinite(a.sum()) else ~np.isfinite(a).all(axis=1)
        )  # one sum: the usual case
        if bad.any():
            slot = int(np.nonzero(bad)[0][0])
            raise InvalidActionError(
                f"action for slot {slot} (race {slot // self.cars}, car_{slot % self.cars}) must be finite, got {a[slot].tolist()}"
            )
        self._actions = np.minimum(np.maximum(a, -1.0), 1.0)  # np.clip's values, without its overhead

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        """Step every race; see the class docstring for finished and parked cars."""
        if self.shared is not None:
            return self._step_shared()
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
                ended = terms[agent] or truncs[agent] or race_over
                info = inf[agent] if ended or self.every_step_infos else {}  # a fresh dict: extend it in place
                info["parked"], info["race"], info["car"] = False, r, i
                if ended:
                    dones[k] = True
                    info["terminal_observation"] = obs[agent].copy()
                    info["TimeLimit.truncated"] = not terms[agent]
                infos[k] = info
            if race_over:
                self._reset_race(r, self._next_seed())
        return self._obs.copy(), rewards, dones, infos

    def _step_shared(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        """:meth:`step_wait` of the races in one shared space: the same outputs, computed for all races at once."""
        shared, cars, n_races = self.shared, self.cars, len(self.races)
        obs, table, reward, live, finished, truncated = shared.step(self._actions[:, 0], self._actions[:, 1])
        if self.every_step_infos:
            infos: list[Any] = shared.infos(table, live)  # every live car's, "parked", "race" and "car" included
        else:
            infos = [{"parked": False, "race": k // cars, "car": k % cars} for k in range(self.num_envs)]
        all_live = bool(live.all())
        if all_live:
            rewards = reward.astype(np.float32)
            self._obs[:] = obs
        else:
            rewards = np.where(live, reward, 0.0).astype(np.float32)
            self._obs[live] = obs[live]
            for k in np.flatnonzero(~live).tolist():  # parked earlier
                infos[k] = {"parked": True, "race": k // cars, "car": k % cars}
        if not (truncated.any() or (finished & live).any()):  # the usual step: no car ends, no race is over
            return self._obs.copy(), rewards, np.zeros(self.num_envs, dtype=bool), infos
        cut = np.repeat(truncated, cars)
        terms = live & finished
        ended = live & (finished | cut)
        over = ~(live & ~ended).reshape(n_races, cars).any(axis=1)  # every car of the race parked or ended
        if self.on_finish == "reset_race":
            over |= terms.reshape(n_races, cars).any(axis=1)
        dones = live & (finished | cut | np.repeat(over, cars))
        if not self.every_step_infos:  # the done slots' race infos, from the race before it parks or resets
            for k, info in enumerate(shared.infos(table, dones)):
                if info is not None:
                    infos[k] = info
        shared.end_cars(ended)
        terms_l = terms.tolist()
        for k in np.flatnonzero(dones).tolist():
            info = infos[k]
            info["terminal_observation"] = obs[k].copy()
            info["TimeLimit.truncated"] = not terms_l[k]
        for r in np.flatnonzero(over).tolist():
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
