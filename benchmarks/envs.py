"""Env IDs of the registered suites, and making them without importing every simulator."""

from __future__ import annotations

import warnings
from typing import Any

import gymnasium as gym

from benchmarks import plugins
from benchmarks.errors import UnknownEnvError


def ensure_registered(env_id: str) -> None:
    """Import the module of the suite owning ``env_id`` that registers it (if any suite does)."""
    suite = plugins.suite_for(env_id)
    if suite is not None:
        suite.load_envs()


def env_ids() -> list[str]:
    """Every env ID of every registered suite."""
    return sorted(env_id for suite in plugins.suites() for env_id in suite.env_ids())


def make(env_id: str, **kwargs: Any) -> gym.Env:
    """``gymnasium.make`` for a drivebench env ID, importing its suite first.

    Raises:
        UnknownEnvError: the ID is not registered; the message lists the known IDs.
    """
    ensure_registered(env_id)
    if env_id not in gym.registry:
        raise UnknownEnvError(f"unknown env {env_id!r}. Known drivebench envs: {', '.join(env_ids())}")
    with warnings.catch_warnings():
        # A v0 kept beside its v1 is a benchmark of its own (the paper's observation), not an outdated
        # version: gymnasium's "is out of date" notice, once per cell, would only clutter a sweep's log.
        warnings.filterwarnings(
            "ignore", message=".*is out of date. You should consider upgrading", category=DeprecationWarning
        )
        return gym.make(env_id, **kwargs)
