"""Run-level metrics: what one cell's episode records aggregate to, per suite.

A :class:`MetricSpec` names the leaderboard metrics of a suite's envs and how each is
derived from episode records, generically:

- ``rate``: the fraction of episodes whose ``outcome`` equals ``source``;
- ``mean``: the mean over episodes of the numeric column ``source`` (NaN and
  missing values are skipped; booleans count as 0/1, so ``dnf`` gives ``dnf_rate``);
- every column starting with one of ``prefixes`` (e.g. ``mode_share_``) is averaged
  under its own name.

A suite brings its spec as :attr:`benchmarks.plugins.Suite.metrics`. Envs of no suite,
or of a suite without a spec, get the rate of every outcome seen plus ``mean_return``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from benchmarks.errors import ConfigError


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
            raise ConfigError(
                f"metric {self.name!r}: kind must be 'rate' (an outcome's share) or 'mean' "
                f"(a column's mean), got {self.kind!r}"
            )


@dataclass(frozen=True)
class MetricSpec:
    """The leaderboard metrics of one suite.

    Attributes:
        metrics: the fixed metrics, in display order.
        prefixes: episode columns starting with these are averaged under their own
            name (higher is better is unknown for them: treated as informative only).
        headline: metric names that get a plot.
        key: the env's one figure in ``drivebench run``'s terminal summary, in order of
            preference: the first with a value on that env is shown (default: the headline's,
            then every metric, in order).
    """

    metrics: tuple[Metric, ...]
    prefixes: tuple[str, ...] = ()
    headline: tuple[str, ...] = field(default=())
    key: tuple[str, ...] = field(default=())

    def __post_init__(self) -> None:
        names = [m.name for m in self.metrics]
        unknown = [h for h in (*self.headline, *self.key) if h not in names]
        if unknown:
            raise ConfigError(
                f"headline or key metric(s) {', '.join(map(repr, unknown))} are not among the spec's "
                f"metrics ({', '.join(names)}); add them to metrics or drop them from headline and key"
            )

    def metric(self, name: str) -> Metric | None:
        """The fixed metric called ``name``, if any."""
        for m in self.metrics:
            if m.name == name:
                return m
        return None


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


def run_metrics(records: Sequence[Mapping[str, Any]], spec: MetricSpec | None) -> dict[str, float]:
    """The run-level metrics of one cell's episode records, in display order.

    Args:
        records: episode records, as from :func:`benchmarks.evaluation.evaluate`.
        spec: the metrics of the records' suite
            (:func:`benchmarks.plugins.metrics_for`), or ``None`` for the generic ones.

    Returns:
        ``{metric name: value}``; a mean over no numeric values is NaN.
    """
    if not records:
        raise ValueError("no episode records to aggregate")
    n = len(records)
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


def higher_is_better(spec: MetricSpec | None, metric: str) -> bool | None:
    """Direction of ``metric`` under ``spec``: ``True``, ``False``, or ``None`` if unknown."""
    if spec is not None:
        m = spec.metric(metric)
        if m is not None:
            return m.higher_is_better
        return None
    if metric in ("mean_return", "success_rate"):
        return True
    if metric in ("collision_rate", "timeout_rate"):
        return False
    return None
