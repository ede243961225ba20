"""The hierarchy: a high-level policy picks a driving mode, a frozen low level drives it.

- :class:`ModeSelectionEnv` turns the near-accident env into a ``Discrete(len(modes))``
  mode choice: action ``k`` runs the low-level policy in mode ``modes[k]`` for ``interval``
  env steps (5 = H-ReIL's 0.5 s, ``hrl``; 1 = every 0.1 s step, ``hrl-1``) and returns the summed
  reward. The low level is any ``policy(obs, mode_index) -> throttle``. ``modes`` are
  the seed's three (:data:`nearaccident.experts.MODES`) unless given (the family has two).
- :class:`HRLAgent` is the trained system (``hrl``, ``hrl-1``, ``hrl-scratch``): an SB3
  policy over modes plus its low level, with mode-usage shares per episode.
- :class:`ModeConditionedEnv` is the low level's training env for ``hrl-scratch``
  (no demonstrations): observation + one-hot mode, throttle action, and a reward that
  gives each mode its meaning through the TTC margin alone (see its docstring).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from benchmarks.errors import ConfigError, InvalidActionError, ModelFileError
from nearaccident.experts import (
    MODE_PARAMS,
    MODES,
    ModeSwitchingAgent,
    ScenarioConstants,
    ado_window,
    unpack,
)

LowLevel = Callable[[np.ndarray, int], float]
"""``policy(obs, mode_index) -> throttle`` in [-1, 1]."""


def action_to_mode(action: Any, modes: tuple[str, ...] = MODES) -> int:
    """The mode index of a ``Discrete(len(modes))`` action (int, numpy scalar or 1-element array).

    Raises:
        InvalidActionError: not an integer in ``[0, len(modes))``.
    """
    array = np.asarray(action)
    if (
        array.size != 1
        or not np.issubdtype(array.dtype, np.integer)
        and not (np.issubdtype(array.dtype, np.floating) and float(array.reshape(-1)[0]).is_integer())
    ):
        raise InvalidActionError(
            f"mode action {action!r} must be one integer in 0-{len(modes) - 1} ({', '.join(modes)})"
        )
    k = int(array.reshape(-1)[0])
    if not 0 <= k < len(modes):
        raise InvalidActionError(f"mode action {k} is out of range; expected 0-{len(modes) - 1} ({', '.join(modes)})")
    return k


class ModeSelectionEnv(gym.Wrapper):
    """A near-accident env whose action is a driving mode, held for ``interval`` steps.

    Args:
        env: a near-accident env (Box(1,) throttle action).
        low_level: ``policy(obs, mode_index) -> throttle``.
        interval: env steps per mode decision (>= 1).
        modes: the low level's mode names, in index order.

    ``info`` of each step adds ``mode`` (the name), ``low_level_steps`` and, on the
    last step, ``mode_counts`` (env steps driven in each mode this episode).
    """

    def __init__(self, env: gym.Env, low_level: LowLevel, interval: int = 1, modes: tuple[str, ...] = MODES) -> None:
        super().__init__(env)
        if not isinstance(interval, int) or interval < 1:
            raise ConfigError(f"interval must be a positive integer number of env steps, got {interval!r}")
        self.low_level = low_level
        self.interval = interval
        self.modes = tuple(modes)
        self.action_space = spaces.Discrete(len(self.modes))
        self._obs: np.ndarray | None = None
        self._counts = np.zeros(len(self.modes), dtype=np.int64)

    def reset(self, **kwargs: Any) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset the env and the mode counts."""
        self._obs, info = self.env.reset(**kwargs)
        self._counts[:] = 0
        return self._obs, info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Drive ``interval`` env steps in the chosen mode; rewards are summed."""
        mode = action_to_mode(action, self.modes)
        total, terminated, truncated, info, n = 0.0, False, False, {}, 0
        obs = self._obs
        for _ in range(self.interval):
            throttle = self.low_level(obs, mode)
            obs, reward, terminated, truncated, info = self.env.step(np.array([throttle], dtype=np.float32))
            total += float(reward)
            n += 1
            self._counts[mode] += 1
            if terminated or truncated:
                break
        self._obs = obs
        info = dict(info, mode=self.modes[mode], low_level_steps=n)
        if terminated or truncated:
            info["mode_counts"] = self._counts.copy()
        return obs, total, terminated, truncated, info


class HRLAgent(ModeSwitchingAgent):
    """High-level mode policy over a frozen low level, as one throttle agent.

    Args:
        mode_policy: anything with SB3's ``predict`` returning a mode index.
        low_level: ``policy(obs, mode_index) -> throttle``.
        interval: env steps per mode decision.
        modes: the low level's mode names, in index order.
    """

    def __init__(
        self, mode_policy: Any, low_level: LowLevel, interval: int = 1, modes: tuple[str, ...] = MODES
    ) -> None:
        self.mode_policy, self.low_level = mode_policy, low_level
        super().__init__(interval, modes)

    def choose_mode(self, observation: Any, deterministic: bool) -> int:
        """The mode policy's choice."""
        action, _ = self.mode_policy.predict(np.asarray(observation, dtype=np.float32), deterministic=deterministic)
        return action_to_mode(action, self.modes)

    def throttle(self, observation: Any, mode: int) -> float:
        """The low level's throttle in ``mode``."""
        return self.low_level(observation, mode)


def load_hrl(model_dir: str | Path, policy_name: str = "policy") -> HRLAgent:
    """Rebuild a trained hierarchy from its model directory.

    The directory holds ``policy`` (the SB3 mode policy; its stored ``extra`` gives the
    interval and the low level's kind) and either ``coil`` (demonstration-trained
    low level, whose file names its modes) or ``low_level`` (``hrl-scratch``'s
    RL-trained low level, in the seed's modes).

    Raises:
        ModelFileError: an unknown low level, or a mode policy whose number of actions is
            not the low level's number of modes.
    """
    from benchmarks.learners.sb3 import load_policy
    from nearaccident import coil

    policy = load_policy(model_dir, policy_name)
    extra = policy.config.get("extra", {})
    interval = int(extra.get("interval", 1))
    kind = extra.get("low_level", "coil")
    modes = MODES
    if kind == "coil":
        net = coil.load(model_dir)
        low, modes = net.numpy_policy(), net.modes or MODES
    elif kind == "rl":
        low = rl_low_level(load_policy(model_dir, "low_level"))
    else:
        raise ModelFileError(f"{model_dir}/{policy_name}.json: unknown low level {kind!r}; expected 'coil' or 'rl'")
    n_actions = getattr(policy.policy.action_space, "n", len(modes))
    if int(n_actions) != len(modes):
        raise ModelFileError(
            f"{model_dir}/{policy_name} chooses among {n_actions} modes but its low level has {len(modes)} ({modes})"
        )
    return HRLAgent(policy, low, interval, modes)


def rl_low_level(predictor: Any) -> LowLevel:
    """``policy(obs, mode)`` from an SB3 policy trained on :class:`ModeConditionedEnv`."""
    eye = np.eye(len(MODES), dtype=np.float32)

    def policy(obs: np.ndarray, mode: int) -> float:
        x = np.concatenate([np.asarray(obs, dtype=np.float32).reshape(-1), eye[mode]])
        action, _ = predictor.predict(x, deterministic=True)
        return float(np.clip(np.asarray(action).reshape(-1)[0], -1.0, 1.0))

    return policy


class ModeConditionedEnv(gym.Wrapper):
    """Training env of ``hrl-scratch``'s low level: one throttle policy for all modes, no demonstrations.

    Each episode draws a mode uniformly (from the env's ``np_random``). The
    observation is the seed observation followed by the mode's one-hot (Box(7,)).
    The reward is the env's reward minus ``margin_penalty`` for every step on which
    the two cars' conflict-zone windows (at the ego's *current* speed, see
    :mod:`nearaccident.experts`) are less than the mode's TTC margin apart while both
    still have the zone ahead or inside it: a timid mode is thereby asked to keep
    4 s, an aggressive one 0.5 s, with no expert ever consulted.

    Args:
        env: a near-accident env.
        margin_penalty: penalty per violating step.
    """

    def __init__(self, env: gym.Env, margin_penalty: float = 0.5) -> None:
        super().__init__(env)
        self.margin_penalty = margin_penalty
        low = np.concatenate([env.observation_space.low, np.zeros(len(MODES), dtype=np.float32)])
        high = np.concatenate([env.observation_space.high, np.ones(len(MODES), dtype=np.float32)])
        self.observation_space = spaces.Box(low=low, high=high, dtype=np.float32)
        self.mode = 0
        self.constants = ScenarioConstants.from_config(env.unwrapped.config)

    def _augment(self, obs: np.ndarray) -> np.ndarray:
        onehot = np.zeros(len(MODES), dtype=np.float32)
        onehot[self.mode] = 1.0
        return np.concatenate([np.asarray(obs, dtype=np.float32), onehot])

    def reset(self, **kwargs: Any) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset and draw this episode's mode."""
        obs, info = self.env.reset(**kwargs)
        self.constants = ScenarioConstants.from_config(self.env.unwrapped.config)  # reset may reconfigure
        self.mode = int(self.env.unwrapped.np_random.integers(len(MODES)))
        return self._augment(obs), dict(info, mode=MODES[self.mode])

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Step the env and subtract the margin penalty."""
        obs, reward, terminated, truncated, info = self.env.step(action)
        penalty = 0.0
        if not terminated and margin_violated(obs, MODE_PARAMS[MODES[self.mode]].margin, self.constants):
            penalty = self.margin_penalty
        return self._augment(obs), float(reward) - penalty, terminated, truncated, dict(info, margin_penalty=penalty)


def margin_violated(obs: Any, margin: float, constants: ScenarioConstants) -> bool:
    """Whether the cars' conflict-zone windows at constant speeds are under ``margin`` s apart.

    ``constants`` are those of the env the observation comes from (its crossing and
    conflict zone; :meth:`ScenarioConstants.from_config`).
    """
    crossing, r = constants.crossing_pos, constants.conflict_half_width
    ego_pos, v, ado_pos, va = unpack(obs)
    ado_in, ado_out = ado_window(ado_pos, va, crossing, r)
    past = ego_pos - crossing
    if ado_out <= 0.0 or past > r:
        return False
    if v <= 1e-6:
        return False  # a stopped ego keeps any margin
    ego_in, ego_out = (-r - past) / v, (r - past) / v
    gap = max(ado_in - ego_out, ego_in - ado_out)
    return gap < margin
