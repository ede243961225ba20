"""The published oval-trained models on held-out generated tracks: ``python scripts/racing/trackgen_oval_models.py sac_s0 ppo_s0``.

The baseline of generalisation: each named model of docs/results/racing/models
(trained on racing/Oval-v0, observation v0) races one 5-lap protocol race (5 cars,
0.5 m start jitter, race seed = track seed) on each of generated tracks 0-4
(held-out seeds), then one on the oval. Prints one line per race; the committed
output is docs/results/racing/tracks/oval_models.txt.
"""

import sys
import time
from pathlib import Path

from racing.protocol import run_race
from racing.reproducibility import make_agent
from racing.trackgen import generate_track

M = Path(__file__).resolve().parents[2] / "docs" / "results" / "racing" / "models"
COLUMNS = ("cars_finished", "laps", "resets", "border_collisions", "race_time_s")

for name in sys.argv[1:]:
    algo = name.split("_s")[0]
    agent = make_agent(algo, "oval", M / name, seed=0)
    for seed in range(5):
        t0 = time.time()
        row = run_race(agent, generate_track(seed), seed=seed, laps=5)
        print(name, seed, {k: row[k] for k in COLUMNS}, round(time.time() - t0), flush=True)
    row = run_race(agent, "oval", seed=0, laps=5)
    print(name, "oval", {k: row[k] for k in COLUMNS}, flush=True)
