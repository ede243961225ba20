"""``drivebench report`` sections of the racing results (loaded by path: see benchmarks.runner.report).

Every headline figure (Table I, the SAC/PPO ratio, the bar for ``sac``) comes from the
standard run's ``docs/results/standard/runs.csv``. Training times, kept checkpoints, BC
losses and training-curve phases come from the published models' own files. What the
runner does not record (gap, overtakes, races with an unfinished car, the learned
models on the circuit) is read from the committed outputs of the older protocol
pipeline (``python -m racing.experiments``) and labelled historical.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import NamedTuple

from benchmarks.report import (
    STANDARD,
    ReportError,
    Sources,
    agents_of,
    by_agent,
    column,
    iqm,
    mean,
    number,
    per_seed,
    pm,
    runs,
    section,
    source_line,
    table,
)
from benchmarks.stats import t_interval

RACING_MODELS = "docs/results/racing/models"
RACING_OLD = "docs/results/racing"
RACING_OLD_COMMAND = (
    "python -m racing.experiments --seeds 0 1 2 --budget standard --models runs/racing-selected "
    "--out docs/results/racing --workers 2 --publish docs/results/racing/models"
)
"""The command that wrote docs/results/racing/*.csv and the published models (2026-12-16, commit 6021cc1)."""
OVAL = "racing/Oval-v0"
IMITATION_BC = ("sac-gail-bc-0.1", "sac-gail-bc-0.5", "ppo-gail-bc-0.1", "ppo-gail-bc-0.5")


def _paper(agent: str) -> str:
    from racing.experiments import PAPER_TABLE_I

    p = PAPER_TABLE_I.get(agent)
    return f"{p['border_collisions']} / {p['car_collisions']} / {p['race_time_s']} s" if p else "-"


@section("racing-table-i")
def racing_table_i(src: Sources) -> str:
    """Table I on the oval from the standard run, per-seed t-intervals, beside the paper's."""
    return _table_i(runs(src, OVAL), source_line(src, f"`{STANDARD}/runs.csv`"))


IMITATION_V1 = "docs/results/racing/history/imitation-v1"
"""The defective GAIL/BC's standard rows, frozen before the retrain replaced them (scripts/racing/publish_imitation.py)."""


@section("racing-imitation-v1-table")
def racing_imitation_v1_table(src: Sources) -> str:
    """Table I's rows of the defective GAIL/BC models (history), from their frozen standard-run rows."""
    meta = src.json(f"{IMITATION_V1}/source.json")
    rows = [r for r in src.csv(f"{IMITATION_V1}/runs.csv") if r["status"] == "ok"]
    commit = str(meta["git"]["commit"])[:7]  # type: ignore[index]
    if (src.root / IMITATION_V1 / "models").is_dir():
        where = f"now in `{IMITATION_V1}/models/` (moved there when the retrain was published)"
    else:
        where = f"still published in `{RACING_MODELS}/` (until the retrain replaces them)"
    source = (
        f"Source: `{IMITATION_V1}/runs.csv`, the {meta['rows']} rows of `{meta['copied_from']}` at commit `{commit}` "  # type: ignore[index]
        f"({str(meta['date'])[:10]}; `python scripts/racing/publish_imitation.py --freeze-history`), written there by "  # type: ignore[index]
        f"the standard run of the models {where}."
    )
    return _table_i(rows, source)


@section("racing-imitation-v1-chance")
def racing_imitation_v1_chance(src: Sources) -> str:
    """The evidence that the defective discriminator stayed at chance: each old GAIL model's final loss and GAIL reward."""
    base = f"{IMITATION_V1}/models" if (src.root / IMITATION_V1 / "models").is_dir() else RACING_MODELS
    body, losses, rewards = [], [], []
    for agent in ("sac-gail-0.1", "sac-gail-0.5", "ppo-gail-0.1", "ppo-gail-0.5", *IMITATION_BC):
        cells = []
        for seed in (0, 1, 2):
            d = f"{base}/{agent}_s{seed}"
            loss = float(src.json(f"{d}/timings.json")["gail_last_loss"])  # type: ignore[index]
            curve = [number(r["mean_gail_reward"]) for r in src.csv(f"{d}/training_curve.csv")]
            curve = [v for v in curve if math.isfinite(v)]
            losses.append(loss)
            rewards += curve
            cells.append(f"{loss:.3f}, {min(curve):.2f}-{max(curve):.2f}")
        body.append([f"`{agent}`", *cells])
    return "\n".join(
        [
            *table(["model", "seed 0", "seed 1", "seed 2"], body),
            "",
            f"Per run: the discriminator's last loss (`gail_last_loss` in `timings.json`; chance, D = 1/2 on every "
            f"sample, is 2 ln 2 = {2 * math.log(2):.3f}), then the range of the mean GAIL reward per step over the "
            f"run's training curve (`mean_gail_reward` in `training_curve.csv`; at chance, softplus(0) = ln 2 = "
            f"{math.log(2):.3f}). Over all {len(losses)} runs: last losses {min(losses):.3f}-{max(losses):.3f}, "
            f"mean GAIL reward {min(rewards):.2f}-{max(rewards):.2f}. Source: `{base}/<model>_s<seed>/`.",
        ]
    )


def _table_i(rows: Sequence[Mapping[str, str]], source: str) -> str:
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
    lines = [
        f"Mean over training seeds ± half-width of the 95 % Student-t interval; each seed's value is its mean over "
        f"{episodes} races of 5 laps, every car driven by the model. Collisions are per car per race. Race and lap "
        "time are means over the seeds where a car finished (a value without ± is one seed; n/a: no car finished). "
        'DNF %: cars that did not finish. With 3 seeds the mean equals the leaderboard\'s IQM. "paper": the racing '
        "paper's Table I (border / car collisions / race time, on its own track; `docs/provenance.md`).",
        "",
        *table(
            [
                "model",
                "seeds",
                "border coll./race",
                "car coll./race",
                "race time [s]",
                "lap time [s]",
                "DNF %",
                "return",
                "paper: border / car / time",
            ],
            body,
        ),
        "",
        source,
    ]
    return "\n".join(lines)


def sac_ppo_ratios(src: Sources) -> tuple[list[int], list[float]]:
    """Seeds with a finished race for both, and per seed the SAC/PPO mean race-time ratio on the oval."""
    rows = runs(src, OVAL)
    sac = {int(r["seed"]): number(r["race_time_s"]) for r in by_agent(rows, "sac")}
    ppo = {int(r["seed"]): number(r["race_time_s"]) for r in by_agent(rows, "ppo")}
    seeds = sorted(s for s in sac if s in ppo and math.isfinite(sac[s]) and math.isfinite(ppo[s]))
    return seeds, [sac[s] / ppo[s] for s in seeds]


@section("racing-ratio")
def racing_ratio(src: Sources) -> str:
    """The SAC/PPO race-time ratio per seed and its t-interval, against the paper's."""
    from racing.experiments import PAPER_SAC_PPO_RATIO

    seeds, values = sac_ppo_ratios(src)
    m, half = t_interval(values)
    body = [[str(s), f"{v:.3f}"] for s, v in zip(seeds, values, strict=True)]
    body.append(["mean ± 95 % t half-width", f"**{m:.3f} ± {half:.3f}** (paper: {PAPER_SAC_PPO_RATIO:.3f})"])
    includes_one = m - half <= 1 <= m + half
    paper_in = m - half <= PAPER_SAC_PPO_RATIO <= m + half
    lines = [
        *table(["seed", "SAC / PPO race time"], body),
        "",
        f"The interval ({m - half:.3f}-{m + half:.3f}) {'includes' if includes_one else 'excludes'} 1 and "
        f"{'includes' if paper_in else 'excludes'} the paper's {PAPER_SAC_PPO_RATIO:.3f}. Each seed's value is "
        "`sac` seed t's mean race time over `ppo` seed t's.",
        "",
        source_line(src, f"`{STANDARD}/runs.csv`"),
    ]
    return "\n".join(lines)


def _timings(src: Sources, agent: str, seeds: Sequence[int]) -> list[dict]:
    out = []
    for s in seeds:
        doc = src.json(f"{RACING_MODELS}/{agent}_s{s}/timings.json")
        if not isinstance(doc, dict):
            raise ReportError(f"{RACING_MODELS}/{agent}_s{s}/timings.json is not a JSON object")
        out.append(doc)
    return out


RETRAIN_COMMAND = (
    "`scripts/retrain_imitation.sh` (kept in `results-artefacts/racing/imitation-v2/`, published by "
    "`python scripts/racing/publish_imitation.py`)"
)
"""What trained the published GAIL/BC models after issue 20's retrain."""


def _retrained(src: Sources, agent: str, seeds: Sequence[int]) -> bool:
    """Whether every seed's published model is the retrain's kept run (byte-identical policy weights)."""
    for s in seeds:
        published = src.root / RACING_MODELS / f"{agent}_s{s}" / "policy.safetensors"
        kept = src.root / IMITATION_V2 / f"{agent}_s{s}" / "policy.safetensors"
        if not (published.is_file() and kept.is_file() and published.read_bytes() == kept.read_bytes()):
            return False
    return True


def _models_source(src: Sources, agents: Sequence[str], files: str) -> str:
    """The source line of a block read from the published models: which command made which of them."""
    retrained = [a for a in agents if _retrained(src, a, _racing_seeds(src, a))]
    old = [a for a in agents if a not in retrained]
    by = [f"{', '.join(f'`{a}`' for a in old)} by `{RACING_OLD_COMMAND}`"] if old else []
    by += [f"{', '.join(f'`{a}`' for a in retrained)} by {RETRAIN_COMMAND}"] if retrained else []
    return f"Source: `{RACING_MODELS}/*/{files}`, written for {'; for '.join(by)}."


def _racing_seeds(src: Sources, agent: str) -> list[int]:
    return [int(r["seed"]) for r in by_agent(runs(src, OVAL), agent)]


def _learned(src: Sources) -> list[str]:
    """The learned agents of the standard run's oval rows (the scripted references have no model)."""
    return [a for a in agents_of(runs(src, OVAL)) if a not in ("heuristic", "random")]


@section("racing-sac-bar")
def racing_sac_bar(src: Sources) -> str:
    """``sac`` against the benchmark's bar: every car finishes, at most 0.1 border contacts per lap, 30 min."""
    rs = by_agent(runs(src, OVAL), "sac")
    seeds = [int(r["seed"]) for r in rs]
    per_lap = [b / 5 for b in column(rs, "border_collisions")]  # 5-lap races
    dnf = column(rs, "dnf_rate")
    ts = _timings(src, "sac", seeds)
    learn = [t.get("learn_s", math.nan) / 60 for t in ts]
    select = [t.get("select_s", math.nan) / 60 for t in ts]
    clean = sum(x <= 0.1 for x in per_lap)
    lines = [
        f"- Cars not finishing, per seed: {per_seed(dnf, '{:.1%}')} of car-races.",
        f"- Border contacts per lap (border collisions per car per race / 5 laps), per seed: {per_seed(per_lap)}; "
        f"mean {mean(per_lap):.3f}; {clean} of {len(per_lap)} seeds at or under 0.1.",
        f"- Training time (`timings.json` of the published models), per seed: learning {per_seed(learn, '{:.1f}')} "
        f"min, checkpoint selection {per_seed(select, '{:.1f}')} min as recorded (contended: see below).",
        "",
        source_line(src, f"`{STANDARD}/runs.csv` and `{RACING_MODELS}/sac_s*/timings.json`"),
    ]
    return "\n".join(lines)


@section("racing-training")
def racing_training(src: Sources) -> str:
    """Per learned agent: learning and selection minutes and the checkpoint kept, from the models' ``timings.json``."""
    learned = _learned(src)
    body = []
    for agent in learned:
        seeds = _racing_seeds(src, agent)
        ts = _timings(src, agent, seeds)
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
    lines = [
        "Per run, seeds 0 / 1 / 2, minutes as recorded by `racing.training.train_agent` in each published "
        "model's `timings.json` (learn = `model.learn`, select = racing the candidate checkpoints; trained two "
        "at a time on the shared 2-core machine, so the times are contended).",
        "",
        *table(["agent", "transitions", "learn [min]", "select [min]", "checkpoint kept"], body),
        "",
        _models_source(src, learned, "timings.json"),
    ]
    return "\n".join(lines)


@section("racing-curve-phases")
def racing_curve_phases(src: Sources) -> str:
    """Training return early and late in training, mean over seeds, from the published models' curves."""
    from racing.experiments import curve_phases

    learned = _learned(src)
    body = []
    for agent in learned:
        phases = curve_phases([agent], _racing_seeds(src, agent), src.path(RACING_MODELS))
        if not phases:
            raise ReportError(f"{RACING_MODELS}/{agent}_s*/training_curve.csv: no training curve")
        body.append(
            [
                f"`{agent}`",
                str(len(phases)),
                f"{mean([p['early_return'] for p in phases]):.1f}",
                f"{mean([p['late_return'] for p in phases]):.1f}",
                per_seed([p["early_return"] for p in phases], "{:.1f}"),
                per_seed([p["late_return"] for p in phases], "{:.1f}"),
            ]
        )
    lines = [
        "Training return per car-episode (extrinsic reward only) in the first third and the last fifth of each "
        "run (`racing.experiments.curve_phases`), mean over seeds and per seed.",
        "",
        *table(["agent", "seeds", "early", "late", "early per seed", "late per seed"], body),
        "",
        _models_source(src, learned, "training_curve.csv"),
    ]
    return "\n".join(lines)


@section("racing-bc-losses")
def racing_bc_losses(src: Sources) -> str:
    """The imitation loss of the BC agents, first and last BC round, per seed."""
    seeds = _racing_seeds(src, IMITATION_BC[0])
    fell: dict[str, list[bool]] = {"sac": [], "ppo": []}
    body = []
    for s in seeds:
        cells = [str(s)]
        for agent in IMITATION_BC:
            (t,) = _timings(src, agent, [s])
            losses = t.get("bc_losses")
            if not losses:
                raise ReportError(f"{RACING_MODELS}/{agent}_s{s}/timings.json has no bc_losses")
            cells.append(f"{losses[0]:.2f} -> {losses[-1]:.2f}")
            fell[agent.split("-")[0]].append(losses[-1] < losses[0])
        body.append(cells)
    lines = [
        "Imitation loss on the demonstrations (nats per action), first -> last BC round, from each published "
        "model's `timings.json` `bc_losses`:",
        "",
        *table(["seed", *(f"`{a}`" for a in IMITATION_BC)], body),
        "",
        "BC rounds per run: "
        + "; ".join(
            f"`{a}` {per_seed([len(_timings(src, a, [s])[0]['bc_losses']) for s in seeds], '{:.0f}')}"
            for a in IMITATION_BC
        )
        + ". The loss fell from the first round to the last on "
        + "; ".join(f"{sum(fell[algo])} of {len(fell[algo])} {algo.upper()} runs" for algo in ("sac", "ppo"))
        + ".",
        "",
        _models_source(src, IMITATION_BC, "timings.json"),
    ]
    return "\n".join(lines)


def _old_summary(src: Sources, track: str) -> list[dict[str, str]]:
    rows = [r for r in src.csv(f"{RACING_OLD}/summary.csv") if r["track"] == track]
    if not rows:
        raise ReportError(f"{RACING_OLD}/summary.csv has no {track} rows")
    return rows


def _old(r: Mapping[str, str], name: str, digits: int = 2) -> str:
    m, h = number(r[name]), number(r[f"{name}_ci95"])
    if math.isnan(m):
        return "n/a"
    return f"{m:.{digits}f}" if math.isnan(h) else f"{m:.{digits}f} ± {h:.{digits}f}"


PROTOCOL_COLUMNS = ("border_collisions", "car_collisions", "lap_time_s", "dnf", "races_not_finished", "border_collisions_per_lap", "overtakes", "gap_m")  # fmt: skip


def _protocol_file(track: str) -> str:
    """A kept run's protocol summary on ``track``, as ``scripts/racing/protocol_kept.sh`` names it."""
    return "protocol-summary.json" if track == "oval" else f"protocol-{track}-summary.json"


def _protocol_rows(src: Sources, track: str) -> tuple[list[dict[str, str]], list[str]]:
    """The protocol run's per-model rows on ``track`` (oval or circuit) and the agents whose rows are the retrain's.

    The older pipeline's ``summary.csv`` row of every model, except the GAIL/BC models published from the
    imitation retrain: theirs are the mean and 95 % t half-width over seeds of each kept run's own protocol
    summary (``protocol-summary.json`` on the oval, ``protocol-circuit-summary.json`` on the circuit, written by
    ``scripts/racing/protocol_kept.sh`` with the same races: 20 of 5 laps, race seed 10,000 + training seed).
    """
    name = _protocol_file(track)
    rows, retrained = [], []
    for r in _old_summary(src, track):
        agent = r["agent"]
        seeds = _racing_seeds(src, agent) if agent not in ("heuristic", "random") else []
        if not seeds or not _retrained(src, agent, seeds):
            rows.append(dict(r))
            continue
        summaries = [src.json(f"{IMITATION_V2}/{agent}_s{s}/{name}") for s in seeds]
        row = {"track": track, "agent": agent, "seeds": str(len(seeds))}
        for c in PROTOCOL_COLUMNS:
            m, h = t_interval([float(d[c]) for d in summaries])  # type: ignore[index]
            row[c], row[f"{c}_ci95"] = str(m), str(h)
        rows.append(row)
        retrained.append(agent)
    return rows, retrained


def _protocol_note(retrained: Sequence[str], headline: str) -> str:
    """What the protocol tables' rows come from."""
    old = (
        f"**Historical, from the older protocol pipeline**: `racing.protocol` on the published models, run by "
        f"`{RACING_OLD_COMMAND}` (2026-12-16, commit `6021cc1`), which records what the runner does not"
    )
    new = (
        f", except the retrained {', '.join(f'`{a}`' for a in retrained)}: the same protocol (20 races of 5 laps, "
        f"race seed 10,000 + training seed) on each of their kept runs by `scripts/racing/protocol_kept.sh` "
        '(marked "retrained")'
        if retrained
        else ""
    )
    return (
        f"{old}{new}. Mean over training seeds ± 95 % t half-width. Its headline columns (race times, collisions) "
        f"are not repeated here: those are {headline}, from the standard run."
    )


def _protocol_source(track: str, retrained: Sequence[str]) -> str:
    kept = f" and `{IMITATION_V2}/<model>_s<seed>/{_protocol_file(track)}`" if retrained else ""
    return f"Source: `{RACING_OLD}/summary.csv`{kept}."


def _agent_cell(agent: str, retrained: Sequence[str]) -> str:
    return f"{agent} (retrained)" if agent in retrained else agent


@section("racing-protocol-extras")
def racing_protocol_extras(src: Sources) -> str:
    """Gap, overtakes and races with an unfinished car on the oval, from the protocol runs."""
    rows, retrained = _protocol_rows(src, "oval")
    body = [
        [
            _agent_cell(r["agent"], retrained),
            r["seeds"],
            _old(r, "races_not_finished", 1),
            _old(r, "border_collisions_per_lap", 3),
            _old(r, "overtakes", 1),
            _old(r, "gap_m", 1),
        ]
        for r in rows
    ]
    lines = [
        _protocol_note(retrained, "Table I above"),
        "",
        *table(["model", "seeds", "races not finished (of 20)", "border/lap", "overtakes/race", "gap [m]"], body),
        "",
        _protocol_source("oval", retrained),
    ]
    return "\n".join(lines)


@section("racing-circuit")
def racing_circuit(src: Sources) -> str:
    """The oval-trained models raced on the circuit, from the protocol runs (the runner races only scripted agents there)."""
    rows, retrained = _protocol_rows(src, "circuit")
    rows = [r for r in rows if r["agent"] != "heuristic"]
    body = [
        [
            _agent_cell(r["agent"], retrained),
            r["seeds"],
            _old(r, "border_collisions"),
            _old(r, "car_collisions"),
            _old(r, "dnf"),
            _old(r, "races_not_finished", 1),
            _old(r, "lap_time_s", 1),
        ]
        for r in rows
    ]
    finished = [r["agent"] for r in rows if number(r["dnf"]) < 5]
    verdict = (
        "No oval-trained model finishes a race on the circuit: every car of every model is a DNF in every race."
        if not finished
        else f"Models with a finishing car: {', '.join(finished)}."
    )
    lines = [
        _protocol_note(retrained, "the leaderboard"),
        "",
        *table(
            [
                "model",
                "seeds",
                "border coll./race",
                "car coll./race",
                "DNF cars/race (of 5)",
                "races not finished (of 20)",
                "lap time [s]",
            ],
            body,
        ),
        "",
        verdict,
        "",
        _protocol_source("circuit", retrained),
    ]
    return "\n".join(lines)


@section("racing-readme")
def racing_readme(src: Sources) -> str:
    """The README's racing findings: leaderboard figures (IQM) and the SAC/PPO ratio."""
    from racing.experiments import PAPER_SAC_PPO_RATIO

    rows = runs(src, OVAL)

    def v(agent: str, metric: str) -> float:
        return iqm(src, OVAL, agent, metric)

    seeds, ratios = sac_ppo_ratios(src)
    never = [a for a in agents_of(rows) if all(x == 1.0 for x in column(by_agent(rows, a), "dnf_rate"))]
    lines = [
        f"- `sac` and `ppo` both race: {v('sac', 'race_time_s'):.2f} s and {v('ppo', 'race_time_s'):.2f} s per 5-lap "
        f"race, against {v('heuristic', 'race_time_s'):.2f} s for the scripted `heuristic` (leaderboard IQMs). The "
        f"SAC/PPO race-time ratio is {pm(ratios, 3)} (mean over seeds ± 95 % t half-width; per seed "
        f"{per_seed(ratios)}; paper {PAPER_SAC_PPO_RATIO:.3f}).",
        f"- Border collisions per car per race: `sac` {v('sac', 'border_collisions'):.2f}, `ppo` "
        f"{v('ppo', 'border_collisions'):.2f}; car collisions {v('sac', 'car_collisions'):.2f} and "
        f"{v('ppo', 'car_collisions'):.2f}.",
        f"- Fastest model (lowest race-time IQM): `{min(agents_of(rows), key=lambda a: _nan_last(v(a, 'race_time_s')))}`. "
        f"No car finished a race on any seed: {', '.join(f'`{a}`' for a in never)}.",
        "",
        source_line(src, f"`{STANDARD}/leaderboard.csv` and `runs.csv`"),
    ]
    return "\n".join(lines)


def _nan_last(x: float) -> float:
    return math.inf if math.isnan(x) else x


CROSS_MACHINE = "docs/results/racing/cross-machine"


@section("racing-cross-machine")
def racing_cross_machine(src: Sources) -> str:
    """A published model's protocol races on another machine beside its committed races (scripts/racing/cross_machine.py)."""
    from benchmarks.stats import iqm as iqm_of
    from benchmarks.stats import stratified_bootstrap_ci

    def row(machine: str, races: Mapping[str, Sequence[float]]) -> list[str]:
        times = [t for t in races["race_time_s"] if not math.isnan(t)]
        low, high = stratified_bootstrap_ci(times, iqm_of, seed=0)
        return [
            machine,
            str(len(races["race_time_s"])),
            f"{sum(races['dnf']):.0f}",
            pm(times),
            f"{iqm_of(times):.2f} [{low:.2f}, {high:.2f}]",
            f"{min(times):.2f}-{max(times):.2f}",
            f"{min(races['steps']):,.0f}-{max(races['steps']):,.0f}",
        ]

    files = sorted(src.path(CROSS_MACHINE).glob("*.json"))
    if not files:
        raise ReportError(f"{CROSS_MACHINE} holds no cross-machine run")
    lines = []
    for f in files:
        doc = src.json(f"{CROSS_MACHINE}/{f.name}")
        here = doc["here"]
        lines += [
            f"`{f.stem}`: `{doc['command']}`",
            "",
            *table(
                [
                    "machine",
                    "races",
                    "cars not finished",
                    "race time, mean ± t 95 % [s]",
                    "IQM [95 % CI] [s]",
                    "range [s]",
                    "steps",
                ],
                [
                    row("committed rows (Intel Xeon, torch AVX512)", doc["committed_races"]),
                    row(f"{here['cpu']}, torch {here['torch_cpu_capability']}", doc["here_races"]),
                ],
            ),
            "",
        ]
    return "\n".join(lines).rstrip()


GENERAL = "docs/results/racing/generalisation"
GENERAL_MODELS = "docs/results/racing/models-general"
TRAINED_ON_LABEL = {"heuristic": "(scripted)", "oval-v0": "oval, obs v0", "procedural-v1": "procedural, obs v1"}
RACED_ON_LABEL = {"heldout": "20 held-out generated", "oval": "oval", "circuit": "circuit"}


def _general_seeds(src: Sources) -> dict[tuple[str, str, str], list[dict[str, str]]]:
    out: dict[tuple[str, str, str], list[dict[str, str]]] = {}
    for r in src.csv(f"{GENERAL}/per_seed.csv"):
        out.setdefault((r["trained_on"], r["agent"], r["raced_on"]), []).append(r)
    trained, raced = list(TRAINED_ON_LABEL), list(RACED_ON_LABEL)

    def order(key: tuple[str, str, str]) -> tuple[int, str, int]:
        return (
            trained.index(key[0]) if key[0] in trained else 99,
            key[1],
            raced.index(key[2]) if key[2] in raced else 99,
        )

    return {k: sorted(out[k], key=lambda r: int(r["seed"])) for k in sorted(out, key=order)}


def _cars_finished(rows: Sequence[Mapping[str, str]]) -> list[float]:
    return [1.0 - number(r["dnf"]) / 5.0 for r in rows]


def _general_source(src: Sources) -> str:
    doc = src.json(f"{GENERAL}/manifest.json")
    inv = doc["invocations"]
    return (
        f"Source: `{GENERAL}/per_seed.csv` (per-race rows in `per_race.csv`), raced by "
        + "; ".join(f"`{i['command']}` ({i['date']}, {i['code_version']})" for i in inv if i["parts"])
        + f"; every invocation is in `{GENERAL}/manifest.json`. Models: `{RACING_MODELS}` (oval, v0) and "
        f"`{GENERAL_MODELS}` (procedural, v1)."
    )


def _general_training_minutes(src: Sources, agent: str) -> list[float]:
    found = sorted(src.path(GENERAL_MODELS).glob(f"{agent}_s*/timings.json"))
    return [src.json(f"{GENERAL_MODELS}/{f.parent.name}/timings.json")["total_s"] / 60 for f in found]


def general_targets(src: Sources) -> list[tuple[str, str, bool]]:
    """Issue 18's targets for ``sac`` trained on procedural tracks: (target, measured, met)."""
    g = _general_seeds(src)
    if not any(k[:2] == ("procedural-v1", "sac") for k in g):
        return [("every target (no procedural `sac` model raced yet)", "not measured", False)]

    def m(key: tuple[str, str, str], col: str) -> list[float]:
        return [number(r[col]) for r in g[key]]

    out = []
    for raced in ("heldout", "circuit"):
        key = ("procedural-v1", "sac", raced)
        cars = _cars_finished(g[key])
        out.append((f"at least 95 % of cars finish ({RACED_ON_LABEL[raced]})", pm(cars, 3), mean(cars) >= 0.95))
        border = m(key, "border_per_lap")
        out.append(
            (f"at most 0.2 border contacts per lap ({RACED_ON_LABEL[raced]})", pm(border, 3), mean(border) <= 0.2)
        )
    circuit = m(("procedural-v1", "sac", "circuit"), "time_ratio")
    out.append(("faster than the heuristic on the circuit (time ratio < 1)", pm(circuit, 3), mean(circuit) < 1.0))
    own, oval = m(("procedural-v1", "sac", "oval"), "time_ratio"), m(("oval-v0", "sac", "oval"), "time_ratio")
    rel = mean(own) / mean(oval)
    out.append(
        (
            "on the oval, within 1.10x the oval-trained sac's race time",
            f"{rel:.3f}x (time ratios {pm(own, 3)} against {pm(oval, 3)})",
            rel <= 1.10,
        )
    )
    minutes = _general_training_minutes(src, "sac")
    out.append(
        (
            "training and selection within 60 min on the 2-core machine",
            f"{pm(minutes, 1)} min (per seed {per_seed(minutes, '{:.1f}')})",
            bool(minutes) and max(minutes) <= 60,
        )
    )
    return out


@section("racing-generalisation")
def racing_generalisation(src: Sources) -> str:
    """The generalisation table: models trained on the oval (v0) and on procedural tracks (v1), raced on tracks they never saw."""
    g = _general_seeds(src)
    body = []
    for (trained, agent, raced), rows in g.items():
        body.append(
            [
                TRAINED_ON_LABEL.get(trained, trained),
                agent,
                RACED_ON_LABEL.get(raced, raced),
                f"{len(rows)} × {rows[0]['races']}",
                pm(_cars_finished(rows), 3),
                pm(column(rows, "all_finished"), 2),
                pm(column(rows, "dnf"), 2),
                pm(column(rows, "border_per_lap"), 3),
                pm(column(rows, "car_per_lap"), 3),
                pm(column(rows, "time_ratio"), 3),
            ]
        )
    targets = general_targets(src)
    lines = [
        *table(
            [
                "trained on",
                "agent",
                "raced on",
                "seeds × races",
                "cars finished",
                "races every car finished",
                "DNF cars / race",
                "border contacts / lap",
                "car contacts / lap",
                "race time / heuristic's",
            ],
            body,
        ),
        "",
        "Mean over training seeds ± 95 % t half-width (n/a: no lap completed, or one seed). The race-time ratio is "
        "per race, over races with a finisher, against the heuristic on the same race (same track, grid and jitter).",
        "",
        "Targets for `sac` trained on procedural tracks:",
        "",
        *table(["target", "measured", "met"], [[t, v, "yes" if ok else "**no**"] for t, v, ok in targets]),
        "",
        _general_source(src),
    ]
    return "\n".join(lines)


@section("racing-generalisation-readme")
def racing_generalisation_readme(src: Sources) -> str:
    """The README's generalisation findings: cars finished and race time on unseen tracks, and the targets met."""
    g = _general_seeds(src)
    parts = []
    for trained in ("oval-v0", "procedural-v1"):
        cells = []
        for raced in ("heldout", "circuit"):
            rows = g.get((trained, "sac", raced))
            if rows:
                cells.append(
                    f"{RACED_ON_LABEL[raced]} tracks {pm(_cars_finished(rows), 2)} of cars finish"
                    + (
                        f", race time {pm(column(rows, 'time_ratio'), 2)}× the heuristic's"
                        if any(math.isfinite(x) for x in column(rows, "time_ratio"))
                        else ""
                    )
                )
        parts.append(f"- `sac` trained on the {TRAINED_ON_LABEL[trained]}: " + "; ".join(cells) + ".")
    targets = general_targets(src)
    met = [t for t, _, ok in targets if ok]
    parts.append(
        f"- Issue 18's targets for procedural `sac`: {len(met)} of {len(targets)} met"
        + ("; missed: " + "; ".join(f"{t} ({v})" for t, v, ok in targets if not ok) if len(met) < len(targets) else "")
        + ". Table: `docs/results/racing.md`, generalisation."
    )
    return "\n".join([*parts, "", _general_source(src)])


PERF_AB = "docs/results/perf/racing-ab"
"""Alternated ``drivebench perf racing`` runs of the code before and after a speed change (``about.json`` names both)."""


@section("racing-perf-ab")
def racing_perf_ab(src: Sources) -> str:
    """Before and after a racing speed change: each row's and each ratio's median over alternated perf runs."""
    about = src.json(f"{PERF_AB}/about.json")
    if not isinstance(about, dict) or not {"before", "after", "runs", "how"} <= set(about):
        raise ReportError(f"{PERF_AB}/about.json must name before, after, runs and how")
    sides = {
        side: [src.json(f"{PERF_AB}/{side}-{k}.json") for k in range(1, int(about["runs"]) + 1)]
        for side in ("before", "after")
    }

    def medians(side: str, key: str, field: str) -> dict[str, tuple[str, float]]:
        values: dict[str, list[float]] = {}
        labels: dict[str, str] = {}
        for doc in sides[side]:
            for item in doc[key]:  # type: ignore[index]
                values.setdefault(item["name"], []).append(float(item[field]))
                labels[item["name"]] = item["label"]
        return {name: (labels[name], sorted(v)[len(v) // 2]) for name, v in values.items()}

    body = []
    for key, field, fmt in (("rows", "steps_per_s", "{:,.0f}"), ("ratios", "median", "{:.2f}x")):
        before, after = medians("before", key, field), medians("after", key, field)
        for name, (label, b) in before.items():
            if name in after:
                a = after[name][1]
                body.append([label, fmt.format(b), fmt.format(a), f"{a / b:.2f}"])
    runs_n = int(about["runs"])
    lines = [
        *table(["row", f"before (`{about['before']}`)", f"after (`{about['after']}`)", "after / before"], body),
        "",
        f"Median over {runs_n} runs of each side, alternated on one machine ({about['how']}). "
        f"Sources: `{PERF_AB}/before-1..{runs_n}.json`, `after-1..{runs_n}.json`.",
    ]
    ppo = about.get("ppo_quick")
    if ppo:  # a short PPO training on each side: learning time and transitions/s, per run
        k = range(1, int(ppo["runs"]) + 1)
        t = {side: [src.json(f"{PERF_AB}/ppo-quick-{side}-{i}.json") for i in k] for side in ("before", "after")}
        rows = [
            [
                f"run {i}",
                *(
                    f"{float(t[side][i - 1]['learn_s']):.1f} s, {float(t[side][i - 1]['transitions_per_s']):,.0f}/s"
                    for side in ("before", "after")
                ),
            ]  # type: ignore[index]  # noqa: E501
            for i in k
        ]
        lines += [
            "",
            "PPO's learning phase (`learn_s`, transitions/s) on each side:",
            "",
            *table(["", f"before (`{about['before']}`)", f"after (`{ppo.get('after', about['after'])}`)"], rows),
            "",
            f"{ppo['how']}. Sources: `{PERF_AB}/ppo-quick-<side>-<k>.json`.",
        ]
    return "\n".join(lines)


IMITATION_V2 = "results-artefacts/racing/imitation-v2"
"""The kept runs of the imitation retrain (issue 20): ``<agent>_s<seed>/`` as scripts/retrain_imitation.sh keeps them."""
IMITATION_V2_AGENTS = (
    "ppo-offset-0.1", "ppo-offset-0.5", "ppo-gail-0.1", "ppo-gail-0.5", "ppo-gail-bc-0.1", "ppo-gail-bc-0.5",
    "sac-gail-0.1", "sac-gail-0.5", "sac-gail-bc-0.1", "sac-gail-bc-0.5", "ppo-gail-logit-0.1", "ppo-gail-logit-0.5",
)  # fmt: skip
"""Every variant the retrain trains, in the table's order (its chain trains them in another)."""


def _protocol_cell(race_time: float, dnf: float) -> str:
    """A protocol summary's race time of the finishers and DNF cars per race."""
    return f"no car finished, {dnf:.2f} DNF" if math.isnan(race_time) else f"{race_time:.2f} s, {dnf:.2f} DNF"


def _imitation_row(src: Sources, base: str, seeds: Sequence[int], name: str, label: str = "") -> list[str]:
    """One variant's cells: kept seeds, then per seed (``/``-joined) first lap, return at 25 %, selection, protocol."""
    cells: dict[str, list[str]] = {k: [] for k in ("lap", "ret", "sel", "proto")}
    for s in seeds:
        d = f"{base}/{name}_s{s}"
        m = _run_metrics(src, name, s, base) or {}
        lap, ret = m.get("first_lap_k", math.nan), m.get("return_25", math.nan)
        cells["lap"].append("never" if math.isinf(lap) else f"{lap:,.0f} k")
        cells["ret"].append("-" if math.isnan(ret) else f"{ret:.1f}")
        if (src.root / d / "selection.json").exists():
            sel = src.json(f"{d}/selection.json")
            kept = next(c for c in sel["checkpoints"] if c["timesteps"] == sel["selected_timesteps"])  # type: ignore[index]
            finished = int(sel["races"]) - int(kept["races_not_finished"])  # type: ignore[index]
            race_time = float(kept["race_time_s"])  # type: ignore[index]
            time_s = "no car finished" if math.isnan(race_time) else f"{race_time:.1f} s"
            at = int(sel["selected_timesteps"])  # type: ignore[index]
            at_s = f"{at / 1e6:.1f} M" if at >= 1_000_000 else f"{at / 1e3:.0f} k"
            cells["sel"].append(f"{at_s}: {finished}/{sel['races']}, {time_s}")  # type: ignore[index]
        else:
            cells["sel"].append("-")
        has_protocol = "race_time_s" in m
        cells["proto"].append(_protocol_cell(m["race_time_s"], m["dnf"]) if has_protocol else "not raced yet")
    return [f"`{name}`{label}", str(len(seeds)), *(" / ".join(v) for v in cells.values())]


@section("racing-imitation-v2")
def racing_imitation_v2(src: Sources) -> str:
    """The imitation retrain's kept runs (issue 20), per variant and seed, beside the published ``ppo`` and ``sac``."""
    root = src.path(IMITATION_V2)
    kept: dict[str, list[int]] = {}
    for d in sorted(p for p in root.iterdir() if p.is_dir() and (p / "timings.json").exists()):
        name, _, seed = d.name.rpartition("_s")
        if name not in (*IMITATION_V2_AGENTS, *BASELINES):
            raise ReportError(
                f"{IMITATION_V2}/{d.name} is not a run of a retrain variant {IMITATION_V2_AGENTS} or baseline {BASELINES}"
            )
        kept.setdefault(name, []).append(int(seed))
    body = [_imitation_row(src, RACING_MODELS, (0, 1, 2), name, " (published)") for name in BASELINES]
    body += [_imitation_row(src, IMITATION_V2, sorted(kept[n]), n, " (retrained)") for n in BASELINES if n in kept]
    body += [
        _imitation_row(src, IMITATION_V2, sorted(kept[name]), name) for name in IMITATION_V2_AGENTS if name in kept
    ]
    missing = [f"`{name}`" for name in IMITATION_V2_AGENTS if len(kept.get(name, [])) < 3]
    n_runs = sum(len(kept.get(name, [])) for name in IMITATION_V2_AGENTS)
    kept_line = (
        f"All {n_runs} runs kept." if not missing else f"{n_runs} of {3 * len(IMITATION_V2_AGENTS)} runs kept so far."
    )
    short = f"Still short of 3 seeds: {', '.join(missing)}. " if missing else ""
    head = ["model", "seeds", "first finished lap (training)", "return at 25 % of the budget", "selection: kept checkpoint, races finished, mean time", "protocol: race time, DNF cars"]  # fmt: skip
    return "\n".join(
        [
            f"{kept_line} {_baselines_note(src)} Per seed, `/`-separated in seed order:",
            "",
            *table(head, body),
            "",
            "First finished lap: the agent steps of the first training-curve row (one per 5,000 steps) whose car-episodes "
            "completed a lap on average more than 0; return at 25 %: the mean extrinsic training return of the first row "
            "at or after a quarter of the run's steps. Selection: the kept checkpoint's 10 held-out races (seed 20,000; "
            "`selection.json`): the races every car finished, and the finishers' mean race time. Protocol: 20 races of 5 laps, race seed 10,000 + training seed; the finishers' mean race "
            "time and the cars per race (of 5) that did not finish "
            "(`scripts/racing/protocol_kept.sh`; the published `ppo` and `sac` from the historical protocol run, "
            f"`{RACING_OLD}/per_seed.csv`). {short}"
            f"Sources: `{IMITATION_V2}/<model>_s<seed>/` (timings, curve, selection, protocol) and `{RACING_MODELS}/`.",
        ]
    )


BASELINES = ("ppo", "sac")
"""The algorithms without imitation: published (trained at 02bf715) and retrained with the variants' code."""


def _baseline_base(src: Sources, name: str) -> str:
    """Where the question table takes a baseline from: the retrain's own runs of it once all 3 seeds are kept and
    raced (the same code as the variants), else the published models."""
    kept = all((src.root / IMITATION_V2 / f"{name}_s{s}" / "protocol-summary.json").exists() for s in (0, 1, 2))
    return IMITATION_V2 if kept else RACING_MODELS


def _baselines_note(src: Sources) -> str:
    """Which ``ppo`` and ``sac`` the comparisons use."""
    parts = [
        f"`{n}` retrained with the variants' code (`{IMITATION_V2}/{n}_s*`)"
        if _baseline_base(src, n) == IMITATION_V2
        else f"the published `{n}` (trained before the progress-jump reward rule of commit `5e3fb2c`)"
        for n in BASELINES
    ]
    return f"Baselines without imitation in the comparisons: {' and '.join(parts)}."


PUBLISHED = "@published"
"""Suffix naming the published model of a baseline (``ppo@published``) where a comparison needs both."""


def _run_metrics(src: Sources, name: str, seed: int, base: str | None = None) -> dict[str, float] | None:
    """One run's early and final figures (see :func:`racing_imitation_questions`); None if it is not kept (yet).
    ``base``: the directory of the run (default: the baselines' per :func:`_baseline_base`, else the retrain's);
    ``<baseline>@published`` is the published model whatever the default."""
    if name.endswith(PUBLISHED):
        name, base = name.removesuffix(PUBLISHED), RACING_MODELS
    if base is None:
        base = _baseline_base(src, name) if name in BASELINES else IMITATION_V2
    d = f"{base}/{name}_s{seed}"
    if not (src.root / d / "timings.json").exists():
        return None
    total = float(src.json(f"{d}/timings.json")["timesteps"])  # type: ignore[index]
    rows = src.csv(f"{d}/training_curve.csv")
    first = next((number(r["timesteps"]) for r in rows if number(r.get("mean_laps")) > 0), math.inf)
    later = [r for r in rows if number(r["timesteps"]) >= 0.25 * total and not math.isnan(number(r["mean_return"]))]
    late = [number(r["mean_return"]) for r in rows if number(r["timesteps"]) >= 0.8 * total]
    late = [v for v in late if not math.isnan(v)]
    out = {
        "first_lap_k": first / 1e3,
        "return_25": number(later[0]["mean_return"]) if later else math.nan,
        "return_end": sum(late) / len(late) if late else math.nan,
    }
    if base == RACING_MODELS:
        row = next(r for r in src.csv(f"{RACING_OLD}/per_seed.csv") if r["agent"] == name and int(r["seed"]) == seed)
        out["race_time_s"], out["dnf"] = number(row["race_time_s"]), number(row["dnf"])
    elif (src.root / d / "protocol-summary.json").exists():
        p = src.json(f"{d}/protocol-summary.json")
        out["race_time_s"], out["dnf"] = number(p["race_time_s"]), number(p["dnf"])  # type: ignore[index]
    return out


_QUESTIONS = (
    ("Does GAIL help early?", "gail", "", ("first_lap_k", "return_25")),
    ("Does GAIL help at the end?", "gail", "", ("race_time_s", "dnf", "return_end")),
    ("Does BC hurt?", "gail-bc", "gail", ("race_time_s", "dnf", "return_25", "return_end")),
    (
        "Does BC hurt? (against the plain algorithm, as the paper compares)",
        "gail-bc",
        "",
        ("first_lap_k", "return_25", "race_time_s", "dnf", "return_end"),
    ),
    ("Is SAC faster than PPO?", "sac", "ppo", ("race_time_s", "dnf")),
    ("Does a constant offset alone stop PPO? (the control)", "offset", "", ("first_lap_k", "dnf")),
    ("Does centring the GAIL reward help PPO?", "logit", "", ("first_lap_k", "race_time_s", "dnf")),
    (
        "Does the code version change the baselines? (retrained with the variants' code - published)",
        "code",
        "",
        ("first_lap_k", "return_25", "race_time_s", "dnf", "return_end"),
    ),
)
_METRIC = {
    "first_lap_k": "first finished lap [k steps]",
    "return_25": "return at 25 %",
    "return_end": "training return, last 20 %",
    "race_time_s": "protocol race time [s]",
    "dnf": "protocol DNF cars per race",
}
_BETTER = {"first_lap_k": -1, "return_25": 1, "return_end": 1, "race_time_s": -1, "dnf": -1}
"""The sign of model - baseline when the model is the better one: an earlier lap, a higher return, a faster race, fewer DNF."""


def _seed_verdict(x: float, y: float, metric: str) -> int:
    """+1 if the model beat its baseline on this seed, -1 if it lost, 0 on a tie. A first lap that never
    came or a race with no finisher counts as the worst value, so it loses to any real one."""
    worst = math.inf if _BETTER[metric] < 0 else -math.inf
    xv, yv = (worst if math.isinf(v) or math.isnan(v) else v for v in (x, y))
    if xv == yv:
        return 0
    return 1 if (xv - yv) * _BETTER[metric] > 0 else -1


def _reading(c: _Comparison) -> str:
    """What 3 seeds say: the t-interval of model - baseline (if every seed has a number), then the seed count."""
    if not c.complete:
        interval = "no interval (a seed never lapped or had no finisher)"
    elif c.shown:
        interval = f"{'better' if c.shown > 0 else 'worse'} (interval excludes 0)"
    else:
        interval = "no difference shown (interval includes 0)"
    counts = [(sum(v == k for v in c.verdicts), word) for k, word in ((1, "better"), (-1, "worse"), (0, "tied"))]
    seeds = ", ".join(f"{word} on {n}" for n, word in counts if n)
    return f"{interval}; {seeds} of {len(c.verdicts)} seeds"


def _pairs(kind: str, against: str) -> list[tuple[str, str]]:
    """The (model, baseline) pairs of one question, compared seed by seed."""
    if kind == "sac":
        return [("sac", "ppo"), ("sac-gail-0.1", "ppo-gail-0.1"), ("sac-gail-0.5", "ppo-gail-0.5"), ("sac-gail-bc-0.1", "ppo-gail-bc-0.1"), ("sac-gail-bc-0.5", "ppo-gail-bc-0.5")]  # fmt: skip  # noqa: E501
    if kind == "offset":
        return [("ppo-offset-0.1", "ppo"), ("ppo-offset-0.5", "ppo")]
    if kind == "logit":  # the centred reward against the uncentred softplus, same strength
        return [("ppo-gail-logit-0.1", "ppo-gail-0.1"), ("ppo-gail-logit-0.5", "ppo-gail-0.5")]
    if kind == "code":  # each baseline retrained with the variants' code against the published one
        return [(a, f"{a}{PUBLISHED}") for a in BASELINES]
    algos = ("ppo", "sac")
    return [(f"{a}-{kind}-{s}", f"{a}-{against}-{s}" if against else a) for a in algos for s in ("0.1", "0.5")]


def _difference_cell(x: float, y: float) -> str:
    """Model minus baseline on one seed; a first lap that never came (infinite) or a race time with no
    finisher (NaN) is named, not subtracted."""
    for missing, word, fmt in ((math.isinf, "never", ",.0f"), (math.isnan, "no finisher", ",.2f")):
        if missing(x) and missing(y):
            return f"both {word}"
        if missing(x):
            return f"{word} (baseline {y:{fmt}})"
        if missing(y):
            return f"baseline {word} ({x:{fmt}})"
    return f"{x - y:+.2f}"


class _Comparison(NamedTuple):
    """One row of the question table: a model against its baseline on one metric, seed by seed."""

    question: str
    model: str
    baseline: str
    metric: str
    cells: tuple[str, ...]
    mean_d: float
    half: float
    complete: bool
    verdicts: tuple[int, ...]

    @property
    def shown(self) -> int:
        """+1 / -1 if the 3 seeds' interval excludes 0 in the model's favour / against it, else 0."""
        if len(self.cells) < 3 or not self.complete or not abs(self.mean_d) > self.half:
            return 0
        return 1 if self.mean_d * _BETTER[self.metric] > 0 else -1

    def interval(self) -> str:
        partial = "" if len(self.cells) == 3 else f" ({len(self.cells)} seeds)"
        ok = self.complete and math.isfinite(self.half)
        return f"{self.mean_d:+.2f} ± {self.half:.2f}{partial}" if ok else "-"


def _comparisons(src: Sources) -> list[_Comparison]:
    """Every (question, model, baseline, metric) of :data:`_QUESTIONS` with at least one seed of both runs."""
    out = []
    for question, kind, against, metrics in _QUESTIONS:
        for model, baseline in _pairs(kind, against):
            if baseline.endswith(PUBLISHED) and _baseline_base(src, model) == RACING_MODELS:
                continue  # not retrained (yet): it is the published model itself
            for metric in metrics:
                diffs, cells, verdicts = [], [], []
                for seed in (0, 1, 2):
                    a, b = _run_metrics(src, model, seed), _run_metrics(src, baseline, seed)
                    if a is None or b is None or metric not in a or metric not in b:
                        continue
                    x, y = a[metric], b[metric]
                    cells.append(f"s{seed}: {_difference_cell(x, y)}")
                    diffs.append(x - y if not (math.isinf(x) or math.isinf(y)) else math.nan)
                    verdicts.append(_seed_verdict(x, y, metric))
                if not cells:
                    continue
                # An interval only over seeds that all have a number: one that never lapped or had no finisher
                # is not dropped from it silently (t_interval would), it leaves the cell empty.
                mean_d, half = t_interval(diffs)
                complete = all(map(math.isfinite, diffs))
                out.append(
                    _Comparison(
                        question, model, baseline, metric, tuple(cells), mean_d, half, complete, tuple(verdicts)
                    )
                )
    return out


@section("racing-imitation-questions")
def racing_imitation_questions(src: Sources) -> str:
    """The paper's imitation questions from the retrain: per question, model - baseline per training seed, t-interval over 3."""
    body = []
    for c in _comparisons(src):
        if len(c.cells) < 3:
            reading = f"pending ({len(c.cells)} of 3 seeds)"
        else:
            reading = _reading(c)
        body.append(
            [c.question, f"`{c.model}` - `{c.baseline}`", _METRIC[c.metric], " / ".join(c.cells), c.interval(), reading]
        )
    head = ["question", "model - baseline", "metric", "per seed", "mean ± 95 % t (3 seeds)", "reading"]
    return "\n".join(
        [
            *table(head, body),
            "",
            "Each cell compares a model with its baseline trained on the same seed (0, 1, 2). Early: the first "
            'training-curve row whose car-episodes completed a lap ("never" when none did) and the training return at '
            "a quarter of the budget. End: the protocol's 20 races of 5 laps (the finishers' mean race time, and the "
            "cars per race that did not finish), and the mean extrinsic training return over the last 20 % of the "
            "run's steps (the paper's \"cumulative reward\" at the end of training). "
            f"{_baselines_note(src)} A question is answered only when all 3 seeds are in. Reading: "
            "better or worse for the model (an earlier first lap, a higher return, a faster race, fewer cars DNF "
            "are better) when the 95 % t-interval of the 3 seeds' differences excludes 0; then on how many seeds "
            "the model beat its baseline, a lap that never came or a race with no finisher counting as the worst "
            "(with 3 seeds, 3 of 3 is descriptive, not significant: a two-sided sign test on 3 seeds cannot go "
            "below p = 0.25). Sources: "
            f"`{IMITATION_V2}/`, `{RACING_MODELS}/`, `{RACING_OLD}/per_seed.csv`.",
        ]
    )


@section("racing-imitation-answers")
def racing_imitation_answers(src: Sources) -> str:
    """Per question of the table above: the comparisons whose interval excludes 0, the ones every seed agrees on
    without an interval, and how many show no difference."""
    by_question: dict[str, list[_Comparison]] = {}
    for c in _comparisons(src):
        by_question.setdefault(c.question.split(" (")[0], []).append(c)
    body = []
    for question, cs in by_question.items():
        if any(len(c.cells) < 3 for c in cs):
            body.append([question, "pending: a run is not kept yet", "", ""])
            continue
        shown = [
            f"`{c.model}` - `{c.baseline}` {'better' if c.shown > 0 else 'worse'} on {_METRIC[c.metric]}: {c.interval()}"
            for c in cs
            if c.shown
        ]
        unanimous = [
            f"`{c.model}` - `{c.baseline}` {'better' if c.verdicts[0] > 0 else 'worse'} on {_METRIC[c.metric]}"
            for c in cs
            if not c.complete and len(set(c.verdicts)) == 1 and c.verdicts[0] != 0
        ]
        none = sum(1 for c in cs if c.complete and not c.shown)
        body.append(
            [
                question,
                "; ".join(shown) or "none",
                "; ".join(unanimous) or "none",
                f"{none} of {len(cs)}",
            ]
        )
    head = [
        "question",
        "differences shown (mean ± 95 % t over 3 seeds, model - baseline)",
        "no interval (a seed never lapped or had no finisher), same direction on 3 of 3 seeds",
        "comparisons with no difference shown",
    ]
    return "\n".join(
        [
            *table(head, body),
            "",
            'Generated from the comparisons of the table above (the two "Does BC hurt?" baselines together). '
            f"Sources: `{IMITATION_V2}/`, `{RACING_MODELS}/`, `{RACING_OLD}/per_seed.csv`.",
        ]
    )
