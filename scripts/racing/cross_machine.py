"""Race a published racing model over one protocol seed's races on this machine, beside its committed rows.

The committed rows of docs/results/racing/per_race.csv were raced on one machine; on another
CPU a learned policy's per-race figures differ (docs/results/racing-reproducibility.md).
This races the same protocol races here and writes both sets, with this machine's CPU and
torch kernel level, to a JSON file:

    python scripts/racing/cross_machine.py sac 0 docs/results/racing/cross-machine/sac_s0_<cpu>.json
"""

from __future__ import annotations

import argparse
import csv
import json
import platform

import torch

from racing.protocol import EVAL_SEED_OFFSET, evaluate
from racing.reproducibility import PER_RACE, make_agent

MODELS = "docs/results/racing/models"


def cpu_name() -> str:
    """The CPU's model name from /proc/cpuinfo (or the platform's processor string)."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("agent")
    p.add_argument("seed", type=int)
    p.add_argument("out")
    p.add_argument("--races", type=int, default=20)
    args = p.parse_args()
    agent = make_agent(args.agent, "oval", f"{MODELS}/{args.agent}_s{args.seed}", seed=args.seed)
    rows = evaluate(agent, "oval", races=args.races, seed=EVAL_SEED_OFFSET + args.seed)
    with open(PER_RACE, newline="") as f:
        committed = [
            r for r in csv.DictReader(f) if (r["track"], r["agent"], r["seed"]) == ("oval", args.agent, str(args.seed))
        ]
    doc = {
        "command": f"python scripts/racing/cross_machine.py {args.agent} {args.seed} {args.out}",
        "here": {"cpu": cpu_name(), "torch_cpu_capability": torch.backends.cpu.get_cpu_capability()},
        "here_races": {k: [float(r[k]) for r in rows] for k in ("race_time_s", "steps", "dnf")},
        "committed_races": {k: [float(r[k]) for r in committed] for k in ("race_time_s", "steps", "dnf")},
    }
    with open(args.out, "w") as f:
        json.dump(doc, f, indent=1)
        f.write("\n")
    print(json.dumps(doc["here"]), "written", args.out)


if __name__ == "__main__":
    main()
