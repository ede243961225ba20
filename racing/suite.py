"""What the racing suite brings to drivebench (entry point ``drivebench.suites``).

Light on purpose: it names modules, it does not import them, so discovering the
suite (``drivebench --help``) imports neither pymunk nor the agents.
"""

from __future__ import annotations

from benchmarks.metrics import Metric, MetricSpec
from benchmarks.plugins import Suite

METRICS = MetricSpec(
    metrics=(
        Metric("border_collisions", "mean", "border_collisions", False, "count"),
        Metric("car_collisions", "mean", "car_collisions", False, "count"),
        Metric("race_time_s", "mean", "race_time_s", False, "s"),
        Metric("lap_time_s", "mean", "lap_time_s", False, "s"),
        Metric("dnf_rate", "mean", "dnf", False),
        Metric("mean_return", "mean", "return", True),
    ),
    headline=("border_collisions", "car_collisions", "race_time_s", "dnf_rate"),
)

SUITE = Suite(
    name="racing",
    env_prefix="racing",
    envs_module="racing",
    agents_module="racing.agents",
    metrics=METRICS,
    perf="racing.perf",
    description="five cars on a top-down pymunk track",
    report_module="racing.report",
)
