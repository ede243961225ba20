"""Registers the near-accident agents with :mod:`benchmarks.agents`.

Registration lines only: the agents live in :mod:`nearaccident.experts`,
:mod:`nearaccident.oracle`, :mod:`nearaccident.coil`, :mod:`nearaccident.hierarchy`,
and their recipes in :mod:`nearaccident.training`. See docs/nearaccident-agents.md.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from benchmarks.agents import register
from nearaccident import training
from nearaccident.experts import ExpertSwitch, TTCExpert
from nearaccident.oracle import Oracle

ENVS = "nearaccident/*"


class ConstantThrottle:
    """Holds one throttle value for the whole episode."""

    def __init__(self, throttle: float) -> None:
        self.action = np.array([throttle], dtype=np.float32)

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Return the constant throttle."""
        return self.action.copy(), state


def coast() -> ConstantThrottle:
    """Throttle 0: keep the starting 10 m/s."""
    return ConstantThrottle(0.0)


def full_throttle() -> ConstantThrottle:
    """Throttle 1 at every step: 5 m/s^2 up to the 20 m/s clamp."""
    return ConstantThrottle(1.0)


register("coast", coast, envs=ENVS)
register("full-throttle", full_throttle, envs=ENVS)

# Scripted: the TTC experts (margins 4 / 2 / 0.5 s), H-ReIL's Random baseline, the oracle.
for _mode in ("timid", "normal", "aggressive"):
    register(f"expert-{_mode}", lambda m=_mode: TTCExpert(m), envs=ENVS,
             description=f"TTC expert held in {_mode} mode (sound law; docs/nearaccident-agents.md)")
register("expert-switch", ExpertSwitch, envs=ENVS, description="TTC experts, a uniformly random mode every step (H-ReIL Random)")
register("oracle", Oracle, envs=ENVS, description="Minimum-time collision-free planner over the exact env model (upper bound)")

# Learned.
register("bc", training.make_bc, envs=ENVS, train=training.trainer("bc"))
for _mode in ("timid", "normal", "aggressive"):
    register(f"coil-{_mode}", training.coil_factory(_mode), envs=ENVS, train=training.trainer(f"coil-{_mode}"))
register("hrl", training.make_hrl, envs=ENVS, train=training.trainer("hrl"),
         description="Seed system: PPO picks a mode every step (0.1 s), frozen CoIL drives")
register("hrl-5", training.make_hrl, envs=ENVS, train=training.trainer("hrl-5"),
         description="hrl with H-ReIL's decision interval: a mode every 5 steps (0.5 s)")
register("hrl-scratch", training.make_hrl, envs=ENVS, train=training.trainer("hrl-scratch"),
         description="hrl whose low level is learned by RL without demonstrations, same total budget")
register("ppo", training.make_ppo, envs=ENVS, train=training.trainer("ppo"))
