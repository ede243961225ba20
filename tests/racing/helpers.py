"""Shared helpers of the racing tests: hand-placing cars in a race."""

from __future__ import annotations

import math

import numpy as np

import racing


def single_car(**kwargs):
    """A one-car race on the oval, reset with seed 0."""
    env = racing.parallel_env(num_agents=kwargs.pop("num_agents", 1), **kwargs)
    env.reset(seed=0)
    return env


def launch(env, i: int, s: float, lateral: float = 0.0, speed: float = 15.0, turn: float = 0.0) -> None:
    """Put car ``i`` at arc length ``s``, heading along the track (+ ``turn``), at ``speed``."""
    x, y, h = env.track.pose_at(s, lateral)
    h += turn
    env.world.place(i, np.array([x, y, h]))
    env.world.bodies[i].velocity = (speed * math.cos(h), speed * math.sin(h))


def coast(env, steps: int, action=(0.0, 0.0)):
    """Step every live car with ``action`` for ``steps`` steps; returns the summed reward terms of car_0."""
    total: dict[str, float] = {}
    info = {}
    for _ in range(steps):
        if not env.agents:
            break
        _, _, _, _, infos = env.step({a: np.array(action, dtype=np.float32) for a in env.agents})
        info = infos.get("car_0", info)
        for k, v in info.get("rewards", {}).items():
            total[k] = total.get(k, 0.0) + v
    return total, info
