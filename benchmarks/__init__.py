"""drivebench's core: the agent protocol and registry, evaluation, and the runner.

The core knows no simulator: importing it imports neither suite.

>>> from benchmarks import agents, evaluate
"""

from __future__ import annotations

from benchmarks import agents
from benchmarks.agents import Agent, register
from benchmarks.evaluation import evaluate

__version__ = "0.1.0"

__all__ = ["Agent", "agents", "evaluate", "register", "__version__"]
