"""Registers the racing agents with :mod:`benchmarks.agents`: ``heuristic``."""

from __future__ import annotations

from benchmarks.agents import register
from racing.heuristic import HeuristicDriver


def _heuristic() -> HeuristicDriver:
    """Scripted driver: pure pursuit on the centreline, corner speeds from the turn ahead."""
    return HeuristicDriver()


register("heuristic", _heuristic, envs="racing/*")
