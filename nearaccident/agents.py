"""Registers the near-accident agents with :mod:`benchmarks.agents`.

Scripted references live here; the learned agents (experts, CoIL, hierarchy) add
themselves from their own modules.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from benchmarks.agents import register

ENVS = "nearaccident/*"


class ConstantThrottle:
    """Holds one throttle value for the whole episode."""

    def __init__(self, throttle: float) -> None:
        self.action = np.array([throttle], dtype=np.float32)

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Return the constant throttle."""
        return self.action.copy(), state


def coast() -> ConstantThrottle:
    """Throttle 0: keep the starting 10 m/s."""
    return ConstantThrottle(0.0)


def full_throttle() -> ConstantThrottle:
    """Throttle 1 at every step: 5 m/s^2 up to the 20 m/s clamp."""
    return ConstantThrottle(1.0)


register("coast", coast, envs=ENVS)
register("full-throttle", full_throttle, envs=ENVS)
