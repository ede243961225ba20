"""Race every checkpoint of the given run dirs as it appears: 10 races x 5 laps, oval.

``python ckeval.py RUN_DIR...`` (from the repo root); appends to runs/sac600/ckeval.jsonl
and watches until stopped.
"""

import json
import sys
import time
from pathlib import Path

import torch

from benchmarks import agents
from racing import protocol

torch.set_num_threads(1)
dirs = [Path(d) for d in sys.argv[1:]]
done: set[Path] = set()
out = Path("runs/sac600/ckeval.jsonl")
keys = ("border_collisions_per_lap", "races_not_finished", "dnf", "race_time_s", "car_collisions", "resets")
while True:
    for d in dirs:
        for ck in sorted((d / "checkpoints").glob("*")):
            if ck in done or int(ck.name) < 150000 or not (ck / "policy.safetensors").exists():
                continue
            time.sleep(2)  # let the checkpoint's files finish writing
            agent = agents.make("sac", "racing/Oval-v0", model_dir=str(ck), seed=0)
            s = protocol.summarize(protocol.evaluate(agent, "oval", races=10, laps=5, seed=0, max_steps=6000))
            rec = {"run": d.name, "t": int(ck.name), **{k: s[k] for k in keys}}
            with out.open("a") as f:
                f.write(json.dumps(rec) + "\n")
            print(rec, flush=True)
            done.add(ck)
    time.sleep(30)
