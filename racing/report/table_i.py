"""Table I and what goes with it: the oval protocol from the runner's rows, beside the paper's."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from benchmarks.report import (
    STANDARD,
    Sources,
    agents_of,
    by_agent,
    column,
    pm,
    runs,
    section,
    source_line,
    table,
)
from racing.analysis import interval, seed_ratios
from racing.papers import PAPER_SAC_PPO_RATIO, PAPER_TABLE_I
from racing.report.common import OVAL, PROTOCOL, protocol_runs, protocol_source


def _paper(agent: str) -> str:
    p = PAPER_TABLE_I.get(agent)
    return f"{p['border_collisions']} / {p['car_collisions']} / {p['race_time_s']} s" if p else "-"


def table_i(rows: Sequence[Mapping[str, str]], source: str) -> str:
    """Table I's rows (one per agent, t-intervals over seeds) beside the paper's, ending with ``source``."""
    body = []
    for agent in agents_of(rows):
        rs = by_agent(rows, agent)
        body.append(
            [
                agent,
                str(len(rs)),
                pm(column(rs, "border_collisions")),
                pm(column(rs, "car_collisions")),
                pm(column(rs, "race_time_s"), 1),
                pm(column(rs, "lap_time_s"), 1),
                pm(column(rs, "dnf_rate"), 1, 100),
                pm(column(rs, "mean_return"), 1),
                _paper(agent),
            ]
        )
    episodes = "/".join(sorted({r["episodes"] for r in rows}))
    head = ["model", "seeds", "border coll./race", "car coll./race", "race time [s]", "lap time [s]", "DNF %", "return", "paper: border / car / time"]  # fmt: skip
    return "\n".join(
        [
            f"Mean over training seeds ± half-width of the 95 % Student-t interval; each seed's value is its mean over "
            f"{episodes} races of 5 laps, every car driven by the model. Collisions are per car per race. Race and lap "
            "time are means over the seeds where a car finished (a value without ± is one seed; n/a: no car finished). "
            'DNF %: cars that did not finish. With 3 seeds the mean equals the leaderboard\'s IQM. "paper": the racing '
            "paper's Table I (border / car collisions / race time, on its own track; `docs/provenance.md`).",
            "",
            *table(head, body),
            "",
            source,
        ]
    )


@section("racing-table-i")
def racing_table_i(src: Sources) -> str:
    """Table I on the oval from the standard run, per-seed t-intervals, beside the paper's."""
    return table_i(runs(src, OVAL), source_line(src, f"`{STANDARD}/runs.csv`"))


def sac_ppo_ratios(src: Sources) -> dict[int, float]:
    """Per seed with a finished race for both, the SAC/PPO mean race-time ratio on the oval (standard run)."""
    return seed_ratios(runs(src, OVAL), OVAL, "sac", "ppo", "race_time_s")


@section("racing-ratio")
def racing_ratio(src: Sources) -> str:
    """The SAC/PPO race-time ratio per seed and its t-interval, against the paper's."""
    ratios = sac_ppo_ratios(src)
    m, half = interval(ratios.values())
    body = [[str(s), f"{v:.3f}"] for s, v in ratios.items()]
    body.append(["mean ± 95 % t half-width", f"**{m:.3f} ± {half:.3f}** (paper: {PAPER_SAC_PPO_RATIO:.3f})"])
    includes_one = m - half <= 1 <= m + half
    paper_in = m - half <= PAPER_SAC_PPO_RATIO <= m + half
    return "\n".join(
        [
            *table(["seed", "SAC / PPO race time"], body),
            "",
            f"The interval ({m - half:.3f}-{m + half:.3f}) {'includes' if includes_one else 'excludes'} 1 and "
            f"{'includes' if paper_in else 'excludes'} the paper's {PAPER_SAC_PPO_RATIO:.3f}. Each seed's value is "
            "`sac` seed t's mean race time over `ppo` seed t's.",
            "",
            source_line(src, f"`{STANDARD}/runs.csv`"),
        ]
    )


@section("racing-protocol-extras")
def racing_protocol_extras(src: Sources) -> str:
    """What Table I's runner rows did not carry before: races every car finished, contacts per lap, overtakes, gap."""
    rows = protocol_runs(src, OVAL)
    body = []
    for agent in agents_of(rows):
        rs = by_agent(rows, agent)
        n = sorted({r["episodes"] for r in rs})
        body.append(
            [
                agent,
                str(len(rs)),
                "/".join(n),
                pm(column(rs, "all_finished_rate"), 1, 100),
                pm(column(rs, "border_per_lap"), 3),
                pm(column(rs, "car_per_lap"), 3),
                pm(column(rs, "overtakes"), 1),
                pm(column(rs, "gap_m"), 1),
            ]
        )
    head = ["model", "seeds", "races", "races every car finished [%]", "border contacts / lap", "car contacts / lap", "overtakes / race", "gap [m]"]  # fmt: skip
    return "\n".join(
        [
            "The same protocol as Table I (the same cells: 20 races of 5 laps per training seed, every car driven "
            "by the model), re-run so that every episode row carries the race's own figures "
            "(`racing.metrics.race_metrics`). Per seed, the mean over its races: whether every car finished, border "
            "and car-car contact begins per completed car-lap of the race, overtakes summed over the cars, and the "
            "along-track gap to the nearest other racing car (mean over steps and racing cars). Mean over seeds ± "
            "95 % t half-width. Only the agents listed were re-run; the others' rows predate these figures.",
            "",
            *table(head, body),
            "",
            protocol_source(src, f"`{PROTOCOL}/runs.csv`"),
        ]
    )
