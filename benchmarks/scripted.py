"""Scripted agents that work on any env: ``random`` (registered by :mod:`benchmarks.agents`)."""

from __future__ import annotations

import copy
from typing import Any

import gymnasium as gym
import numpy as np


class RandomAgent:
    """Uniform random actions from the env's action space (seeded)."""

    def __init__(self, action_space: gym.Space, seed: int = 0) -> None:
        if action_space is None:
            raise ValueError("the random agent needs the env's action_space")
        self.action_space = copy.deepcopy(action_space)  # never reseed the env's own space
        self.action_space.seed(seed)

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[Any, Any]:
        """Sample an action; ``deterministic`` is ignored (random is the point)."""
        return self.action_space.sample(), state
