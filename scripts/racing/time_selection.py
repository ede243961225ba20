"""Time ``racing.training.select_checkpoint`` alone on a finished run, and check its pick.

The run's checkpoints and config are copied to a scratch directory, so the run itself
is not touched. Prints the selection time and whether the record equals the run's own
``selection.json`` (selection is deterministic). From the repo root, with nothing else
running:

    .venv/bin/python scripts/racing/time_selection.py runs/racing-selected/sac_s2
"""

from __future__ import annotations

import argparse
import json
import shutil
import tempfile
import time
from pathlib import Path

import yaml

from racing.training import select_checkpoint


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run", type=Path)
    a = p.parse_args()
    doc = yaml.safe_load((a.run / "config.yaml").read_text())
    with tempfile.TemporaryDirectory() as tmp:
        scratch = Path(tmp)
        shutil.copytree(a.run / "checkpoints", scratch / "checkpoints")
        for f in ("policy.safetensors", "policy.json"):
            shutil.copy2(a.run / f, scratch / f)
        t0 = time.perf_counter()
        record = select_checkpoint(doc["env_id"], int(doc["seed"]), scratch, doc["config"]["select"])
        seconds = time.perf_counter() - t0
    recorded = json.loads((a.run / "selection.json").read_text())
    print(
        json.dumps(
            {
                "run": str(a.run),
                "select_s": round(seconds, 1),
                "selected_timesteps": record["selected_timesteps"],
                "candidates": len(record["checkpoints"]),
                "same_as_recorded": record == recorded,
            }
        )
    )


if __name__ == "__main__":
    main()
