"""``drivebench perf SUITE``: time a suite's env against a baseline in the same process.

Each suite has a module here with ``add_arguments(parser)`` and ``run(args) -> int``.
Timing repeats a fixed workload several times and reports medians and their ratio:
the machine is shared and noisy, so single timings are not quoted.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable

SUITES: tuple[str, ...] = ("nearaccident", "racing")


def median_rate(work: Callable[[], int], repeats: int) -> tuple[float, list[float]]:
    """Run ``work`` (which returns a count of steps) ``repeats`` times.

    Returns:
        The median rate in steps per second, and every rate.
    """
    rates = []
    for _ in range(repeats):
        start = time.perf_counter()
        count = work()
        rates.append(count / (time.perf_counter() - start))
    return statistics.median(rates), rates
