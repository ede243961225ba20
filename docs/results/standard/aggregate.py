"""Rebuild runs/std's aggregates over every cell both standard invocations ran."""
from benchmarks.runner.leaderboard import write_outputs
from benchmarks.runner.plots import write_plots
from benchmarks.runner.suites import load_suite

suite = load_suite("standard")
cells = suite.cells(envs=["nearaccident/Intersection-v0"]) + suite.cells(
    envs=["racing/Oval-v0", "racing/Circuit-v0"], agents=["heuristic", "random"])
result = write_outputs("runs/std", cells)
write_plots("runs/std", cells, result["leaderboard"])
print(len(cells), "cells,", len(result["runs"]), "runs")
