"""Registers the family's scripted and learned agents with :mod:`benchmarks.agents`, per family env ID.

Names are shared with the seed scenario's agents (``expert-timid``, ``oracle``, ...),
which are registered for ``nearaccident/Intersection-v0`` only; the family's are
registered for each family env ID exactly, so every env ID has one spec per name
(:mod:`nearaccident.agents` imports this module; docs/nearaccident-family.md).
"""

from __future__ import annotations

from functools import partial

from benchmarks.agents import register
from nearaccident import training
from nearaccident.family import FAMILY_ENV_IDS
from nearaccident.family.experts import ModeExpert, RandomSwitch, SwitchRule
from nearaccident.family.oracle import FamilyOracle


def expert(mode: str, env_id: str) -> ModeExpert:
    """The family expert held in ``mode`` for ``env_id``."""
    return ModeExpert(mode, env_id)


def random_switch(env_id: str, seed: int = 0) -> RandomSwitch:
    """H-ReIL's Random baseline on ``env_id``."""
    return RandomSwitch(env_id, seed=seed)


def switch_rule(env_id: str) -> SwitchRule:
    """The hand-written switching rule on ``env_id``."""
    return SwitchRule(env_id)


def oracle(env_id: str) -> FamilyOracle:
    """The hidden-state oracle on ``env_id``."""
    return FamilyOracle(env_id)


AGENTS = {
    "expert-timid": (
        partial(expert, "timid"),
        "family timid mode: every hidden hazard is real (docs/nearaccident-family.md)",
    ),
    "expert-aggressive": (partial(expert, "aggressive"), "family aggressive mode: no hidden hazard is real"),
    "expert-switch": (random_switch, "H-ReIL Random: a uniformly random family mode every 0.5 s"),
    "switch-rule": (switch_rule, "aggressive, timid while an unresolved hazard is near (observation only)"),
    "oracle": (oracle, "minimum-time collision-free planner given the hidden state (upper bound)"),
}
"""Agent name -> (factory taking env_id, description)."""

LEARNED = {
    "coil-timid": (training.coil_factory("timid"), "family CoIL net (stacked frames) held in timid mode"),
    "coil-aggressive": (
        training.coil_factory("aggressive"),
        "family CoIL net (stacked frames) held in aggressive mode",
    ),
    "bc": (training.make_bc, "H-ReIL IL: one net cloned on the mixed-mode family data, no mode input"),
    "hrl": (training.make_hrl, "H-ReIL: PPO picks the mode every 0.5 s, the frozen family CoIL net drives"),
    "hrl-1": (training.make_hrl, "hrl with the seed report's interval: a mode every step (0.1 s)"),
    "ppo": (training.make_ppo, "flat PPO on the throttle, the hierarchy's whole budget"),
}
"""The family's learned agents (:data:`nearaccident.training.RECIPES`): name -> (factory taking model_dir, description)."""
TRAINERS = {name: training.trainer(name) for name in LEARNED}

for _env_id in FAMILY_ENV_IDS:
    for _name, (_factory, _description) in AGENTS.items():
        register(_name, _factory, envs=_env_id, description=_description)
    for _name, (_factory, _description) in LEARNED.items():
        register(_name, _factory, envs=_env_id, train=TRAINERS[_name], description=_description)
