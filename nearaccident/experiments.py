"""The near-accident results table: every agent, several seeds, 100 episodes each.

Run (it trains every learned agent per seed, then evaluates all agents)::

    nice -n 5 .venv/bin/python -m nearaccident.experiments --seeds 0 1 2 3 4 \\
        --episodes 100 --budget standard --jobs 2 \\
        --models /tmp/nearaccident-models --out docs/results/nearaccident

Writes to ``--out``: ``episodes.csv`` (one row per agent, seed and episode),
``per_seed.csv`` (one row per agent and seed), ``summary.csv`` (one row per agent:
mean and 95 % t-interval over seeds, pooled episode counts, a Clopper-Pearson 95 %
upper bound on the pooled collision rate) and ``summary.md`` (the same as a table).

Evaluation of seed ``s`` uses ``benchmarks.evaluate(..., seed=s)``, so every agent
meets the same 100 start states, which is what the oracle time ratio needs:
``time_ratio`` is an agent's mean time over its successful episodes divided by the
oracle's mean time over those same episodes. Training streams never reuse the
evaluation's reset seeds (see :mod:`nearaccident.data` and :mod:`nearaccident.training`).
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.runner.stats import t_interval

ENV_ID = "nearaccident/Intersection-v0"
SCRIPTED = ("oracle", "expert-timid", "expert-normal", "expert-aggressive", "expert-switch",
            "full-throttle", "coast", "random")
LEARNED = ("hrl", "hrl-5", "coil-timid", "coil-normal", "coil-aggressive", "bc", "ppo", "hrl-scratch")
MODEL_DIR_OF = {"hrl": "hrl", "hrl-5": "hrl-5", "coil-timid": "hrl", "coil-normal": "hrl", "coil-aggressive": "hrl",
                "bc": "bc", "ppo": "ppo", "hrl-scratch": "hrl-scratch"}
"""Model directory each learned agent is built from (coil-* read the CoIL net trained by hrl's pipeline)."""
OUTCOMES = ("success", "collision", "timeout")


def run_seed(seed: int, episodes: int, budget: str, models: str, agents_to_run: Sequence[str]) -> list[dict[str, Any]]:
    """Train the learned agents of one seed, evaluate every agent; return episode records."""
    import torch

    from benchmarks import agents, envs
    from benchmarks.evaluation import evaluate
    from nearaccident.training import train_agent

    torch.set_num_threads(1)
    root = Path(models) / f"s{seed}"
    timings: dict[str, float] = {}
    needed = {MODEL_DIR_OF[a] for a in agents_to_run if a in MODEL_DIR_OF}
    for name in ("hrl", "hrl-5", "bc", "ppo", "hrl-scratch"):
        if name not in needed:
            continue
        out = root / name
        if (out / "timings.json").is_file():
            continue  # resume: already trained
        t0 = time.perf_counter()
        reuse = root / "hrl" if name == "hrl-5" and (root / "hrl" / "coil.json").is_file() else None
        train_agent(name, ENV_ID, seed, budget, out, reuse_low_level=reuse)
        timings[name] = time.perf_counter() - t0
    probe = envs.make(ENV_ID)
    space = probe.action_space
    probe.close()
    records: list[dict[str, Any]] = []
    for name in agents_to_run:
        model_dir = root / MODEL_DIR_OF[name] if name in MODEL_DIR_OF else None
        agent = agents.make(name, ENV_ID, model_dir=model_dir, seed=seed, action_space=space)
        t0 = time.perf_counter()
        for r in evaluate(ENV_ID, agent, episodes, seed):
            records.append({"agent": name, "seed": seed, **r})
        print(f"seed {seed}: {name:<18} evaluated in {time.perf_counter() - t0:5.1f} s", flush=True)
    return records


def per_seed_rows(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """One summary row per (agent, seed), with the time ratio to the oracle on the same episodes."""
    by: dict[tuple[str, int], list[dict[str, Any]]] = {}
    for r in records:
        by.setdefault((r["agent"], r["seed"]), []).append(r)
    rows = []
    for (agent, seed), recs in sorted(by.items(), key=lambda kv: (kv[0][1], kv[0][0])):
        oracle = {r["episode"]: r for r in by.get(("oracle", seed), [])}
        n = len(recs)
        row: dict[str, Any] = {"agent": agent, "seed": seed, "episodes": n}
        for o in OUTCOMES:
            row[f"{o}s"] = sum(r["outcome"] == o for r in recs)
            row[f"{o}_rate"] = row[f"{o}s"] / n
        row["mean_steps"] = float(np.mean([r["steps"] for r in recs]))
        row["mean_time_s"] = float(np.mean([r["time_s"] for r in recs]))
        row["mean_return"] = float(np.mean([r["return"] for r in recs]))
        ok = [r for r in recs if r["outcome"] == "success"]
        row["mean_success_time_s"] = float(np.mean([r["time_s"] for r in ok])) if ok else math.nan
        if ok and oracle:
            row["time_ratio"] = row["mean_success_time_s"] / float(np.mean([oracle[r["episode"]]["time_s"] for r in ok]))
        else:
            row["time_ratio"] = math.nan
        for m in ("timid", "normal", "aggressive"):
            key = f"mode_share_{m}"
            vals = [r[key] for r in recs if key in r]
            row[key] = float(np.mean(vals)) if vals else math.nan
        rows.append(row)
    return rows


def summary_rows(rows: list[dict[str, Any]], order: Sequence[str]) -> list[dict[str, Any]]:
    """One row per agent: mean and 95 % CI over seeds, pooled counts, collision upper bound."""
    from scipy import stats

    out = []
    for agent in order:
        rs = [r for r in rows if r["agent"] == agent]
        if not rs:
            continue
        row: dict[str, Any] = {"agent": agent, "seeds": len(rs), "episodes": sum(r["episodes"] for r in rs)}
        for key in ("success_rate", "collision_rate", "timeout_rate", "mean_time_s", "mean_success_time_s", "time_ratio",
                    "mean_steps", "mean_return", "mode_share_timid", "mode_share_normal", "mode_share_aggressive"):
            row[key], row[f"{key}_ci95"] = t_interval([r[key] for r in rs])
        for o in OUTCOMES:
            row[f"{o}s"] = sum(r[f"{o}s"] for r in rs)
        row["min_seed_success_rate"] = min(r["success_rate"] for r in rs)
        row["max_seed_collision_rate"] = max(r["collision_rate"] for r in rs)
        k, n = row["collisions"], row["episodes"]
        row["collision_rate_upper95"] = float(stats.beta.ppf(0.95, k + 1, n - k)) if k < n else 1.0
        out.append(row)
    return out


def _pm(mean: float, half: float, pct: bool = True) -> str:
    if math.isnan(mean):
        return "–"
    if pct:
        return f"{100 * mean:.1f} ± {100 * half:.1f}" if not math.isnan(half) else f"{100 * mean:.1f}"
    return f"{mean:.2f} ± {half:.2f}" if not math.isnan(half) else f"{mean:.2f}"


def markdown(summary: list[dict[str, Any]]) -> str:
    """The summary as a Markdown table."""
    lines = [
        "| agent | success % | collision % | timeout % | episodes (succ/coll/timeout) | worst seed succ % / coll % | mean time s | time ratio to oracle | return | mode shares T/N/A |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in summary:
        shares = "–" if math.isnan(r["mode_share_timid"]) else "/".join(
            f"{r[f'mode_share_{m}']:.2f}" for m in ("timid", "normal", "aggressive"))
        lines.append(
            f"| {r['agent']} | {_pm(r['success_rate'], r['success_rate_ci95'])} | {_pm(r['collision_rate'], r['collision_rate_ci95'])} "
            f"| {_pm(r['timeout_rate'], r['timeout_rate_ci95'])} | {r['episodes']} ({r['successs']}/{r['collisions']}/{r['timeouts']}) "
            f"| {100 * r['min_seed_success_rate']:.0f} / {100 * r['max_seed_collision_rate']:.0f} "
            f"| {_pm(r['mean_time_s'], r['mean_time_s_ci95'], False)} | {_pm(r['time_ratio'], r['time_ratio_ci95'], False)} "
            f"| {_pm(r['mean_return'], r['mean_return_ci95'], False)} | {shares} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry: ``python -m nearaccident.experiments --help``."""
    from benchmarks.io import atomic_write_text, write_csv

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--budget", default="standard", choices=("smoke", "quick", "standard", "paper"))
    p.add_argument("--agents", nargs="+", default=list(SCRIPTED + LEARNED))
    p.add_argument("--models", default="/tmp/nearaccident-models", help="where trained model directories go")
    p.add_argument("--out", type=Path, default=Path("docs/results/nearaccident"))
    p.add_argument("--jobs", type=int, default=1, help="seeds run in parallel processes")
    args = p.parse_args(argv)
    t0 = time.perf_counter()
    jobs = [(s, args.episodes, args.budget, args.models, args.agents) for s in args.seeds]
    if args.jobs > 1:
        with ProcessPoolExecutor(args.jobs) as pool:
            results = list(pool.map(run_seed, *zip(*jobs, strict=True)))
    else:
        results = [run_seed(*j) for j in jobs]
    records = [r for rs in results for r in rs]
    rows = per_seed_rows(records)
    summary = summary_rows(rows, args.agents)
    args.out.mkdir(parents=True, exist_ok=True)
    write_csv(args.out / "episodes.csv", records)
    write_csv(args.out / "per_seed.csv", rows)
    write_csv(args.out / "summary.csv", summary)
    atomic_write_text(args.out / "summary.md", markdown(summary))
    print(markdown(summary))
    print(f"wrote {args.out} in {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
