"""Choose each family scenario's collision cost lambda (``collision_cost_s``), once, from a pilot run.

lambda is the break-even cost at which the two single modes score alike:
``lambda* = (time_timid - time_aggressive) / (collisions_aggressive - collisions_timid)``,
rounded to whole seconds. At it neither mode is the best single mode; at lambda/2
aggressive wins and at 2 lambda timid does. The pilot uses its own run seed (99), not
the evaluation's seeds 0-4, and only the scripted modes (no learned agent exists).

    nice -n 10 .venv/bin/python scripts/family_lambda.py --episodes 300
"""

from __future__ import annotations

import argparse

import numpy as np

import nearaccident.family as family
from benchmarks.evaluation import evaluate
from nearaccident.family.experts import ModeExpert

PILOT_SEED = 99


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=300)
    parser.add_argument("--env", nargs="*", default=list(family.FAMILY_ENV_IDS), help="scenarios (default: all)")
    args = parser.parse_args()
    for env_id in args.env:
        stats = {}
        for mode in ("timid", "aggressive"):
            records = evaluate(env_id, ModeExpert(mode, env_id), args.episodes, PILOT_SEED)
            stats[mode] = (np.mean([r["time_s"] for r in records]), np.mean([r["collision"] for r in records]))
        (tt, ct), (ta, ca) = stats["timid"], stats["aggressive"]
        star = (tt - ta) / max(ca - ct, 1e-9)
        print(
            f"{env_id}: timid {tt:.2f} s / {ct:.3f} collisions, aggressive {ta:.2f} s / {ca:.3f}; "
            f"break-even lambda {star:.2f} s -> collision_cost_s {round(star)}"
        )


if __name__ == "__main__":
    main()
