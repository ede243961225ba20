"""Status of scripts/retrain_imitation.sh: per run, finished or not, minutes and the discriminator's final diagnostics.

    .venv/bin/python scripts/imitation_status.py [runs/imitation-v2]

Reads each ``<agent>_s<seed>/timings.json`` (written when a run ends); for a run still
going, the last row of its ``training_curve.csv`` (written at every checkpoint).
"""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

KEYS = (
    "gail_expert_d",
    "gail_policy_d",
    "gail_heldout_accuracy",
    "gail_heldout_logit_gap",
    "gail_heldout_expert_reward",
    "gail_heldout_policy_reward",
    "gail_updates",
)


def main(root: str = "runs/imitation-v2") -> None:
    print(
        "| run | state | timesteps | learn min | total min | selected | "
        + " | ".join(k.removeprefix("gail_") for k in KEYS)
        + " |"
    )
    print("|---" * (6 + len(KEYS)) + "|")
    for d in sorted(p for p in Path(root).glob("*_s*") if p.is_dir()):
        t = json.loads((d / "timings.json").read_text()) if (d / "timings.json").is_file() else None
        rows = list(csv.DictReader((d / "training_curve.csv").open())) if (d / "training_curve.csv").is_file() else []
        last = t if t is not None else (rows[-1] if rows else {})

        def fmt(v: object) -> str:
            try:
                return f"{float(v):.3f}" if v not in (None, "") else "-"
            except (TypeError, ValueError):
                return str(v)

        state = "finished" if t is not None else "running/unfinished"
        ts = t["timesteps"] if t else (rows[-1]["timesteps"] if rows else "-")
        mins = (
            (f"{t['learn_s'] / 60:.1f}", f"{t['total_s'] / 60:.1f}", str(t.get("selected_timesteps", "-")))
            if t
            else ("-", "-", "-")
        )
        print(
            f"| {d.name} | {state} | {ts} | "
            + " | ".join(mins)
            + " | "
            + " | ".join(fmt(last.get(k)) for k in KEYS)
            + " |"
        )


if __name__ == "__main__":
    main(*sys.argv[1:])
