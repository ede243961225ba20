"""Env IDs of the drivebench suites, and making them without importing every simulator."""

from __future__ import annotations

import importlib
from typing import Any

import gymnasium as gym

from benchmarks.errors import UnknownEnvError

SUITES: tuple[str, ...] = ("nearaccident", "racing")
"""Suite packages. Importing one registers its env IDs, which start with ``<suite>/``."""


def ensure_registered(env_id: str) -> None:
    """Import the suite package that registers ``env_id`` (``nearaccident/...`` etc.)."""
    namespace = env_id.split("/", 1)[0]
    if namespace in SUITES:
        importlib.import_module(namespace)


def env_ids() -> list[str]:
    """Every env ID of every suite."""
    for suite in SUITES:
        importlib.import_module(suite)
    return sorted(
        env_id for env_id in gym.registry if env_id.split("/", 1)[0] in SUITES
    )


def make(env_id: str, **kwargs: Any) -> gym.Env:
    """``gymnasium.make`` for a drivebench env ID, importing its suite first.

    Raises:
        UnknownEnvError: the ID is not registered; the message lists the known IDs.
    """
    ensure_registered(env_id)
    if env_id not in gym.registry:
        raise UnknownEnvError(
            f"unknown env {env_id!r}. Known drivebench envs: {', '.join(env_ids())}"
        )
    return gym.make(env_id, **kwargs)
