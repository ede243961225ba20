"""Run-level metrics: what one cell's episode records aggregate to, per env family.

A :class:`MetricSpec` names the leaderboard metrics of an env family (the part of
the env ID before ``/``) and how each is derived from episode records, generically:

- ``rate``: the fraction of episodes whose ``outcome`` equals ``source``;
- ``mean``: the mean over episodes of the numeric column ``source`` (NaN and
  missing values are skipped; booleans count as 0/1, so ``dnf`` gives ``dnf_rate``);
- every column starting with one of ``prefixes`` (e.g. ``mode_share_``) is averaged
  under its own name.

Families without a spec get the rate of every outcome seen plus ``mean_return``.
Register a spec for a new family with :func:`register_metrics`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True)
class Metric:
    """One leaderboard metric.

    Attributes:
        name: column name in ``runs.csv`` and ``leaderboard.csv``.
        kind: ``"rate"`` (fraction of episodes with outcome ``source``) or
            ``"mean"`` (mean of episode column ``source``).
        source: the outcome (for rates) or episode column (for means).
        higher_is_better: direction, used by ``compare`` and the bar charts.
        unit: unit shown in docs and plots (``""``, ``"s"``, ``"count"``...).
    """

    name: str
    kind: str
    source: str
    higher_is_better: bool = True
    unit: str = ""

    def __post_init__(self) -> None:
        if self.kind not in ("rate", "mean"):
            raise ValueError(f"Metric.kind must be 'rate' or 'mean', got {self.kind!r}")


@dataclass(frozen=True)
class MetricSpec:
    """The metrics of one env family.

    Attributes:
        metrics: the fixed metrics, in display order.
        prefixes: episode columns starting with these are averaged under their own
            name (higher is better is unknown for them: treated as informative only).
        headline: metric names that get a bar chart.
    """

    metrics: tuple[Metric, ...]
    prefixes: tuple[str, ...] = ()
    headline: tuple[str, ...] = field(default=())

    def metric(self, name: str) -> Metric | None:
        """The fixed metric called ``name``, if any."""
        for m in self.metrics:
            if m.name == name:
                return m
        return None


NEARACCIDENT = MetricSpec(
    metrics=(
        Metric("success_rate", "rate", "success", True),
        Metric("collision_rate", "rate", "collision", False),
        Metric("timeout_rate", "rate", "timeout", False),
        Metric("mean_time_s", "mean", "time_s", False, "s"),
        Metric("mean_return", "mean", "return", True),
    ),
    prefixes=("mode_share_",),
    headline=("success_rate", "collision_rate", "mean_time_s"),
)

RACING = MetricSpec(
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

_SPECS: dict[str, MetricSpec] = {"nearaccident": NEARACCIDENT, "racing": RACING}


def register_metrics(family: str, spec: MetricSpec) -> None:
    """Set the metric spec of env family ``family`` (the env-ID prefix before ``/``)."""
    _SPECS[family] = spec


def spec_for(env_id: str) -> MetricSpec | None:
    """The metric spec of ``env_id``'s family, or ``None`` for the generic fallback."""
    return _SPECS.get(env_id.split("/", 1)[0])


def _number(value: Any) -> float | None:
    if isinstance(value, bool):
        return float(value)
    if isinstance(value, int | float):
        value = float(value)
        return None if math.isnan(value) else value
    if isinstance(value, str) and value:
        try:
            number = float(value)
        except ValueError:
            lowered = value.lower()
            if lowered in ("true", "false"):
                return 1.0 if lowered == "true" else 0.0
            return None
        return None if math.isnan(number) else number
    return None


def _mean(records: Sequence[Mapping[str, Any]], column: str) -> float:
    values = [v for v in (_number(r.get(column)) for r in records) if v is not None]
    return math.fsum(values) / len(values) if values else math.nan


def run_metrics(env_id: str, records: Sequence[Mapping[str, Any]]) -> dict[str, float]:
    """The run-level metrics of one cell's episode records, in display order.

    Args:
        env_id: the env the records come from (selects the family's spec).
        records: episode records, as from :func:`benchmarks.evaluation.evaluate`.

    Returns:
        ``{metric name: value}``; a mean over no numeric values is NaN.
    """
    if not records:
        raise ValueError(f"no episode records to aggregate for {env_id!r}")
    n = len(records)
    spec = spec_for(env_id)
    out: dict[str, float] = {}
    if spec is None:
        for outcome in sorted({str(r["outcome"]) for r in records}):
            out[f"{outcome}_rate"] = sum(str(r["outcome"]) == outcome for r in records) / n
        out["mean_return"] = _mean(records, "return")
        return out
    for m in spec.metrics:
        if m.kind == "rate":
            out[m.name] = sum(str(r["outcome"]) == m.source for r in records) / n
        else:
            out[m.name] = _mean(records, m.source)
    prefixed = sorted({k for r in records for k in r if k.startswith(spec.prefixes)}) if spec.prefixes else []
    for column in prefixed:
        out[column] = _mean(records, column)
    return out


def higher_is_better(env_id: str, metric: str) -> bool | None:
    """Direction of ``metric`` on ``env_id``: ``True``, ``False``, or ``None`` if unknown."""
    spec = spec_for(env_id)
    if spec is not None:
        m = spec.metric(metric)
        if m is not None:
            return m.higher_is_better
        return None
    if metric == "mean_return" or metric == "success_rate":
        return True
    if metric.endswith("_rate") and metric in ("collision_rate", "timeout_rate"):
        return False
    return None
