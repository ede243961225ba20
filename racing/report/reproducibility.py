"""The same runner cells raced by two sweeps: the standard run's and the protocol suite's."""

from __future__ import annotations

from benchmarks.report import STANDARD, Sources, section, table
from racing.analysis import identical, same_cells
from racing.report.common import PROTOCOL, SCRIPTED, protocol_runs, protocol_source

METRICS = ("race_time_s", "border_collisions", "car_collisions", "dnf_rate")


@section("racing-same-cells")
def racing_same_cells(src: Sources) -> str:
    """Per (env, agent, seed) in both: the standard run's and the protocol suite's figures, and whether they are identical."""
    standard = [r for r in src.csv(f"{STANDARD}/runs.csv") if r["env"].startswith("racing/")]
    pairs = same_cells(standard, protocol_runs(src), METRICS)
    body = []
    for env, agent, seed, values in pairs:
        same = all(identical(v) for v in values.values())
        t0, t1 = values["race_time_s"]
        body.append(
            [
                f"`{env}`",
                agent,
                str(seed),
                f"{t0:.3f}",
                f"{t1:.3f}",
                f"{t1 - t0:+.3f}",
                f"{values['border_collisions'][0]:.2f} / {values['border_collisions'][1]:.2f}",
                f"{values['car_collisions'][0]:.2f} / {values['car_collisions'][1]:.2f}",
                "yes" if same else "no",
            ]
        )
    scripted = [p for p in pairs if p[1] in SCRIPTED]
    learned = [p for p in pairs if p[1] not in SCRIPTED]

    def count(ps: list) -> str:
        return f"{sum(all(identical(v) for v in p[3].values()) for p in ps)} of {len(ps)}"

    head = ["env", "agent", "seed", "race time, standard [s]", "race time, protocol suite [s]", "difference [s]", "border coll. (standard / suite)", "car coll. (standard / suite)", f"identical ({', '.join(METRICS)})"]  # fmt: skip
    return "\n".join(
        [
            *table(head, body),
            "",
            f"Identical on every figure: the scripted rows {count(scripted)}, the learned rows {count(learned)}. "
            "Each row is one cell (the same suite entry, seed, published model and episode seeds) as the standard run "
            "and the protocol suite each raced it: the seed's mean over its 20 races.",
            "",
            f"Sources: `{STANDARD}/runs.csv` (its invocations in `{STANDARD}/manifest.json`) and "
            + protocol_source(src, f"`{PROTOCOL}/runs.csv`").removeprefix("Source: "),
        ]
    )
