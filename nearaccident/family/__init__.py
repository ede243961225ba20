"""The near-accident scenario family (H-ReIL's scenarios, plus a hidden-intent crossing).

Importing this package registers one Gymnasium env ID per scenario file in
``nearaccident/scenarios/`` (idempotently): a scenario is its data file alone. It reads
only each file's ``id`` (PyYAML), so it stays light: highway-env is imported when an
env is made, and the file is checked in full then
(:func:`nearaccident.family.config.load_scenario`). The env is
:class:`nearaccident.family.env.FamilyEnv`; see docs/nearaccident-family.md.
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import yaml

SCENARIO_DIR = Path(__file__).resolve().parent.parent / "scenarios"
"""Where the scenario files live: one ``*.yaml`` per env ID."""

ENTRY_POINT = "nearaccident.family.env:FamilyEnv"


def scenario_files(directory: Path = SCENARIO_DIR) -> list[Path]:
    """The scenario files of ``directory``, sorted by name."""
    return sorted(Path(directory).glob("*.yaml"))


def register_scenarios(directory: Path = SCENARIO_DIR) -> tuple[str, ...]:
    """Register every scenario file of ``directory`` with Gymnasium; return the env IDs, in file order.

    Raises:
        benchmarks.errors.DataFileError: a file is not YAML, has no ``id``, or has another file's ``id``.
    """
    from benchmarks.errors import DataFileError

    ids: list[str] = []
    for path in scenario_files(directory):
        try:
            data = yaml.safe_load(path.read_text(encoding="utf-8")) or {}
        except (UnicodeDecodeError, yaml.YAMLError) as exc:
            problem = " ".join(str(exc).split())
            raise DataFileError(f"scenario file {path} is not valid YAML ({problem}); fix the file") from exc
        env_id = data.get("id") if isinstance(data, dict) else None
        if not isinstance(env_id, str):
            raise DataFileError(f"scenario file {path} has no 'id: namespace/Name-v0' line; every scenario needs one")
        if env_id in ids:
            raise DataFileError(
                f"scenario file {path}: id {env_id!r} is already the id of another file in {directory}; "
                "give each scenario its own id"
            )
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=ENTRY_POINT, kwargs={"scenario": str(path)})
        ids.append(env_id)
    return tuple(ids)


FAMILY_ENV_IDS: tuple[str, ...] = register_scenarios()
"""The family's env IDs, one per scenario file."""

__all__ = ["FAMILY_ENV_IDS", "SCENARIO_DIR", "register_scenarios", "scenario_files"]
