"""The near-accident suite: an ego car crossing an intersection in front of a car that never yields.

Importing this package registers ``nearaccident/Intersection-v0`` with Gymnasium
(idempotently). Its agents register with :mod:`benchmarks.agents` when
:mod:`nearaccident.agents` is imported, which the registry does on demand.
"""

from __future__ import annotations

import gymnasium as gym

ENV_IDS: tuple[str, ...] = ("nearaccident/Intersection-v0",)

if "nearaccident/Intersection-v0" not in gym.registry:
    gym.register(id="nearaccident/Intersection-v0", entry_point="nearaccident.env:NearAccidentEnv")

__all__ = ["ENV_IDS"]
