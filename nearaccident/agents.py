"""Registers the near-accident agents with :mod:`benchmarks.agents`.

Registration lines only (the family's scripted and learned agents, per family env ID, in
:mod:`nearaccident.family.agents`): the agents live in :mod:`nearaccident.experts`,
:mod:`nearaccident.oracle`, :mod:`nearaccident.coil`, :mod:`nearaccident.hierarchy`,
and their recipes in :mod:`nearaccident.training`. See docs/nearaccident-agents.md.

The scripted agents plan with the config of the env they act in: built for an env ID,
they start from the config that ID is registered with
(:func:`nearaccident.env.scenario_config`), and the env itself hands them its actual
config (``env_kwargs`` included) through ``bind_agent`` when
:func:`benchmarks.evaluation.evaluate` starts.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from benchmarks.agents import register
from nearaccident import training
from nearaccident.env import scenario_config
from nearaccident.experts import ExpertSwitch, TTCExpert
from nearaccident.oracle import Oracle

ENVS = "nearaccident/Intersection-v0"
"""The seed scenario's agents read its 4-value observation; the family registers its own
(:mod:`nearaccident.family.agents`, imported at the end of this module)."""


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
    """Throttle 0: keep the starting speed (10 m/s in the seed scenario)."""
    return ConstantThrottle(0.0)


def full_throttle() -> ConstantThrottle:
    """Throttle 1 at every step: ``throttle_accel`` up to the speed clamp (5 m/s^2, 20 m/s in the seed scenario)."""
    return ConstantThrottle(1.0)


def expert_factory(mode: str) -> Any:
    """Factory of ``expert-<mode>``: the TTC expert for ``env_id``'s config."""

    def make(env_id: str) -> TTCExpert:
        return TTCExpert(mode, config=scenario_config(env_id))

    make.__doc__ = f"TTC expert held in {mode} mode, planning with the env's config."
    return make


SWITCH_INTERVAL_S = 0.5
"""H-ReIL's mode interval [s]: ``hrl`` and ``expert-switch`` pick a mode this often on every near-accident env."""


def mode_interval_steps(env_id: str) -> int:
    """Env steps per :data:`SWITCH_INTERVAL_S` at ``env_id``'s policy frequency (5 in the seed scenario)."""
    return max(1, round(SWITCH_INTERVAL_S * scenario_config(env_id)["policy_frequency"]))


def expert_switch(env_id: str, seed: int = 0) -> ExpertSwitch:
    """``expert-switch`` for ``env_id``'s config: a random mode every 0.5 s."""
    return ExpertSwitch(seed=seed, interval=mode_interval_steps(env_id), config=scenario_config(env_id))


def expert_switch_1(env_id: str, seed: int = 0) -> ExpertSwitch:
    """``expert-switch-1`` for ``env_id``'s config: a random mode every step (the seed report's Random)."""
    return ExpertSwitch(seed=seed, interval=1, config=scenario_config(env_id))


def oracle(env_id: str) -> Oracle:
    """``oracle`` over ``env_id``'s model."""
    return Oracle(scenario_config(env_id))


register("coast", coast, envs=ENVS)
register("full-throttle", full_throttle, envs=ENVS)

# Scripted: the TTC experts (margins 4 / 2 / 0.5 s), H-ReIL's Random baseline (every 0.5 s, and
# every step), the oracle.
for _mode in ("timid", "normal", "aggressive"):
    register(
        f"expert-{_mode}",
        expert_factory(_mode),
        envs=ENVS,
        description=f"TTC expert held in {_mode} mode (sound law; docs/nearaccident-agents.md)",
    )
register(
    "expert-switch",
    expert_switch,
    envs=ENVS,
    description="TTC experts, a uniformly random mode every 0.5 s (H-ReIL Random)",
)
register(
    "expert-switch-1",
    expert_switch_1,
    envs=ENVS,
    description="expert-switch with a random mode every step (0.1 s, the seed report's interval)",
)
register(
    "oracle",
    oracle,
    envs=ENVS,
    description="Minimum-time collision-free planner over the exact env model (upper bound)",
)

# Learned.
register("bc", training.make_bc, envs=ENVS, train=training.trainer("bc"))
for _mode in ("timid", "normal", "aggressive"):
    register(f"coil-{_mode}", training.coil_factory(_mode), envs=ENVS, train=training.trainer(f"coil-{_mode}"))
register(
    "hrl",
    training.make_hrl,
    envs=ENVS,
    train=training.trainer("hrl"),
    description="H-ReIL: PPO picks a mode every 0.5 s (5 steps), frozen CoIL drives",
)
register(
    "hrl-1",
    training.make_hrl,
    envs=ENVS,
    train=training.trainer("hrl-1"),
    description="hrl with a mode every step (0.1 s): the seed report's system",
)
register(
    "hrl-scratch",
    training.make_hrl,
    envs=ENVS,
    train=training.trainer("hrl-scratch"),
    description="hrl-1 whose low level is learned by RL without demonstrations, same total budget",
)
register("ppo", training.make_ppo, envs=ENVS, train=training.trainer("ppo"))

import nearaccident.family.agents  # noqa: E402, F401  (the family's agents, per family env ID)
