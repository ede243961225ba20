"""Quick racing variants: train with overrides, race the policy every ``--every`` transitions.

See README.md beside this file for the runs it made and what they showed.
"""

import argparse
import json
import time
from typing import Any

import numpy as np
import torch
from stable_baselines3.common.callbacks import BaseCallback

from racing import protocol
from racing import training as T

p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
p.add_argument("--agent", default="sac")
p.add_argument("--total", type=int, default=300000)
p.add_argument("--every", type=int, default=50000)
p.add_argument("--set", action="append", default=[], help="dotted.key=jsonvalue, e.g. hyperparams.steps_per_update=4")
p.add_argument("--seed", type=int, default=0)
a = p.parse_args()
cfg = T.load_config(a.agent, "standard")
cfg["total_timesteps"] = a.total
for item in a.set:
    key, value = item.split("=", 1)
    node = cfg
    *parents, leaf = key.split(".")
    for k in parents:
        node = node.setdefault(k, {})
    node[leaf] = json.loads(value)
torch.set_num_threads(1)
torch.manual_seed(a.seed)
run = T.build(cfg, "racing/Oval-v0", a.seed)
model, norm = run.model, run.norm


class Agent:
    """The model being trained, on normalised observations, deterministic."""

    def predict(self, obs: Any, deterministic: bool = True) -> Any:
        return model.predict(norm.normalize_obs(obs), deterministic=True)


t0 = time.perf_counter()
KEYS = ("laps", "cars_finished", "border_collisions", "car_collisions", "resets", "race_time_s", "return")


class Probe(BaseCallback):
    """Every ``--every`` transitions: 2 races of 2 laps, at most 1200 steps, means per car."""

    def __init__(self) -> None:
        super().__init__()
        self.next = a.every

    def _on_step(self) -> bool:
        if self.num_timesteps >= self.next:
            self.next += a.every
            rows = [protocol.run_race(Agent(), "oval", 1000 + k, laps=2, max_steps=1200) for k in range(2)]
            means = {k: round(float(np.mean([r[k] for r in rows])), 2) for k in KEYS}
            print(f"t={self.num_timesteps} wall={time.perf_counter() - t0:.0f}s", means, flush=True)
        return True


model.learn(a.total, callback=Probe())
print("done", time.perf_counter() - t0, flush=True)
