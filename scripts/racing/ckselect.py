"""Checkpoint selection on held-out races, then the paper's protocol on the chosen model.

``python ckselect.py RUN_DIR SEED [--agent sac] [--from 150000] [--races 10] [--out FILE.jsonl]`` (from the repo root).

RUN_DIR is a run with ``checkpoints/``: ``long.py SEED 300000 RUN_DIR 25000`` for ``sac``,
``python -m racing.training ppo --budget standard --seed SEED --out RUN_DIR`` for ``ppo``.
:func:`racing.training.select_checkpoint` races every checkpoint from ``--from`` on with
the held-out seed ``20000 + SEED`` (10 races of 5 laps, at most 6,000 steps), copies the
best over ``RUN_DIR/policy.*`` and writes ``RUN_DIR/selection.json``; the chosen model
then races the full protocol on the oval (20 races, seed ``10000 + SEED``, at most
10,000 steps, as Table I). One JSON line with both, and their wall times, is appended to
``--out``.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import torch

from benchmarks import agents
from racing import protocol, training

ENV = "racing/Oval-v0"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run_dir", type=Path)
    p.add_argument("seed", type=int, help="the run's training seed")
    p.add_argument("--agent", default="sac")
    p.add_argument("--from", dest="start", type=int, default=150_000)
    p.add_argument("--races", type=int, default=10)
    p.add_argument("--out", type=Path, default=Path("runs/sacsel/ckselect.jsonl"))
    a = p.parse_args()
    torch.set_num_threads(1)
    t0 = time.perf_counter()
    sel = training.select_checkpoint(
        ENV, a.seed, a.run_dir, {"from_timesteps": a.start, "races": a.races, "laps": 5, "max_steps": 6_000}
    )
    select_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    policy = agents.make(a.agent, ENV, model_dir=str(a.run_dir), seed=a.seed)
    s = protocol.summarize(
        protocol.evaluate(
            policy, "oval", races=protocol.RACES, laps=protocol.LAPS, seed=10_000 + a.seed, max_steps=10_000
        )
    )
    keys = (
        "border_collisions_per_lap",
        "races_not_finished",
        "dnf",
        "race_time_s",
        "race_time_s_ci95",
        "car_collisions",
        "laps",
    )
    rec = {
        "run": str(a.run_dir),
        "agent": a.agent,
        "seed": a.seed,
        "select_s": round(select_s, 1),
        "selection": sel,
        "protocol": {k: s[k] for k in keys},
        "protocol_s": round(time.perf_counter() - t0, 1),
    }
    a.out.parent.mkdir(parents=True, exist_ok=True)
    with a.out.open("a") as f:
        f.write(json.dumps(rec) + "\n")
    print(json.dumps(rec, indent=1), flush=True)


if __name__ == "__main__":
    main()
