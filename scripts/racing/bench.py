"""Throughput of the standard sac config, alone: ``python bench.py THREADS TOTAL``."""

import sys
import time

import torch

from racing import training as T

threads, total = int(sys.argv[1]), int(sys.argv[2])
cfg = T.load_config("sac", "standard")
cfg["total_timesteps"] = total
torch.set_num_threads(threads)
torch.manual_seed(0)
run = T.build(cfg, "racing/Oval-v0", 0)
t0 = time.perf_counter()
run.model.learn(total_timesteps=total)
dt = time.perf_counter() - t0
print(
    f"threads={threads} total={total} {dt:.1f} s  {total / dt:.0f} transitions/s; "
    f"after learning_starts {(total - cfg['hyperparams']['learning_starts']) / dt:.0f}",
    flush=True,
)
