"""Re-evaluate committed scripted cells of the family and compare every metric with ``runs.csv``.

    nice -n 10 .venv/bin/python -m nearaccident.family.rerun_check --envs nearaccident/HiddenIntent-v0 \\
        --agents expert-timid oracle --seeds 0 1 [--results docs/results/standard]

For each scenario x agent x seed with a successful row in the results directory's
``runs.csv``, it plays the cell's evaluation as the runner does (the registry's agent,
:func:`benchmarks.evaluation.evaluate` on the row's ``episodes`` and ``eval_seed``),
computes the run's metrics with the suite's metric spec and compares each with the
row, exactly as floats (NaN equal to NaN): the check that a code change left the
scenario's committed rollouts alone. Only untrained (scripted) agents can be checked:
a learned cell's model is not kept. Prints every difference and a count; exit status 1
if any cell differs or none was found.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Mapping
from pathlib import Path

from nearaccident.family.analysis import SCRIPTED

RESULTS = "docs/results/standard"


def rerun(row: Mapping[str, str]) -> dict[str, float]:
    """The metrics of the cell of ``row`` (a ``runs.csv`` row of an untrained agent), evaluated again."""
    import nearaccident.agents  # noqa: F401  (the suite's agents)
    from benchmarks import agents
    from benchmarks.evaluation import evaluate
    from benchmarks.metrics import run_metrics
    from benchmarks.plugins import metrics_for

    env_id, seed = row["env"], int(row["seed"])
    spec = agents.get(row["agent"], env_id)
    if spec.trainable:
        raise ValueError(f"{row['agent']} on {env_id} is trained; only scripted cells can be re-run (no model is kept)")
    agent = agents.make(row["agent"], env_id, seed=seed)
    records = evaluate(env_id, agent, int(row["episodes"]), int(row["eval_seed"]))
    return run_metrics(records, metrics_for(env_id))


def differences(row: Mapping[str, str], metrics: Mapping[str, float]) -> list[str]:
    """``metric: committed != fresh`` for every metric of ``metrics`` whose value differs from the row's."""
    out = []
    for name, fresh in metrics.items():
        committed = float(row[name]) if row.get(name, "") != "" else math.nan
        if not (committed == fresh or (math.isnan(committed) and math.isnan(fresh))):
            out.append(f"{name}: {row.get(name)} != {fresh!r}")
    return out


def main(argv: list[str] | None = None) -> int:
    """Re-run the selected cells; 0 if every one equals its committed row."""
    import nearaccident.family as family
    from benchmarks.io import read_csv

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--results", type=Path, default=Path(RESULTS), help="directory holding runs.csv")
    parser.add_argument("--envs", nargs="*", default=list(family.FAMILY_ENV_IDS))
    parser.add_argument("--agents", nargs="*", default=list(SCRIPTED))
    parser.add_argument("--seeds", type=int, nargs="*", default=[0])
    args = parser.parse_args(argv)
    rows = [
        r
        for r in read_csv(args.results / "runs.csv")
        if r["status"] == "ok" and r["env"] in args.envs and r["agent"] in args.agents and int(r["seed"]) in args.seeds
    ]
    differ = 0
    for row in rows:
        found = differences(row, rerun(row))
        differ += bool(found)
        for line in found:
            print(f"DIFFERS {row['env']} {row['agent']} seed {row['seed']}: {line}", flush=True)
    print(f"{len(rows)} cells of {args.results / 'runs.csv'} re-run, {differ} differ")
    return 1 if differ or not rows else 0


if __name__ == "__main__":
    sys.exit(main())
