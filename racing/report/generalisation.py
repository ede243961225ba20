"""The generalisation table: models trained on the oval (v0) and on generated tracks (v1), raced on tracks they never saw."""

from __future__ import annotations

from collections.abc import Mapping

from benchmarks.report import Sources, pm, section, table
from racing import generalisation as protocol
from racing.analysis import general_targets, generalisation_table
from racing.report.common import GENERAL_MODELS, PROTOCOL, protocol_episodes, protocol_runs, protocol_source

TRAINED_ON_LABEL = {"heuristic": "(scripted)", "oval-v0": "oval, obs v0", "procedural-v1": "procedural, obs v1"}
RACED_ON_LABEL = {"heldout": "held-out generated", "oval": "oval", "circuit": "circuit"}


def _table(src: Sources) -> dict[tuple[str, str, str], dict[str, dict[int, float]]]:
    return generalisation_table(protocol_runs(src), protocol_episodes(src), protocol.CELLS, protocol.AGENTS)


def _minutes(src: Sources, agent: str) -> list[float]:
    found = sorted(src.path(GENERAL_MODELS).glob(f"{agent}_s*/timings.json"))
    return [src.json(f"{GENERAL_MODELS}/{f.parent.name}/timings.json")["total_s"] / 60 for f in found]  # type: ignore[index]


def _source(src: Sources) -> str:
    return protocol_source(src, f"`{PROTOCOL}/runs.csv` and `episodes.csv` (models: `{GENERAL_MODELS}/`)")


def _missing() -> list[str]:
    return [f"{TRAINED_ON_LABEL[t]} on {RACED_ON_LABEL[r]}" for (t, r), env in protocol.CELLS.items() if env is None]


def _not_raced(g: Mapping[tuple[str, str, str], object]) -> list[str]:
    """The table's rows with an env whose cells the runner has not raced (yet)."""
    return [
        f"`{agent}` ({TRAINED_ON_LABEL[t]}) on {RACED_ON_LABEL[r]} (`{env}`)"
        for (t, r), env in protocol.CELLS.items()
        if env is not None
        for agent in protocol.AGENTS
        if (t, agent, r) not in g
    ]


@section("racing-generalisation")
def racing_generalisation(src: Sources) -> str:
    """The generalisation table and its targets, from the protocol suite's cells."""
    g = _table(src)
    body = []
    for (trained, agent, raced), cols in g.items():
        n = len(cols["cars_finished"])
        body.append(
            [
                TRAINED_ON_LABEL[trained],
                agent,
                RACED_ON_LABEL[raced],
                str(n),
                *(
                    pm(list(cols[c].values()), 3 if c != "all_finished" else 2)
                    for c in ("cars_finished", "all_finished", "border_per_lap", "car_per_lap", "time_ratio")
                ),  # fmt: skip  # noqa: E501
            ]
        )
    targets = general_targets(g, _minutes(src, "sac"), lambda v, d: pm(v, d))
    head = ["trained on", "agent", "raced on", "seeds", "cars finished", "races every car finished", "border contacts / lap", "car contacts / lap", "race time / heuristic's"]  # fmt: skip
    return "\n".join(
        [
            *table(head, body),
            "",
            "Mean over training seeds ± 95 % t half-width (n/a: no lap completed, or no finisher; no ±: one seed). "
            "Each seed raced 20 races of 5 laps, every car driven by the model. Contacts per lap: per race, contact "
            "begins summed over the cars per car-lap completed, then the mean over the races. The race-time ratio is "
            "per race, over races with a finisher, against the heuristic on the same race (the same episode seed: the "
            "same track, grid and jitter; `racing.analysis.same_race_ratios`). Not raced by any env: "
            f"{', '.join(_missing())}."
            + (f" Not raced by the runner yet: {'; '.join(_not_raced(g))}." if _not_raced(g) else ""),
            "",
            "Targets for `sac` trained on procedural tracks:",
            "",
            *table(["target", "measured", "met"], [[t, v, "yes" if ok else "**no**"] for t, v, ok in targets]),
            "",
            _source(src),
        ]
    )
