"""Agents used by the runner tests (imported by tests and by test subprocesses).

- ``test-search``: a tiny learned agent. Its trainer tries a few constant throttles
  on training episodes, keeps the best, and writes ``training_curve.csv``; it
  reports ``mode_share_*`` episode metrics, like the hierarchical agents.
- ``test-fail``: raises in ``predict``.
- ``test-slow``: coasts, but when ``DRIVEBENCH_TEST_SLOW`` names a file it touches it
  on its first step and then sleeps every step (so a test can kill it mid-cell).
- ``test-follow``: ``needs`` ``test-search``: its trainer reads the same seed's
  ``test-search`` model (``inputs``) and drives at half its throttle.
- ``test-train-fail`` (its trainer raises) and ``test-follow-fail`` (needs it).
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import numpy as np

from benchmarks import agents
from benchmarks.evaluation import episode_seed
from benchmarks.io import atomic_write_json, write_csv

ENVS = "nearaccident/*"
THROTTLES = (0.0, 0.5, 1.0)


class Search:
    """Constant throttle chosen by search at training time."""

    def __init__(self, model_dir: Path):
        self.throttle = json.loads((Path(model_dir) / "params.json").read_text())["throttle"]
        self.steps = 0

    def reset(self):
        self.steps = 0

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        self.steps += 1
        return np.array([self.throttle], dtype=np.float32), state

    def episode_metrics(self):
        share = 1.0 if self.throttle > 0.5 else 0.0
        return {"mode_share_fast": share, "mode_share_slow": 1.0 - share}

    @staticmethod
    def train(env_id, seed, budget, out_dir, progress=None):
        import gymnasium as gym

        import nearaccident  # noqa: F401

        episodes = {"smoke": 2, "quick": 4}.get(budget, 8)
        env = gym.make(env_id)
        rows, best, timesteps = [], (-np.inf, 0.0), 0
        for k, throttle in enumerate(THROTTLES):
            returns = []
            for i in range(episodes):
                env.reset(seed=episode_seed(seed, i))
                done, total = False, 0.0
                while not done:
                    _, r, te, tr, _ = env.step(np.array([throttle], dtype=np.float32))
                    total += r
                    timesteps += 1
                    done = te or tr
                returns.append(total)
            best = max(best, (float(np.mean(returns)), throttle))
            rows.append({"timesteps": timesteps, "mean_return": best[0]})
            if progress is not None:
                progress(k + 1, len(THROTTLES), "search")
        env.close()
        write_csv(Path(out_dir) / "training_curve.csv", rows)
        atomic_write_json(Path(out_dir) / "params.json", {"throttle": best[1]})


class Fail:
    """Always raises."""

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        raise RuntimeError("test-fail always fails")


class Slow:
    """Coasts; sleeps each step when DRIVEBENCH_TEST_SLOW is set."""

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        marker = os.environ.get("DRIVEBENCH_TEST_SLOW")
        if marker:
            Path(marker).touch()
            time.sleep(0.05)
        return np.array([0.0], dtype=np.float32), state


class Follow(Search):
    """Half the throttle of the same seed's ``test-search`` model, read at training time."""

    @staticmethod
    def train(env_id, seed, budget, out_dir, inputs):
        source = Path(inputs["test-search"])
        throttle = json.loads((source / "params.json").read_text())["throttle"]
        atomic_write_json(Path(out_dir) / "params.json", {"throttle": throttle / 2, "from": str(source)})


def _train_fail(env_id, seed, budget, out_dir):
    raise RuntimeError("test-train-fail always fails to train")


agents.register("test-search", Search, envs=ENVS)
agents.register("test-follow", Follow, envs=ENVS, needs=("test-search",))
agents.register("test-train-fail", Search, envs=ENVS, train=_train_fail)
agents.register("test-follow-fail", Follow, envs=ENVS, needs=("test-train-fail",))
agents.register("test-fail", Fail, envs=ENVS)
agents.register("test-slow", Slow, envs=ENVS)
