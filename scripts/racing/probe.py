"""Probe racing models: ``python probe.py AGENT MODEL_DIR ...``.

Each model drives 5 cars for 2 races of 2 laps on the oval (at most 1,200 steps,
60 s); prints the means per car.
"""

import sys

import numpy as np

from benchmarks import agents
from racing import protocol

KEYS = ("laps", "cars_finished", "border_collisions", "car_collisions", "resets", "race_time_s", "return")
for model in sys.argv[2:]:
    agent = agents.make(sys.argv[1], "racing/Oval-v0", model_dir=model, seed=0)
    rows = [protocol.run_race(agent, "oval", 1000 + k, laps=2, max_steps=1200) for k in range(2)]
    print(model.split("/")[-1], {k: round(float(np.mean([r[k] for r in rows])), 2) for k in KEYS}, flush=True)
