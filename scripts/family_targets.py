"""Check issue 16's targets against docs/results/family/summary.csv (written by family_table.py).

    .venv/bin/python scripts/family_targets.py [--summary docs/results/family/summary.csv]

Per scenario, at its lambda: timid <= 1 % collisions; aggressive >= 15 % collisions and
mean time <= 0.8 x timid's; switch-rule's score CI above both modes' score CIs (no
overlap); oracle 0 collisions, the best score, and the lowest mean time among the
agents without collisions; and lambda itself: the two modes' score CIs overlap at it. Exit status 1 if any target is missed.
"""

from __future__ import annotations

import argparse
import csv
import sys
from collections import defaultdict


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--summary", default="docs/results/family/summary.csv")
    args = parser.parse_args()
    cells: dict[str, dict[str, dict]] = defaultdict(dict)
    modes: dict[tuple[str, float], dict[str, tuple[float, float]]] = defaultdict(dict)
    with open(args.summary) as fh:
        for row in csv.DictReader(fh):
            factor = float(row["lambda_factor"])
            if row["agent"] in ("expert-timid", "expert-aggressive"):
                score, ci = float(row["score"]), float(row["score_ci"])
                modes[(row["env_id"], factor)][row["agent"]] = (score - ci, score + ci)
            if factor == 1.0:
                cells[row["env_id"]][row["agent"]] = {
                    k: (float(v) if k not in ("env_id", "agent") else v) for k, v in row.items()
                }
    ok_all = True
    for env_id, a in cells.items():
        t, g, r, o = (a.get(k) for k in ("expert-timid", "expert-aggressive", "switch-rule", "oracle"))
        if None in (t, g, r, o):
            print(f"{env_id}: missing agents ({sorted(a)})")
            ok_all = False
            continue
        lo = {k: v["score"] - v["score_ci"] for k, v in a.items()}
        hi = {k: v["score"] + v["score_ci"] for k, v in a.items()}
        safe = [v for v in a.values() if v["collision_rate"] == 0.0]
        checks = {
            f"timid collisions {t['collision_rate']:.3f} <= 0.01": t["collision_rate"] <= 0.01,
            f"aggressive collisions {g['collision_rate']:.3f} >= 0.15": g["collision_rate"] >= 0.15,
            f"aggressive time {g['mean_time_s']:.2f} <= 0.8 x timid {t['mean_time_s']:.2f}": g["mean_time_s"]
            <= 0.8 * t["mean_time_s"],
            f"switch-rule score CI low {lo['switch-rule']:.2f} > timid high {hi['expert-timid']:.2f} "
            f"and aggressive high {hi['expert-aggressive']:.2f}": lo["switch-rule"]
            > max(hi["expert-timid"], hi["expert-aggressive"]),
            f"oracle collisions {o['collision_rate']:.3f} == 0": o["collision_rate"] == 0.0,
            f"oracle score {o['score']:.2f} is the best": o["score"] >= max(v["score"] for v in a.values()),
            f"oracle time {o['mean_time_s']:.2f} lowest of the collision-free": o["mean_time_s"]
            <= min(v["mean_time_s"] for v in safe),
        }
        (t_lo, t_hi), (g_lo, g_hi) = (modes[(env_id, 1.0)][k] for k in ("expert-timid", "expert-aggressive"))
        overlap = t_lo <= g_hi and g_lo <= t_hi
        checks[
            f"neither mode best at lambda: timid [{t_lo:.2f}, {t_hi:.2f}] and aggressive [{g_lo:.2f}, {g_hi:.2f}] "
            + ("overlap" if overlap else "do not overlap")
        ] = overlap
        for text, ok in checks.items():
            print(f"{env_id:30s} {'met   ' if ok else 'MISSED'} {text}")
            ok_all &= ok
    return 0 if ok_all else 1


if __name__ == "__main__":
    sys.exit(main())
