"""Evaluate every family scenario x scripted agent over 5 seeds x 200 episodes; write the tables.

    nice -n 10 .venv/bin/python scripts/family_table.py            # the published run
    .venv/bin/python scripts/family_table.py --episodes 20 --seeds 1 --out /tmp/family   # a quick look

Agents are built by the registry (:func:`benchmarks.agents.make`) and run by the one
evaluation loop (:func:`benchmarks.evaluation.evaluate`), run seeds 0..seeds-1.
Writes ``episodes.csv`` (one row per episode, appended cell by cell so a partial run
keeps its cells) and ``summary.csv``: per scenario, agent and lambda factor (0.5, 1, 2
x the scenario's ``collision_cost_s``), the outcome rates with Wilson 95 % intervals and
the mean time and score with Student-t 95 % intervals, over all episodes of the cell.
The score at another lambda is recomputed from each episode's time and collision.
"""

from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path

import numpy as np

import nearaccident.family as family
import nearaccident.family.agents  # noqa: F401  (the family's agents, found before the seed's of the same name)
from benchmarks import agents
from benchmarks.evaluation import evaluate
from benchmarks.stats import t_interval
from nearaccident.family.config import env_config

AGENTS = ("expert-timid", "expert-aggressive", "switch-rule", "oracle", "expert-switch")
FACTORS = (0.5, 1.0, 2.0)
EPISODE_COLUMNS = ("env_id", "agent", "seed", "episode", "episode_seed", "outcome", "steps", "time_s", "collision",
                   "score", "ado_behaviour", "mode_share_timid", "mode_share_aggressive")


def wilson(k: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """Wilson 95 % interval of a rate ``k / n``."""
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def summarize(rows: list[dict], lam: float) -> list[dict]:
    """Summary rows of one cell's episodes at each lambda factor."""
    n = len(rows)
    time = np.array([float(r["time_s"]) for r in rows])
    col = np.array([float(r["collision"]) for r in rows])
    out = []
    for factor in FACTORS:
        row = {"env_id": rows[0]["env_id"], "agent": rows[0]["agent"], "lambda_factor": factor,
               "collision_cost_s": factor * lam, "episodes": n, "seeds": len({r["seed"] for r in rows})}
        for outcome in ("success", "collision", "timeout"):
            k = sum(r["outcome"] == outcome for r in rows)
            lo, hi = wilson(k, n)
            row.update({f"{outcome}_rate": k / n, f"{outcome}_lo": lo, f"{outcome}_hi": hi})
        row["mean_time_s"], row["time_ci"] = t_interval(time)
        row["score"], row["score_ci"] = t_interval(-time - factor * lam * col)
        out.append(row)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--out", default="docs/results/family")
    parser.add_argument("--agents", nargs="*", default=list(AGENTS))
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    episodes_path = out / "episodes.csv"
    with episodes_path.open("w", newline="") as fh:
        csv.DictWriter(fh, EPISODE_COLUMNS).writeheader()
    summary = []
    for env_id in family.FAMILY_ENV_IDS:
        lam = float(env_config(env_id)["collision_cost_s"])
        for name in args.agents:
            rows = []
            for seed in range(args.seeds):
                agent = agents.make(name, env_id, seed=seed)
                for r in evaluate(env_id, agent, args.episodes, seed):
                    rows.append({"env_id": env_id, "agent": name, "seed": seed,
                                 **{k: r.get(k, "") for k in EPISODE_COLUMNS[3:]}})
            with episodes_path.open("a", newline="") as fh:
                csv.DictWriter(fh, EPISODE_COLUMNS).writerows(rows)
            cell = summarize(rows, lam)
            summary.extend(cell)
            c = cell[1]
            print(f"{env_id:32s} {name:18s} n={c['episodes']} collisions {c['collision_rate']:.3f} "
                  f"[{c['collision_lo']:.3f}, {c['collision_hi']:.3f}] time {c['mean_time_s']:.2f} +- {c['time_ci']:.2f} "
                  f"score {c['score']:.2f} +- {c['score_ci']:.2f}", flush=True)
            with (out / "summary.csv").open("w", newline="") as fh:
                writer = csv.DictWriter(fh, list(summary[0]))
                writer.writeheader()
                writer.writerows(summary)


if __name__ == "__main__":
    main()
