"""Is the generalisation table's 20-track held-out sample representative? Race more held-out tracks.

``python scripts/racing/heldout_sample.py [--agent sac] [--seeds 0 1 2] [--tracks 20 80]`` (from the repo
root) races each published procedural model (``docs/results/racing/models-general/<agent>_s<seed>``) with
the generalisation table's settings (the protocol: 5 cars of the model, 5 laps, protocol seed
10000 + seed, 12,000-step limit) on held-out track seeds ``[first, last)`` (default 20-79, beyond the
table's 0-19), and prints per seed the share of races every car finished and the DNF cars per race,
beside the same figures on the table's tracks 0-19 read from ``per_seed.csv``.
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def main() -> None:
    """Race and print."""
    import torch

    from racing.generalisation import race_tracks
    from racing.trackgen import check_heldout, generate_track

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--agent", default="sac")
    p.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    p.add_argument("--tracks", nargs=2, type=int, default=[20, 80], metavar=("FIRST", "LAST"))
    a = p.parse_args()
    torch.set_num_threads(1)
    table = {
        int(r["seed"]): r
        for r in csv.DictReader((ROOT / "docs/results/racing/generalisation/per_seed.csv").open())
        if r["trained_on"] == "procedural-v1" and r["agent"] == a.agent and r["raced_on"] == "heldout"
    }
    tracks = [generate_track(check_heldout(s)) for s in range(*a.tracks)]
    print(f"{a.agent}, held-out tracks {a.tracks[0]}-{a.tracks[1] - 1} ({len(tracks)} races) against tracks 0-19")
    models = str(ROOT / "docs/results/racing/models-general")
    for seed in a.seeds:
        rows = race_tracks("procedural-v1", a.agent, seed, tracks, models)
        every = sum(r["dnf"] == 0 for r in rows) / len(rows)
        dnf = sum(r["dnf"] for r in rows) / len(rows)
        t = table.get(seed, {})
        print(
            f"  seed {seed}: every car finished {every:.2f} of races, {dnf:.2f} DNF cars per race; "
            f"tracks 0-19: {float(t.get('all_finished', 'nan')):.2f}, {float(t.get('dnf', 'nan')):.2f}"
        )


if __name__ == "__main__":
    main()
