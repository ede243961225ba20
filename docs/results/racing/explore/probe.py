import sys, numpy as np
from benchmarks import agents
from racing import protocol
for d in sys.argv[2:]:
    a = agents.make(sys.argv[1], "racing/Oval-v0", model_dir=d, seed=0)
    rows = [protocol.run_race(a, "oval", 1000 + k, laps=2, max_steps=1200) for k in range(2)]
    print(d.split("/")[-1], {k: round(float(np.mean([r[k] for r in rows])), 2) for k in ("laps", "cars_finished", "border_collisions", "car_collisions", "resets", "race_time_s", "return")}, flush=True)
