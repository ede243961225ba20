"""The near-accident suite: an ego car crossing an intersection in front of a car that never yields.

Importing this package registers ``nearaccident/Intersection-v0`` and every scenario
of the family in ``nearaccident/scenarios/`` (:mod:`nearaccident.family`: one data file
per env ID) with Gymnasium (idempotently). Its agents register with :mod:`benchmarks.agents` when
:mod:`nearaccident.agents` is imported, which the registry does on demand.
"""

from __future__ import annotations

import gymnasium as gym

from nearaccident.family import FAMILY_ENV_IDS

SEED_ENV_ID = "nearaccident/Intersection-v0"
"""The seed report's scenario, fully observed."""

if SEED_ENV_ID not in gym.registry:
    gym.register(id=SEED_ENV_ID, entry_point="nearaccident.env:NearAccidentEnv")

ENV_IDS: tuple[str, ...] = (SEED_ENV_ID, *FAMILY_ENV_IDS)

__all__ = ["ENV_IDS", "FAMILY_ENV_IDS", "SEED_ENV_ID"]
