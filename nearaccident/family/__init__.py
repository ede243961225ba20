"""The near-accident scenario family (H-ReIL's scenarios, plus a hidden-intent crossing).

Importing this package registers one Gymnasium env ID per scenario file in
``nearaccident/scenarios/`` (idempotently): a scenario is its data file alone. The env
is :class:`nearaccident.family.env.FamilyEnv`; see docs/nearaccident-family.md.
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym

from nearaccident.family.config import SCENARIO_DIR, load_scenario, scenario_files


def register_scenarios(directory: Path = SCENARIO_DIR) -> tuple[str, ...]:
    """Register every scenario file of ``directory`` with Gymnasium; return the env IDs, in file order."""
    ids = []
    for path in scenario_files(Path(directory)):
        scenario = load_scenario(path)
        if scenario.env_id not in gym.registry:
            gym.register(id=scenario.env_id, entry_point="nearaccident.family.env:FamilyEnv",
                         kwargs={"scenario": str(path)})
        ids.append(scenario.env_id)
    return tuple(ids)


FAMILY_ENV_IDS = register_scenarios()

__all__ = ["FAMILY_ENV_IDS", "register_scenarios"]
