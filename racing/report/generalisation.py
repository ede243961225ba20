"""The generalisation table: models trained on the oval (v0) and on generated tracks (v1), raced on tracks they never saw.

Also the targets of the learners of the scripted driver (``dagger``, ``residual-sac``, ``dagger-plr``,
trained on ``racing/Procedural-v2``) and the curriculum comparison (``racing/suites/curriculum.yaml``).
"""

from __future__ import annotations

from collections.abc import Mapping

from benchmarks.report import Sources, pm, section, table
from racing import generalisation as protocol
from racing.analysis import general_targets, generalisation_table, number, racer_targets
from racing.report.common import GENERAL_MODELS, PROTOCOL, protocol_episodes, protocol_runs, protocol_source

TRAINED_ON_LABEL = {
    "heuristic": "(scripted)",
    "oval-v0": "oval, obs v0",
    "procedural-v1": "procedural, obs v1",
    "procedural-v2": "procedural full shapes, obs v1",
}
RACED_ON_LABEL = {
    "heldout": "held-out generated",
    "heldout-100": "100 held-out full-shape",
    "oval": "oval",
    "circuit": "circuit",
}
CURRICULUM = "docs/results/racing/curriculum"
"""The curriculum suite's outputs (``drivebench run --suite racing/suites/curriculum.yaml``)."""


def _table(src: Sources) -> dict[tuple[str, str, str], dict[str, dict[int, float]]]:
    return generalisation_table(protocol_runs(src), protocol_episodes(src), protocol.CELLS, protocol.AGENTS)


def _minutes(src: Sources, agent: str) -> list[float]:
    found = sorted(src.path(GENERAL_MODELS).glob(f"{agent}_s*/timings.json"))
    return [src.json(f"{GENERAL_MODELS}/{f.parent.name}/timings.json")["total_s"] / 60 for f in found]  # type: ignore[index]


def _source(src: Sources) -> str:
    return protocol_source(src, f"`{PROTOCOL}/runs.csv` and `episodes.csv` (models: `{GENERAL_MODELS}/`)")


def _missing() -> list[str]:
    return [f"{TRAINED_ON_LABEL[t]} on {RACED_ON_LABEL[r]}" for (t, r), env in protocol.CELLS.items() if env is None]  # fmt: skip


def _not_raced(g: Mapping[tuple[str, str, str], object]) -> list[str]:
    """The table's rows with an env whose cells the runner has not raced (yet)."""
    return [
        f"`{agent}` ({TRAINED_ON_LABEL[t]}) on {RACED_ON_LABEL[r]} (`{env}`)"
        for (t, r), env in protocol.CELLS.items()
        if env is not None
        for agent in protocol.protocol_agents(t, r)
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
    learners = protocol.AGENTS["procedural-v2"]
    racers = racer_targets(g, learners, {a: _minutes(src, a) for a in learners}, lambda v, d: pm(v, d))
    head = ["trained on", "agent", "raced on", "seeds", "cars finished", "races every car finished", "border contacts / lap", "car contacts / lap", "race time / heuristic's"]  # fmt: skip
    return "\n".join(
        [
            *table(head, body),
            "",
            "Mean over training seeds ± 95 % t half-width (n/a: no lap completed, or no finisher; no ±: one seed). "
            "Each seed raced 20 races of 5 laps (on the 100 held-out full-shape tracks: 100, each on one of them drawn "
            "by its episode seed, with replacement), every "
            "car driven by the model. Contacts per lap: per race, contact "
            "begins summed over the cars per car-lap completed, then the mean over the races. The race-time ratio is "
            "per race, over races with a finisher, against the heuristic on the same race (the same episode seed: the "
            "same track, grid and jitter; `racing.analysis.same_race_ratios`). Not raced by any env: "
            f"{'; '.join(_missing())}."
            + (f" Not raced by the runner yet: {'; '.join(_not_raced(g))}." if _not_raced(g) else ""),
            "",
            "Targets for `sac` trained on procedural tracks:",
            "",
            *table(["target", "measured", "met"], [[t, v, "yes" if ok else "**no**"] for t, v, ok in targets]),
            "",
            "Targets for the learners of the scripted driver, trained on `racing/Procedural-v2` "
            "(`racing.analysis.RACER_TARGETS`):",
            "",
            *table(
                ["agent", "target", "measured", "met"],
                [[f"`{a}`", t, v, "yes" if ok else "**no**"] for a, t, v, ok in racers],
            ),  # fmt: skip
            "",
            _source(src),
        ]
    )


@section("racing-curriculum")
def racing_curriculum(src: Sources) -> str:
    """Uniform training tracks against prioritised level replay: ``dagger`` and ``dagger-plr``, one seed, 100 races."""
    agents = (protocol.REFERENCE, *protocol.CURRICULUM)
    command = "drivebench run --suite racing/suites/curriculum.yaml --workers 1 --out " + CURRICULUM
    if not (src.root / CURRICULUM / "runs.csv").is_file():
        return f"Not raced yet: `{command}` writes `{CURRICULUM}/` (after `dagger-plr_s0` is trained and published)."
    rows = [r for r in src.csv(f"{CURRICULUM}/runs.csv") if r["status"] == "ok" and r["agent"] in agents]
    episodes = src.csv(f"{CURRICULUM}/episodes.csv")
    cells = {("curriculum", "heldout-100"): protocol.CELLS[("procedural-v2", "heldout-100")]}
    g = generalisation_table(rows, episodes, cells, {"curriculum": protocol.CURRICULUM})
    body = []
    for agent in protocol.CURRICULUM:
        cols = g.get(("curriculum", agent, "heldout-100"))
        if cols is None:
            body.append([f"`{agent}`", "not raced yet", "", "", "", "", ""])
            continue
        seeds = ", ".join(str(s) for s in cols["cars_finished"])
        mine = [e for e in episodes if e["agent"] == agent and e["env"] == cells[("curriculum", "heldout-100")]]
        failed = sum(number(e.get("dnf")) > 0 for e in mine)
        body.append([f"`{agent}`", seeds, *(pm(list(cols[c].values()), 3) for c in ("cars_finished", "all_finished", "border_per_lap", "time_ratio")), f"{failed} of {len(mine)}"])  # fmt: skip
    head = ["agent", "seed", "cars finished", "races every car finished", "border contacts / lap", "race time / heuristic's", "races with a car unfinished"]  # fmt: skip
    manifest = src.json(f"{CURRICULUM}/manifest.json")
    invocations = manifest.get("invocations", []) if isinstance(manifest, Mapping) else []
    commands = "; ".join(dict.fromkeys(f"`{' '.join(i['command'])}`" for i in invocations))
    return "\n".join(
        [
            *table(head, body),
            "",
            "One training seed each, 100 races of 5 laps, each on one of the 100 held-out full-shape tracks drawn "
            "by its episode seed (the same races for every agent), every car driven by the model; the race-time ratio "
            "against the heuristic on the same race.",
            "",
            f"Source: `{CURRICULUM}/runs.csv` and `episodes.csv`, written by {commands or 'the curriculum suite'}.",
        ]
    )
