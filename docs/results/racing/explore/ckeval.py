"""Evaluate every checkpoint of the given run dirs as it appears: 10 races x 5 laps, oval."""
import json, sys, time
from pathlib import Path
import torch
torch.set_num_threads(1)
from benchmarks import agents
from racing import protocol

dirs = [Path(d) for d in sys.argv[1:]]
done = set()
out = Path("runs/sac600/ckeval.jsonl")
while True:
    for d in dirs:
        for ck in sorted((d / "checkpoints").glob("*")):
            if ck in done or int(ck.name) < 150000 or not (ck / "policy.safetensors").exists():
                continue
            time.sleep(2)
            agent = agents.make("sac", "racing/Oval-v0", model_dir=str(ck), seed=0)
            rows = protocol.evaluate(agent, "oval", races=10, laps=5, seed=0, max_steps=6000)
            s = protocol.summarize(rows)
            rec = {"run": d.name, "t": int(ck.name), **{k: s[k] for k in ("border_collisions_per_lap", "races_not_finished", "dnf", "race_time_s", "car_collisions", "resets")}}
            with out.open("a") as f:
                f.write(json.dumps(rec) + "\n")
            print(rec, flush=True)
            done.add(ck)
    time.sleep(30)
