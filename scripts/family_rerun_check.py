"""Re-run the first episodes of the committed family table and compare them, field by field, with its CSV.

    nice -n 10 .venv/bin/python scripts/family_rerun_check.py --episodes 10 --seeds 0 1 2 3 4 \\
        --envs nearaccident/HiddenIntent-v0 nearaccident/CrossTraffic-v0

For each scenario x agent x run seed it evaluates the first ``--episodes`` episodes as
``scripts/family_table.py`` does (the registry's agent, :func:`benchmarks.evaluation.evaluate`)
and compares outcome, steps, time, score, the ado's behaviour and the mode shares with
the rows of ``docs/results/family/episodes.csv``: the check that a code change left a
scenario's published rollouts alone. Prints every difference and a count; exit status 1
if any episode differs.
"""

from __future__ import annotations

import argparse
import csv
import sys

import nearaccident.family as family
import nearaccident.family.agents  # noqa: F401  (the family's agents, found before the seed's of the same name)
from benchmarks import agents
from benchmarks.evaluation import evaluate

AGENTS = ("expert-timid", "expert-aggressive", "switch-rule", "oracle", "expert-switch")


def same(row: dict, record: dict) -> bool:
    """Whether a CSV row and a fresh record are the same episode."""
    share = row["mode_share_timid"]
    return (
        row["outcome"] == record["outcome"]
        and int(row["steps"]) == record["steps"]
        and float(row["time_s"]) == record["time_s"]
        and float(row["score"]) == record["score"]
        and row["ado_behaviour"] == record["ado_behaviour"]
        and (share == "" or float(share) == record["mode_share_timid"])
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--csv", default="docs/results/family/episodes.csv")
    parser.add_argument("--episodes", type=int, default=10)
    parser.add_argument("--seeds", type=int, nargs="*", default=[0])
    parser.add_argument("--envs", nargs="*", default=list(family.FAMILY_ENV_IDS))
    parser.add_argument("--agents", nargs="*", default=list(AGENTS))
    args = parser.parse_args()
    with open(args.csv) as fh:
        rows = {(r["env_id"], r["agent"], int(r["seed"]), int(r["episode"])): r for r in csv.DictReader(fh)}
    compared = differ = 0
    for env_id in args.envs:
        for name in args.agents:
            for seed in args.seeds:
                for record in evaluate(env_id, agents.make(name, env_id, seed=seed), args.episodes, seed):
                    row = rows[(env_id, name, seed, record["episode"])]
                    compared += 1
                    if not same(row, record):
                        differ += 1
                        print(f"DIFFERS {env_id} {name} seed {seed} episode {record['episode']}: {row} vs {record}")
    print(f"{compared} episodes compared with {args.csv}, {differ} differ")
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
