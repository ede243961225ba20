"""What the published racing models' own files say: training time, the checkpoint kept, curves, BC losses."""

from __future__ import annotations

import math

from benchmarks.report import (
    STANDARD,
    ReportError,
    Sources,
    by_agent,
    column,
    mean,
    per_seed,
    runs,
    section,
    source_line,
    table,
)
from racing.analysis import curve_phases
from racing.report.common import OVAL, RACING_MODELS, learned, models_source, racing_seeds, timings

IMITATION_BC = ("sac-gail-bc-0.1", "sac-gail-bc-0.5", "ppo-gail-bc-0.1", "ppo-gail-bc-0.5")


@section("racing-sac-bar")
def racing_sac_bar(src: Sources) -> str:
    """``sac`` against the benchmark's bar: every car finishes, at most 0.1 border contacts per lap, 30 min."""
    rs = by_agent(runs(src, OVAL), "sac")
    seeds = [int(r["seed"]) for r in rs]
    per_lap = [b / 5 for b in column(rs, "border_collisions")]  # 5-lap races
    dnf = column(rs, "dnf_rate")
    ts = timings(src, "sac", seeds)
    learn = [t.get("learn_s", math.nan) / 60 for t in ts]
    select = [t.get("select_s", math.nan) / 60 for t in ts]
    clean = sum(x <= 0.1 for x in per_lap)
    return "\n".join(
        [
            f"- Cars not finishing, per seed: {per_seed(dnf, '{:.1%}')} of car-races.",
            f"- Border contacts per lap (border collisions per car per race / 5 laps), per seed: {per_seed(per_lap)}; "
            f"mean {mean(per_lap):.3f}; {clean} of {len(per_lap)} seeds at or under 0.1.",
            f"- Training time (`timings.json` of the published models), per seed: learning "
            f"{per_seed(learn, '{:.1f}')} min, checkpoint selection {per_seed(select, '{:.1f}')} min as recorded "
            "(contended: see below).",
            "",
            source_line(src, f"`{STANDARD}/runs.csv` and `{RACING_MODELS}/sac_s*/timings.json`"),
        ]
    )


@section("racing-training")
def racing_training(src: Sources) -> str:
    """Per learned agent: learning and selection minutes and the checkpoint kept, from the models' ``timings.json``."""
    body = []
    for agent in learned(src):
        ts = timings(src, agent, racing_seeds(src, agent))
        learn = [t.get("learn_s", math.nan) / 60 for t in ts]
        select = [t.get("select_s", math.nan) / 60 for t in ts]
        kept = " / ".join(f"{int(t['selected_timesteps']):,}" if t.get("selected_timesteps") else "final" for t in ts)
        body.append(
            [
                f"`{agent}`",
                f"{int(ts[0].get('timesteps', 0)):,}",
                per_seed(learn, "{:.1f}"),
                per_seed(select, "{:.1f}"),
                kept,
            ]
        )
    return "\n".join(
        [
            "Per run, seeds 0 / 1 / 2, minutes as recorded by `racing.training.train_agent` in each published "
            "model's `timings.json` (learn = `model.learn`, select = racing the candidate checkpoints; trained two "
            "at a time on the shared 2-core machine, so the times are contended).",
            "",
            *table(["agent", "transitions", "learn [min]", "select [min]", "checkpoint kept"], body),
            "",
            models_source(src, "timings.json"),
        ]
    )


@section("racing-curve-phases")
def racing_curve_phases(src: Sources) -> str:
    """Training return early and late in training, mean over seeds, from the published models' curves."""
    body = []
    for agent in learned(src):
        phases = []
        for s in racing_seeds(src, agent):
            p = curve_phases(src.csv(f"{RACING_MODELS}/{agent}_s{s}/training_curve.csv"))
            if p is not None:
                phases.append(p)
        if not phases:
            raise ReportError(f"{RACING_MODELS}/{agent}_s*/training_curve.csv: no training curve")
        early, late = [p["early_return"] for p in phases], [p["late_return"] for p in phases]
        body.append(
            [
                f"`{agent}`",
                str(len(phases)),
                f"{mean(early):.1f}",
                f"{mean(late):.1f}",
                per_seed(early, "{:.1f}"),
                per_seed(late, "{:.1f}"),
            ]
        )
    return "\n".join(
        [
            "Training return per car-episode (extrinsic reward only) in the first third and the last fifth of each "
            "run (`racing.analysis.curve_phases`), mean over seeds and per seed.",
            "",
            *table(["agent", "seeds", "early", "late", "early per seed", "late per seed"], body),
            "",
            models_source(src, "training_curve.csv"),
        ]
    )


@section("racing-bc-losses")
def racing_bc_losses(src: Sources) -> str:
    """The imitation loss of the BC agents, first and last BC round, per seed."""
    seeds = racing_seeds(src, IMITATION_BC[0])
    fell: dict[str, list[bool]] = {"sac": [], "ppo": []}
    rounds: dict[str, list[float]] = {a: [] for a in IMITATION_BC}
    body = []
    for s in seeds:
        cells = [str(s)]
        for agent in IMITATION_BC:
            (t,) = timings(src, agent, [s])
            losses = t.get("bc_losses")
            if not losses:
                raise ReportError(f"{RACING_MODELS}/{agent}_s{s}/timings.json has no bc_losses")
            cells.append(f"{losses[0]:.2f} -> {losses[-1]:.2f}")
            fell[agent.split("-")[0]].append(losses[-1] < losses[0])
            rounds[agent].append(len(losses))
        body.append(cells)
    return "\n".join(
        [
            "Imitation loss on the demonstrations (nats per action), first -> last BC round, from each published "
            "model's `timings.json` `bc_losses`:",
            "",
            *table(["seed", *(f"`{a}`" for a in IMITATION_BC)], body),
            "",
            "BC rounds per run: "
            + "; ".join(f"`{a}` {per_seed(rounds[a], '{:.0f}')}" for a in IMITATION_BC)
            + ". The loss fell from the first round to the last on "
            + "; ".join(f"{sum(fell[algo])} of {len(fell[algo])} {algo.upper()} runs" for algo in ("sac", "ppo"))
            + ".",
            "",
            models_source(src, "timings.json"),
        ]
    )
