"""What the racing pages compute from the runner's outputs: comparisons, ratios, targets.

Library code over rows of ``runs.csv`` and ``episodes.csv`` (dicts of strings, as
:func:`benchmarks.io.read_csv` gives them, or of numbers); the report sections
(:mod:`racing.report`) only place its results in a page.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from benchmarks.stats import t_interval

Row = Mapping[str, Any]


def number(value: Any) -> float:
    """A CSV cell as a float; empty and non-numeric cells are NaN."""
    if value is None or value == "":
        return math.nan
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def by_seed(rows: Iterable[Row], env: str, agent: str) -> dict[int, list[Row]]:
    """The rows of (``env``, ``agent``) by training seed, in seed order."""
    out: dict[int, list[Row]] = {}
    for r in rows:
        if r["env"] == env and r["agent"] == agent:
            out.setdefault(int(r["seed"]), []).append(r)
    return dict(sorted(out.items()))


def seed_ratios(runs: Iterable[Row], env: str, agent: str, reference: str, metric: str) -> dict[int, float]:
    """Per training seed with a finite value for both: ``agent``'s ``metric`` over ``reference``'s, same seed."""
    rows = list(runs)
    a = {s: number(rs[0][metric]) for s, rs in by_seed(rows, env, agent).items()}
    b = {s: number(rs[0][metric]) for s, rs in by_seed(rows, env, reference).items()}
    return {s: a[s] / b[s] for s in a if s in b and math.isfinite(a[s]) and math.isfinite(b[s])}


def same_race_ratios(episodes: Iterable[Row], env: str, agent: str, reference: str = "heuristic") -> dict[int, float]:
    """Per training seed: the mean over races of ``agent``'s race time over ``reference``'s on the same race.

    The same race is the same training seed and ``episode_seed`` (same track, grid and jitter).
    Races where either has no finisher are left out; a seed with none left is NaN.
    """
    rows = list(episodes)
    ref = {
        (s, r["episode_seed"]): number(r["race_time_s"]) for s, rs in by_seed(rows, env, reference).items() for r in rs
    }
    out = {}
    for s, rs in by_seed(rows, env, agent).items():
        ratios = []
        for r in rs:
            t, h = number(r["race_time_s"]), ref.get((s, r["episode_seed"]), math.nan)
            if math.isfinite(t) and math.isfinite(h):
                ratios.append(t / h)
        out[s] = math.fsum(ratios) / len(ratios) if ratios else math.nan
    return out


def interval(values: Iterable[float]) -> tuple[float, float]:
    """Mean and 95 % Student-t half-width over the finite ``values`` (NaN half-width below two)."""
    return t_interval([v for v in values if math.isfinite(v)])


def curve_phases(curve: Sequence[Row]) -> dict[str, float] | None:
    """A training curve's mean return and laps early (first third of its steps) and late (last fifth).

    ``curve``: rows of a ``training_curve.csv`` (``timesteps``, ``mean_return``, ``mean_laps``);
    rows without a return are skipped. None if no row has one.
    """
    rows = [r for r in curve if math.isfinite(number(r.get("mean_return")))]
    if not rows:
        return None
    end = max(number(r["timesteps"]) for r in rows)
    out: dict[str, float] = {"timesteps": end}
    for phase, keep in (("early", lambda t: t <= end / 3), ("late", lambda t: t >= 0.8 * end)):
        for column, name in (("mean_return", "return"), ("mean_laps", "laps")):
            values = [number(r.get(column)) for r in rows if keep(number(r["timesteps"]))]
            values = [v for v in values if math.isfinite(v)]
            out[f"{phase}_{name}"] = math.fsum(values) / len(values) if values else math.nan
    return out


def first_lap(curve: Sequence[Row]) -> float:
    """Training steps of the first curve row whose car-episodes completed a lap on average; inf if none did."""
    return next((number(r["timesteps"]) for r in curve if number(r.get("mean_laps")) > 0), math.inf)


def generalisation_table(
    runs: Sequence[Row],
    episodes: Sequence[Row],
    cells: Mapping[tuple[str, str], str | None],
    agents: Sequence[str] | Mapping[str, Sequence[str]],
) -> dict[tuple[str, str, str], dict[str, dict[int, float]]]:
    """The generalisation table: (trained on, agent, raced on) -> column -> seed -> value.

    ``cells`` maps (trained on, raced on) to its env (:data:`racing.generalisation.CELLS`);
    ``agents`` are every model set's agents, or each set's (:data:`racing.generalisation.AGENTS`).
    A cell whose env has no runs of an agent is left out. The reference (heuristic) row of
    each raced-on track set is under trained-on ``"heuristic"``, from the procedural envs.
    """
    from racing.generalisation import REFERENCE

    def of(trained: str) -> Sequence[str]:
        return agents.get(trained, ()) if isinstance(agents, Mapping) else agents

    out: dict[tuple[str, str, str], dict[str, dict[int, float]]] = {}
    keys = [(REFERENCE, REFERENCE, raced, env) for (t, raced), env in cells.items() if t == "procedural-v1" and env]
    keys += [(t, a, raced, env) for (t, raced), env in cells.items() if env for a in of(t)]
    for trained, agent, raced, env in keys:
        seeds = by_seed(runs, env, agent)
        if not seeds:
            continue
        per = {s: rs[0] for s, rs in seeds.items()}
        out[(trained, agent, raced)] = {
            "cars_finished": {s: 1.0 - number(r["dnf_rate"]) for s, r in per.items()},
            "all_finished": {s: number(r.get("all_finished_rate")) for s, r in per.items()},
            "border_per_lap": {s: number(r.get("border_per_lap")) for s, r in per.items()},
            "car_per_lap": {s: number(r.get("car_per_lap")) for s, r in per.items()},
            "time_ratio": same_race_ratios(episodes, env, agent, REFERENCE),
        }
    return out


def general_targets(
    table: Mapping[tuple[str, str, str], Mapping[str, Mapping[int, float]]],
    minutes: Sequence[float],
    fmt: Any,
) -> list[tuple[str, str, bool]]:
    """The generalisation targets for ``sac`` trained on procedural tracks: (target, measured, met).

    ``minutes``: each seed's training and selection time; ``fmt(values)`` formats a mean ± half-width.
    """
    if not any(k[:2] == ("procedural-v1", "sac") for k in table):
        return [("every target (no procedural `sac` model raced yet)", "not measured", False)]

    def col(raced: str, column: str, trained: str = "procedural-v1") -> list[float]:
        return list(table.get((trained, "sac", raced), {}).get(column, {}).values())

    def mean(values: Sequence[float]) -> float:
        return interval(values)[0]

    out = []
    for raced, label in (("heldout", "held-out generated"), ("circuit", "circuit")):
        cars, border = col(raced, "cars_finished"), col(raced, "border_per_lap")
        if not cars:
            out.append((f"the {label} tracks' targets", "not raced yet", False))
            continue
        out.append((f"at least 95 % of cars finish ({label})", fmt(cars, 3), mean(cars) >= 0.95))
        out.append((f"at most 0.2 border contacts per lap ({label})", fmt(border, 3), mean(border) <= 0.2))
    circuit = col("circuit", "time_ratio")
    if circuit:
        out.append(("faster than the heuristic on the circuit (time ratio < 1)", fmt(circuit, 3), mean(circuit) < 1.0))
    own, oval = col("oval", "time_ratio"), col("oval", "time_ratio", "oval-v0")
    if own and oval:
        rel = mean(own) / mean(oval)
        out.append(
            (
                "on the oval, within 1.10x the oval-trained sac's race time",
                f"{rel:.3f}x (time ratios {fmt(own, 3)} against {fmt(oval, 3)})",
                rel <= 1.10,
            )
        )
    out.append(
        (
            "training and selection within 60 min on the 2-core machine",
            f"{fmt(minutes, 1)} min (per seed {' / '.join(f'{m:.1f}' for m in minutes)})",
            bool(minutes) and max(minutes) <= 60,
        )
    )
    return out


RACER_TARGETS: dict[str, float] = {"cars_finished": 0.97, "border_per_lap": 0.3, "time_ratio": 0.95, "minutes": 45.0}
"""The targets of the learners of the scripted driver: at least 97 % of cars finish, at most 0.3 border
contacts per car-lap and a race time of at most 0.95 x the heuristic's on the same races, on the 100
held-out full-shape tracks and on the circuit; training and selection within 45 min per seed."""


def racer_targets(
    table: Mapping[tuple[str, str, str], Mapping[str, Mapping[int, float]]],
    agents: Sequence[str],
    minutes: Mapping[str, Sequence[float]],
    fmt: Any,
    trained: str = "procedural-v2",
) -> list[tuple[str, str, str, bool]]:
    """:data:`RACER_TARGETS` judged for each of ``agents`` trained on ``trained``: (agent, target, measured, met).

    ``minutes``: agent -> each seed's training and selection time; ``fmt(values, digits)``
    formats a mean ± half-width. An agent with no row yet gets one "not raced yet" line.
    """
    goal = RACER_TARGETS
    out = []
    for agent in agents:
        if not any(k[:2] == (trained, agent) for k in table):
            out.append((agent, "every target", "not raced yet", False))
            continue
        for raced, label in (("heldout-100", "100 held-out full-shape tracks"), ("circuit", "circuit")):
            cols = table.get((trained, agent, raced))
            if cols is None:
                out.append((agent, f"the {label} targets", "not raced yet", False))
                continue
            cars, border, ratio = (list(cols[c].values()) for c in ("cars_finished", "border_per_lap", "time_ratio"))
            out.append((agent, f"at least {goal['cars_finished']:.0%} of cars finish ({label})", fmt(cars, 3),
                        interval(cars)[0] >= goal["cars_finished"]))  # fmt: skip
            out.append((agent, f"at most {goal['border_per_lap']} border contacts per lap ({label})", fmt(border, 3),
                        interval(border)[0] <= goal["border_per_lap"]))  # fmt: skip
            out.append((agent, f"race time at most {goal['time_ratio']} x the heuristic's ({label})", fmt(ratio, 3),
                        interval(ratio)[0] <= goal["time_ratio"]))  # fmt: skip
        m = list(minutes.get(agent, ()))
        out.append((agent, f"training and selection within {goal['minutes']:.0f} min per seed",
                    f"{fmt(m, 1)} min" if m else "no timings published", bool(m) and max(m) <= goal["minutes"]))  # fmt: skip
    return out


def same_cells(
    first: Sequence[Row], second: Sequence[Row], metrics: Sequence[str]
) -> list[tuple[str, str, int, dict[str, tuple[float, float]]]]:
    """The (env, agent, seed) rows both run tables hold, each with ``metric -> (first's, second's)``.

    For two sweeps of the same cells (the same suite entry, seeds and models), e.g. on two machines.
    """
    b = {(r["env"], r["agent"], int(r["seed"])): r for r in second if r.get("status", "ok") == "ok"}
    out = []
    for r in first:
        key = (r["env"], r["agent"], int(r["seed"]))
        if r.get("status", "ok") == "ok" and key in b:
            out.append((*key, {m: (number(r.get(m)), number(b[key].get(m))) for m in metrics}))
    return out


def identical(pair: tuple[float, float]) -> bool:
    """Both values equal, NaN equal to NaN."""
    x, y = pair
    return x == y or (math.isnan(x) and math.isnan(y))
