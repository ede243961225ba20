"""drivebench's core: the agent protocol and registry, the suite registry, evaluation.

The core knows no simulator: suites announce themselves (:mod:`benchmarks.plugins`),
and importing the core imports none of them.

>>> from benchmarks import agents, evaluate, register, register_suite
"""

from __future__ import annotations

from benchmarks import agents
from benchmarks.agents import Agent, register
from benchmarks.evaluation import evaluate
from benchmarks.plugins import Suite, register_suite

__version__ = "0.1.0"

__all__ = ["Agent", "Suite", "agents", "evaluate", "register", "register_suite", "__version__"]
