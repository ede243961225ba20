"""Train, select and publish the racing models; race them with the paper's protocol (a tool, not the results pipeline).

Run (trains what is missing, resumable; ``sac`` of each seed first, since it records
the demonstrations of that seed's GAIL and BC agents)::

    nice -n 5 .venv/bin/python -m racing.experiments --seeds 0 1 2 --budget standard \\
        --models runs/racing-selected --out docs/results/racing --workers 2 \\
        --publish docs/results/racing/models

What it is for: the orchestration the runner does not do, i.e. training the 10
learned racing agents two at a time in the order the imitation agents need (their
demonstrations come from the same seed's ``sac``), and publishing the selected models
inference-only into ``docs/results/racing/models/`` (:func:`publish`), which the
``standard`` suite then evaluates.

What it is not: the source of the published racing numbers. Table I, the SAC/PPO
ratio and every headline figure come from the standard run
(``drivebench run --suite standard``, ``docs/results/standard/runs.csv``) and are put
into the pages by ``drivebench report`` (sections in ``docs/report/racing.py``). Its protocol tables (``--out``) record what
the runner does not (gap, overtakes, races with an unfinished car, learned models on
the circuit); the results page shows those, labelled historical, through report
sections that read the committed ``summary.csv``. The report also computes the
training-curve phases (:func:`curve_phases`) from the published models'
``training_curve.csv``.

Models live in ``<models>/<agent>_s<seed>/`` (weights-only; see :mod:`racing.training`).
Every model trained on the oval is evaluated with :mod:`racing.protocol` (5 cars with
that model, 20 races of 5 laps, seeded) on the oval and on the circuit. Writes to
``--out``: ``per_race.csv`` (one row per track, agent, seed, race), ``per_seed.csv``
(one row per track, agent, seed), ``summary.csv`` / ``summary.md`` (per track and agent:
mean and 95 % t-interval over seeds), ``ratios.csv`` (the SAC/PPO race-time ratio per
seed and its mean, the paper's 65.2 / 72.0 = 0.906) and the paper's Fig. 6 as PNGs
(``fig6_return.png``, ``fig6_episode_length.png``: one curve per model, mean over seeds;
plus ``fig6_laps.png``, laps per car-episode, since training races have a fixed length),
``curve_phases.csv`` (training return and laps in the first third and last fifth of
each run) and ``training.csv`` (per run: training and selection minutes, the checkpoint
kept).
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.stats import t_interval
from racing.catalogue import env_id

TRACKS = ("oval", "circuit")  # the paper's protocol races these two; training is on the first
ENV_ID = env_id(TRACKS[0])
METRICS = (
    "border_collisions",
    "car_collisions",
    "race_time_s",
    "lap_time_s",
    "dnf",
    "return",
    "overtakes",
    "gap_m",
    "resets",
    "border_collisions_per_lap",
    "races_not_finished",
)
PAPER_TABLE_I: dict[str, dict[str, float]] = {
    # The paper's Table I: average border collisions, car collisions and race time [s] per race.
    "ppo": {"border_collisions": 1, "car_collisions": 50, "race_time_s": 72.0},
    "sac": {"border_collisions": 0, "car_collisions": 5, "race_time_s": 65.2},
    "sac-gail-0.1": {"border_collisions": 0, "car_collisions": 22, "race_time_s": 67.5},
    "sac-gail-0.5": {"border_collisions": 0, "car_collisions": 5, "race_time_s": 65.3},
    "ppo-gail-0.1": {"border_collisions": 1, "car_collisions": 48, "race_time_s": 69.9},
    "ppo-gail-0.5": {"border_collisions": 1, "car_collisions": 20, "race_time_s": 71.4},
    "ppo-gail-bc-0.1": {"border_collisions": 0, "car_collisions": 28, "race_time_s": 78.3},
}
PAPER_SAC_PPO_RATIO = 65.2 / 72.0


def model_dir(models: str | Path, agent: str, seed: int) -> Path:
    """Where ``agent``'s model of ``seed`` lives."""
    return Path(models) / f"{agent}_s{seed}"


def _train_one(job: tuple[str, int, str, str]) -> str:
    """Train one (agent, seed) in a worker process; returns what it did, for the log."""
    from racing.training import train_agent

    agent, seed, budget, models = job
    out = model_dir(models, agent, seed)
    t0 = time.perf_counter()
    # Demonstrations come from the expert each config names (racing/configs, `demos.expert`),
    # never from whichever cells of this run happen to exist.
    train_agent(agent, ENV_ID, seed, budget, out, threads=1)  # workers share the cores
    return f"trained {agent} seed {seed} in {time.perf_counter() - t0:.0f} s -> {out}"


def _pool_map(fn: Any, jobs: Sequence[Any], workers: int) -> list[Any]:
    """``fn`` over ``jobs`` in ``workers`` fresh processes (in this process if 1), printing each result."""
    if workers <= 1 or len(jobs) <= 1:
        results = []
        for job in jobs:
            results.append(fn(job))
            print(f"{time.strftime('%H:%M:%S')} {results[-1] if isinstance(results[-1], str) else job}", flush=True)
        return results
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed

    with ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn")) as pool:
        futures = {pool.submit(fn, job): k for k, job in enumerate(jobs)}
        results: list[Any] = [None] * len(jobs)
        for fut in as_completed(futures):
            results[futures[fut]] = fut.result()
            r = results[futures[fut]]
            print(f"{time.strftime('%H:%M:%S')} {r if isinstance(r, str) else jobs[futures[fut]]}", flush=True)
    return results


def train_missing(
    agents: Sequence[str], seeds: Sequence[int], budget: str, models: str | Path, workers: int = 1
) -> None:
    """Train every (agent, seed) without a finished model, ``workers`` at a time.

    Two waves: first every agent that needs no demonstrations (``sac``, ``ppo``), then
    the GAIL/BC agents, whose demonstrations are recorded from the same seed's ``sac``.
    """
    from racing.training import load_config

    def todo(agent: str, seed: int) -> bool:
        return not (model_dir(models, agent, seed) / "timings.json").is_file()

    imitation = {a for a in agents if (cfg := load_config(a, budget))["gail"] or cfg["bc"]}
    for wave in ([a for a in agents if a not in imitation], [a for a in agents if a in imitation]):
        jobs = [(a, s, budget, str(models)) for s in seeds for a in wave if todo(a, s)]
        if jobs:
            print(
                f"{time.strftime('%H:%M:%S')} training {len(jobs)} model(s) on {workers} worker(s): "
                + ", ".join(f"{a}_s{s}" for a, s, *_ in jobs),
                flush=True,
            )
            _pool_map(_train_one, jobs, workers)


def _sim_version() -> str:
    """Hash of the racing code and track data a protocol result depends on."""
    import hashlib

    root = Path(__file__).parent
    files = sorted([*root.glob("*.py"), *root.glob("tracks/*.json")])
    digest = hashlib.sha256()
    for f in files:
        if f.name not in ("experiments.py", "training.py", "demos.py", "play.py", "render.py"):
            digest.update(f.name.encode() + f.read_bytes())
    return digest.hexdigest()[:16]


def _evaluate_one(job: tuple[str, str, int, str, int, int, int]) -> list[dict[str, Any]]:
    """Protocol rows of one (track, agent, seed), cached as ``<model>/protocol_<track>.json``.

    The cache is used while the model file, the protocol settings and the racing code
    (:func:`_sim_version`) are unchanged; ``heuristic`` rows are cached under
    ``<models>/heuristic_s<seed>/``.
    """
    import json

    import torch

    from benchmarks import agents as registry
    from benchmarks.io import atomic_write_json
    from racing import protocol

    track, agent, seed, models, races, laps, max_steps = job
    torch.set_num_threads(1)
    md = None if agent == "heuristic" else model_dir(models, agent, seed)
    weights = None if md is None else md / "policy.safetensors"
    key = {
        "track": track,
        "races": races,
        "laps": laps,
        "max_steps": max_steps,
        "eval_seed": protocol.EVAL_SEED_OFFSET + seed,
        "start_jitter": protocol.START_JITTER,
        "sim": _sim_version(),
        "model_mtime": None if weights is None else weights.stat().st_mtime,
    }
    cache = model_dir(models, agent, seed) / f"protocol_{track}.json"
    if cache.is_file():
        doc = json.loads(cache.read_text())
        if doc.get("key") == key:
            return doc["rows"]
    track_env_id = env_id(track)
    policy = registry.make(agent, track_env_id, model_dir=md, seed=seed)
    rows = [
        {"track": track, "agent": agent, "seed": seed, **r}
        for r in protocol.evaluate(
            policy, track, races=races, laps=laps, seed=protocol.EVAL_SEED_OFFSET + seed, max_steps=max_steps
        )
    ]
    atomic_write_json(cache, {"key": key, "rows": rows})
    return rows


def evaluate_all(
    agents: Sequence[str],
    seeds: Sequence[int],
    models: str | Path,
    races: int,
    laps: int,
    workers: int = 1,
    max_steps: int = 10_000,
) -> list[dict[str, Any]]:
    """Protocol rows of every (track, agent, seed) with a model; ``heuristic`` needs none.

    A model's rows are cached in its directory and reused while the model file and the
    protocol settings are unchanged, so rerunning after training more models is cheap.
    """
    jobs = [
        (track, agent, seed, str(models), races, laps, max_steps)
        for track in TRACKS
        for agent in agents
        for seed in seeds
        if agent == "heuristic" or (model_dir(models, agent, seed) / "policy.json").is_file()
    ]
    return [row for rows in _pool_map(_evaluate_one, jobs, workers) for row in rows]


def per_seed(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per (track, agent, seed): :func:`racing.protocol.summarize` of its races."""
    from racing.protocol import summarize

    keys = sorted({(r["track"], r["agent"], r["seed"]) for r in rows}, key=lambda k: (TRACKS.index(k[0]), k[1], k[2]))
    out = []
    for track, agent, seed in keys:
        races = [
            {k: v for k, v in r.items() if k not in ("track", "agent", "seed")}
            for r in rows
            if (r["track"], r["agent"], r["seed"]) == (track, agent, seed)
        ]
        s = summarize(races)
        out.append({"track": track, "agent": agent, "seed": seed, "races": s["races"], **{m: s[m] for m in METRICS}})
    return out


def summary(seed_rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per (track, agent): mean and 95 % t-interval half-width over seeds of every metric."""
    out = []
    for track in TRACKS:
        for agent in dict.fromkeys(r["agent"] for r in seed_rows if r["track"] == track):
            rs = [r for r in seed_rows if (r["track"], r["agent"]) == (track, agent)]
            row: dict[str, Any] = {"track": track, "agent": agent, "seeds": len(rs)}
            for m in METRICS:
                row[m], row[f"{m}_ci95"] = t_interval([float(r[m]) for r in rs])
            out.append(row)
    return out


def ratios(seed_rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """SAC/PPO mean race-time ratio per track and seed, and over seeds (paper: 0.906)."""
    out = []
    for track in TRACKS:
        by = {(r["agent"], r["seed"]): r["race_time_s"] for r in seed_rows if r["track"] == track}
        seeds = sorted(
            s
            for a, s in by
            if a == "sac" and math.isfinite(by[("sac", s)]) and math.isfinite(by.get(("ppo", s), math.nan))
        )
        values = [by[("sac", s)] / by[("ppo", s)] for s in seeds]
        for s, v in zip(seeds, values, strict=True):
            out.append({"track": track, "seed": s, "sac_ppo_race_time_ratio": v})
        if values:
            mean, ci = t_interval(values)
            out.append(
                {
                    "track": track,
                    "seed": "mean",
                    "sac_ppo_race_time_ratio": mean,
                    "ci95": ci,
                    "paper": PAPER_SAC_PPO_RATIO,
                }
            )
    return out


def _fmt(mean: float, ci: float, digits: int = 2) -> str:
    if not math.isfinite(mean):
        return "n/a"
    return f"{mean:.{digits}f}" + (f" ± {ci:.{digits}f}" if math.isfinite(ci) else "")


def markdown(rows: Sequence[dict[str, Any]]) -> str:
    """Table I (ours next to the paper's) per track."""
    lines = []
    for track in TRACKS:
        rs = [r for r in rows if r["track"] == track]
        if not rs:
            continue
        lines += [
            f"### {track}",
            "",
            "| model | seeds | border coll./race | car coll./race | race time [s] | lap time [s] | DNF cars/race | races not finished | return | overtakes/race | gap [m] | paper: border / car / time |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for r in rs:
            p = PAPER_TABLE_I.get(r["agent"]) if track == "oval" else None
            paper = f"{p['border_collisions']} / {p['car_collisions']} / {p['race_time_s']} s" if p else "-"
            lines.append(
                f"| {r['agent']} | {r['seeds']} | {_fmt(r['border_collisions'], r['border_collisions_ci95'])} "
                f"| {_fmt(r['car_collisions'], r['car_collisions_ci95'])} | {_fmt(r['race_time_s'], r['race_time_s_ci95'], 1)} "
                f"| {_fmt(r['lap_time_s'], r['lap_time_s_ci95'], 1)} | {_fmt(r['dnf'], r['dnf_ci95'])} "
                f"| {_fmt(r['races_not_finished'], r['races_not_finished_ci95'], 1)} | {_fmt(r['return'], r['return_ci95'], 1)} "
                f"| {_fmt(r['overtakes'], r['overtakes_ci95'], 1)} | {_fmt(r['gap_m'], r['gap_m_ci95'], 1)} | {paper} |"
            )
        lines.append("")
    return "\n".join(lines)


def fig6(agents: Sequence[str], seeds: Sequence[int], models: str | Path, out: Path) -> list[Path]:
    """The paper's Fig. 6: mean return, episode length and laps against training steps, one curve per model.

    A panel per algorithm (the agent name's first part: ``ppo``, ``sac``), whose budgets differ ~7x.
    """
    import csv

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    families = sorted({a.split("-")[0] for a in agents})
    written = []
    for column, name in (
        ("mean_return", "fig6_return.png"),
        ("mean_episode_length", "fig6_episode_length.png"),
        ("mean_laps", "fig6_laps.png"),
    ):
        fig, axes = plt.subplots(1, len(families), figsize=(5 * len(families), 4), squeeze=False)
        for ax, family in zip(axes[0], families, strict=True):
            for agent in (a for a in agents if a.split("-")[0] == family):
                curves = []
                for seed in seeds:
                    f = model_dir(models, agent, seed) / "training_curve.csv"
                    if f.is_file():
                        with f.open() as fh:
                            rs = [r for r in csv.DictReader(fh) if r.get(column) not in (None, "", "nan")]
                        curves.append(
                            (np.array([float(r["timesteps"]) for r in rs]), np.array([float(r[column]) for r in rs]))
                        )
                curves = [c for c in curves if len(c[0])]
                if not curves:
                    continue
                grid = np.linspace(0, min(c[0].max() for c in curves), 100)  # the steps every seed covers
                ys = np.mean([np.interp(grid, t, y) for t, y in curves], axis=0)
                ax.plot(grid, ys, label=f"{agent} ({len(curves)} seeds)")
            ax.set_title(family)
            ax.set_xlabel("training steps (agent transitions)")
            ax.set_ylabel(column.replace("_", " ") + " per car-episode")
            ax.legend(fontsize=7)
        fig.tight_layout()
        path = out / name
        fig.savefig(path, dpi=100)
        plt.close(fig)
        written.append(path)
    return written


def curve_phases(agents: Sequence[str], seeds: Sequence[int], models: str | Path) -> list[dict[str, Any]]:
    """Per (agent, seed): training return and laps early (first third) and late (last fifth) of training.

    Means over the car-episodes logged in ``training_curve.csv`` in each phase. They
    answer "does GAIL help only early?" without reading the plots.
    """
    import csv

    out = []
    for agent in agents:
        for seed in seeds:
            f = model_dir(models, agent, seed) / "training_curve.csv"
            if not f.is_file():
                continue
            with f.open() as fh:
                rows = [r for r in csv.DictReader(fh) if r.get("mean_return") not in (None, "", "nan")]
            if not rows:
                continue
            t = np.array([float(r["timesteps"]) for r in rows])
            end = t.max()
            row: dict[str, Any] = {"agent": agent, "seed": seed, "timesteps": int(end)}
            for phase, mask in (("early", t <= end / 3), ("late", t >= 0.8 * end)):
                for col, name in (("mean_return", "return"), ("mean_laps", "laps")):
                    vals = [
                        float(r[col])
                        for r, m in zip(rows, mask, strict=True)
                        if m and r.get(col) not in (None, "", "nan")
                    ]
                    row[f"{phase}_{name}"] = float(np.mean(vals)) if vals else float("nan")
            out.append(row)
    return out


def training_table(agents: Sequence[str], seeds: Sequence[int], models: str | Path) -> list[dict[str, Any]]:
    """Per (agent, seed): training and selection time, and the checkpoint kept, from ``timings.json``.

    Minutes, as measured by :func:`racing.training.train_agent`. ``selected_timesteps``
    is empty for a run trained without ``select`` (its final model is the one raced);
    ``adopted_from`` names the run a model was re-selected from without retraining
    (``scripts/racing/adopt_selection.py``).
    """
    import json

    out = []
    for agent in agents:
        for seed in seeds:
            f = model_dir(models, agent, seed) / "timings.json"
            if not f.is_file():
                continue
            t = json.loads(f.read_text())
            minutes = {k: round(t[f"{k}_s"] / 60, 2) if f"{k}_s" in t else "" for k in ("learn", "select", "total")}
            out.append(
                {
                    "agent": agent,
                    "seed": seed,
                    "timesteps": t.get("timesteps", ""),
                    "learn_min": minutes["learn"],
                    "select_min": minutes["select"],
                    "total_min": minutes["total"],
                    "selected_timesteps": t.get("selected_timesteps", ""),
                    "transitions_per_s": round(t["transitions_per_s"], 1) if "transitions_per_s" in t else "",
                    "adopted_from": (t.get("adopted_from") or {}).get("run", ""),
                }
            )
    return out


PUBLISH_LIMIT = 1_000_000
"""Bytes: published model copies must stay under this (the repository's rule for committed models)."""


def publish(agents: Sequence[str], seeds: Sequence[int], models: str | Path, dest: str | Path) -> list[Path]:
    """Copy every trained model, inference-only, with its config, timings and curve, into ``dest``.

    :func:`benchmarks.learners.sb3.export_inference` drops the critics, so a 3 x 256
    policy is ~0.6 MB; a copy of 1 MB or more is removed and left out. The copies load
    with ``drivebench eval ... --model <dest>/<agent>_s<seed>``.
    """
    import shutil

    from benchmarks.learners.sb3 import export_inference

    written = []
    for agent in agents:
        for seed in seeds:
            src, dst = model_dir(models, agent, seed), model_dir(dest, agent, seed)
            if not (src / "policy.json").is_file():
                continue
            export_inference(src, dst)
            if (dst / "policy.safetensors").stat().st_size >= PUBLISH_LIMIT:
                shutil.rmtree(dst)
                print(f"{dst}: the inference-only copy is over {PUBLISH_LIMIT} bytes; not published", flush=True)
                continue
            for f in ("config.yaml", "timings.json", "training_curve.csv", "demos.json", "selection.json"):
                if (src / f).is_file():
                    shutil.copy2(src / f, dst / f)
            written.append(dst)
    return written


def main(argv: list[str] | None = None) -> None:
    """Train (resumable), evaluate on both tracks, write tables and plots."""
    from benchmarks.io import atomic_write_text, write_csv
    from racing.training import agents as configured

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    p.add_argument("--agents", nargs="+", default=["heuristic", *configured()])
    p.add_argument("--budget", default="standard")
    p.add_argument("--models", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--races", type=int, default=20)
    p.add_argument("--laps", type=int, default=5)
    p.add_argument("--no-train", action="store_true", help="evaluate the models that exist, train nothing")
    p.add_argument("--workers", type=int, default=1, help="models trained / evaluated at once, one process each")
    p.add_argument("--publish", default=None, help="copy the models, inference-only (< 1 MB each), into this directory")
    a = p.parse_args(argv)
    import torch

    torch.set_num_threads(1)  # more threads only contend on a shared 2-core machine (10x slower here)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    learned = [x for x in a.agents if x != "heuristic"]
    if not a.no_train:
        train_missing(learned, a.seeds, a.budget, a.models, a.workers)
    rows = evaluate_all(a.agents, a.seeds, a.models, a.races, a.laps, a.workers)
    write_csv(out / "per_race.csv", rows)
    seed_rows = per_seed(rows)
    write_csv(out / "per_seed.csv", seed_rows)
    table = summary(seed_rows)
    write_csv(out / "summary.csv", table)
    write_csv(out / "ratios.csv", ratios(seed_rows))
    atomic_write_text(out / "summary.md", markdown(table))
    fig6(learned, a.seeds, a.models, out)
    write_csv(out / "curve_phases.csv", curve_phases(learned, a.seeds, a.models))
    write_csv(out / "training.csv", training_table(learned, a.seeds, a.models))
    if a.publish:
        publish(learned, a.seeds, a.models, a.publish)
    print(markdown(table))


if __name__ == "__main__":
    main()
