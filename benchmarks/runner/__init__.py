"""The runner: suites -> cells -> sweeps (local or Ray) -> CSVs, leaderboard, plots.

Python API::

    from benchmarks.runner import load_suite, run_sweep

    suite = load_suite("smoke")
    result = run_sweep(suite.cells(agents=["my-agent"]), "runs/mine")
    print(result.leaderboard)

The data flow of one cell: suite YAML -> cell (env, agent, seed) -> train -> model
directory -> evaluate -> episode records -> CSV -> statistics -> leaderboard.
"""

from __future__ import annotations

from benchmarks.runner.cells import Cell, run_cell
from benchmarks.runner.suites import Suite, load_suite, parse_suite, suite_names
from benchmarks.runner.sweep import SweepResult, run_sweep

__all__ = ["Cell", "Suite", "SweepResult", "load_suite", "parse_suite", "run_cell", "run_sweep", "suite_names"]
