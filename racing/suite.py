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
        # The race's own figures (racing.metrics.race_metrics), over every car of a self-play race.
        Metric("cars_finished", "mean", "cars_finished", True, "count"),
        Metric("all_finished_rate", "mean", "all_finished", True),
        Metric("border_per_lap", "mean", "border_per_lap", False, "count"),
        Metric("car_per_lap", "mean", "car_per_lap", False, "count"),
        Metric("overtakes", "mean", "race_overtakes", True, "count"),
        Metric("gap_m", "mean", "gap_m", True, "m"),
    ),
    headline=("border_collisions", "car_collisions", "race_time_s", "dnf_rate"),
    key=("race_time_s",),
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
