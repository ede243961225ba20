"""What the near-accident suite brings to drivebench (entry point ``drivebench.suites``).

Light on purpose: it names modules, it does not import them, so discovering the
suite (``drivebench --help``) imports neither highway-env nor the agents.
"""

from __future__ import annotations

from benchmarks.metrics import Metric, MetricSpec
from benchmarks.plugins import Suite

METRICS = MetricSpec(
    metrics=(
        Metric("success_rate", "rate", "success", True),
        Metric("collision_rate", "rate", "collision", False),
        Metric("timeout_rate", "rate", "timeout", False),
        Metric("mean_time_s", "mean", "time_s", False, "s"),
        Metric("mean_return", "mean", "return", True),
        Metric("score", "mean", "score", True, "s"),  # the family's -time - collision_cost_s x collision
    ),
    prefixes=("mode_share_",),  # the hierarchical agents' share of each mode
    headline=("success_rate", "collision_rate", "mean_time_s", "score"),
    key=("score", "success_rate"),  # the family's score; the seed scenario has none
)

SUITE = Suite(
    name="nearaccident",
    env_prefix="nearaccident",
    envs_module="nearaccident",
    agents_module="nearaccident.agents",
    metrics=METRICS,
    perf="nearaccident.perf",
    description="an ego car crossing an intersection in front of a car that never yields",
    report_module="nearaccident.report",
)
