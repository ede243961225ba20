"""``drivebench perf SUITE``: time a suite's env against a baseline in the same process.

A suite's perf module (:attr:`benchmarks.plugins.Suite.perf`) has
``add_arguments(parser)`` and ``measure(args) -> PerfResult``. The machine is shared
and noisy, so no single timing is quoted:

- every variant is timed ``repeats`` times, interleaved: each repeat times every
  variant in turn (:func:`timed_repeats`), so a change of load hits all of them;
- a speed is the median of its samples;
- a ratio is the median of the per-repeat ratios of two variants.

``drivebench perf SUITE --out FILE`` also writes the figures as JSON, from which
``drivebench report`` generates the README's perf tables::

    {"suite": str, "command": str, "date": ISO 8601 str,
     "machine": {"cpus": int, "platform": str, "python": str, "loadavg": [1, 5, 15 min]},
     "repeats": int,
     "rows": [{"name", "label", "steps_per_s" (median), "unit", "samples": [...]}],
     "ratios": [{"name", "label", "numerator" (a row name), "denominator" (a row name),
                 "median", "per_repeat": [...]}]}
"""

from __future__ import annotations

import datetime as _dt
import os
import platform
import statistics
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from benchmarks.errors import ConfigError

UNITS = ("env-steps/s", "agent-steps/s")
"""``env-steps/s``: ``env.step`` calls; ``agent-steps/s``: env steps x live agents."""


def timed_repeats(
    works: Mapping[str, Callable[[], int]],
    repeats: int,
    clock: Callable[[], float] = time.perf_counter,
) -> dict[str, list[float]]:
    """Time every work once per repeat, in the order given, ``repeats`` times.

    Args:
        works: ``{name: work}``; ``work()`` runs a fixed workload and returns how many
            steps it took.
        repeats: rounds of timings.
        clock: seconds, monotonic (a parameter for tests).

    Returns:
        ``{name: [steps per second of each repeat]}``.

    Raises:
        ConfigError: ``repeats`` is below 1, or a work returned no steps.
    """
    if isinstance(repeats, bool) or not isinstance(repeats, int) or repeats < 1:
        raise ConfigError(f"repeats must be an int >= 1 (e.g. --repeats 5), got {repeats!r}")
    rates: dict[str, list[float]] = {name: [] for name in works}
    for _ in range(repeats):
        for name, work in works.items():
            start = clock()
            count = work()
            elapsed = clock() - start
            if count < 1:
                raise ConfigError(f"perf workload {name!r} ran {count!r} steps; give it --steps >= 1")
            rates[name].append(count / elapsed)
    return rates


@dataclass(frozen=True)
class Row:
    """One timed variant.

    Attributes:
        name: stable key, e.g. ``"ours"`` (ratios refer to it).
        label: what was timed, for tables.
        unit: one of :data:`UNITS`.
        samples: steps per second of each repeat, in repeat order.
    """

    name: str
    label: str
    unit: str
    samples: tuple[float, ...]

    def __post_init__(self) -> None:
        if self.unit not in UNITS:
            raise ConfigError(f"perf row {self.name!r}: unit must be one of {UNITS}, got {self.unit!r}")
        if not self.samples:
            raise ConfigError(f"perf row {self.name!r} has no samples")

    @property
    def steps_per_s(self) -> float:
        """The median of the samples."""
        return float(statistics.median(self.samples))


@dataclass(frozen=True)
class Ratio:
    """How many times faster ``numerator`` ran than ``denominator``, repeat by repeat.

    Build it with :meth:`PerfResult.build`, which divides the rows' samples.
    """

    name: str
    label: str
    numerator: str
    denominator: str
    per_repeat: tuple[float, ...]

    @property
    def median(self) -> float:
        """The median of the per-repeat ratios."""
        return float(statistics.median(self.per_repeat))


@dataclass(frozen=True)
class PerfResult:
    """What a suite's ``measure(args)`` returns: the rows, the ratios, and how to read them.

    Attributes:
        title: lines printed above the table (the workload).
        repeats: timings per row.
        rows: the timed variants.
        ratios: ratios between rows.
    """

    title: tuple[str, ...]
    repeats: int
    rows: tuple[Row, ...]
    ratios: tuple[Ratio, ...] = ()

    @classmethod
    def build(
        cls,
        title: Sequence[str],
        rows: Sequence[Row],
        ratios: Sequence[tuple[str, str, str, str]] = (),
    ) -> PerfResult:
        """A result whose ratios are computed from the rows' samples.

        Args:
            title: lines above the table.
            rows: rows timed with the same number of repeats.
            ratios: ``(name, label, numerator row, denominator row)``; the ratio of
                repeat ``i`` is ``numerator.samples[i] / denominator.samples[i]``,
                so the two rows must have been timed interleaved.

        Raises:
            ConfigError: rows differ in repeats, or a ratio names an unknown row.
        """
        repeats = {len(r.samples) for r in rows}
        if len(repeats) != 1:
            raise ConfigError(f"perf rows must share one number of repeats, got {sorted(repeats)}")
        by_name = {r.name: r for r in rows}
        built = []
        for name, label, num, den in ratios:
            missing = [n for n in (num, den) if n not in by_name]
            if missing:
                raise ConfigError(f"perf ratio {name!r} names unknown row(s) {missing}; rows: {list(by_name)}")
            per_repeat = tuple(a / b for a, b in zip(by_name[num].samples, by_name[den].samples, strict=True))
            built.append(Ratio(name, label, num, den, per_repeat))
        return cls(tuple(title), repeats.pop(), tuple(rows), tuple(built))

    def table(self) -> str:
        """The plain-text table ``drivebench perf`` prints."""
        lines = [*self.title, f"(median of {self.repeats} interleaved timings, one process)"]
        width = max(len(x.label) for x in (*self.rows, *self.ratios))
        for r in self.rows:
            lines.append(f"  {r.label:<{width}}  {r.steps_per_s:10.0f} {r.unit}")
        for q in self.ratios:
            lines.append(f"  {q.label:<{width}}  {q.median:9.1f}x")
        return "\n".join(lines)

    def to_json(self, suite: str, command: str) -> dict[str, Any]:
        """The JSON document of ``--out`` (schema in the module docstring)."""
        return {
            "suite": suite,
            "command": command,
            "date": _dt.datetime.now(_dt.UTC).replace(microsecond=0).isoformat(),
            "machine": machine(),
            "repeats": self.repeats,
            "rows": [
                {
                    "name": r.name,
                    "label": r.label,
                    "steps_per_s": r.steps_per_s,
                    "unit": r.unit,
                    "samples": list(r.samples),
                }
                for r in self.rows
            ],
            "ratios": [
                {
                    "name": q.name,
                    "label": q.label,
                    "numerator": q.numerator,
                    "denominator": q.denominator,
                    "median": q.median,
                    "per_repeat": list(q.per_repeat),
                }
                for q in self.ratios
            ],
        }


def machine() -> dict[str, Any]:
    """Where the timings ran: CPU count, platform, Python, and the load average then."""
    return {
        "cpus": os.cpu_count(),
        "platform": platform.platform(),
        "python": platform.python_version(),
        "loadavg": [round(x, 2) for x in os.getloadavg()],
    }


def write_json(path: str | Path, result: PerfResult, suite: str, command: str) -> Path:
    """Atomically write ``result`` as the JSON of ``drivebench perf --out``."""
    from benchmarks.io import atomic_write_json

    return atomic_write_json(path, result.to_json(suite, command))
