"""How much a family scenario's occluders hide its ado, and what that costs each scripted agent.

    nice -n 10 .venv/bin/python scripts/family_occlusion.py --env nearaccident/UnprotectedTurn-v0

For each agent (built by the registry, run by :func:`benchmarks.evaluation.evaluate`, run
seed ``--seed``) it counts, over the episodes' policy steps with an ado present: the share
in which the ego cannot see it (``env.ado_visible()``: behind an occluder or beyond ``sensor_range``), overall and while the ado is still
before its conflict zone (approaching); how many collisions came in episodes where the ado
had been hidden at some step; and then the same agent with the occluders removed
(``occluders: []``), so the difference is what the occluders do. Prints one line per run.
``--config JSON`` overrides scenario keys for the env and the agents alike (to measure an
alternative, e.g. another truck position).
"""

from __future__ import annotations

import argparse
import json

import numpy as np

import nearaccident.family.agents  # noqa: F401  (the family's agents)
from benchmarks import agents
from benchmarks.evaluation import evaluate
from nearaccident.family.config import env_config
from nearaccident.family.experts import ModeExpert, SwitchRule
from nearaccident.family.oracle import FamilyOracle

AGENTS = ("expert-timid", "expert-aggressive", "switch-rule", "oracle")


def _agent(name: str, env_id: str, config: dict, seed: int) -> object:
    """The registry's agent, or the same agent reading an overridden config (the counterfactual)."""
    if not config:
        return agents.make(name, env_id, seed=seed)
    cfg = env_config(env_id, config)
    return {
        "expert-timid": lambda: ModeExpert("timid", config=cfg),
        "expert-aggressive": lambda: ModeExpert("aggressive", config=cfg),
        "switch-rule": lambda: SwitchRule(config=cfg),
        "oracle": lambda: FamilyOracle(config=cfg),
    }[name]()


def measure(env_id: str, name: str, episodes: int, seed: int, config: dict) -> str:
    """One agent's occlusion counts and outcomes over ``episodes`` episodes, as one line."""
    n = {"present": 0, "hidden": 0, "approaching": 0, "approaching_hidden": 0}
    ever_hidden: list[bool] = []

    def count(env: object) -> None:
        u = env.unwrapped
        if u._t == 1:
            ever_hidden.append(False)
        if u.ado is None:
            return
        hidden = not u.ado_visible()
        n["present"] += 1
        n["hidden"] += hidden
        if u.ado.along < u.geometry.ado_zone[0]:
            n["approaching"] += 1
            n["approaching_hidden"] += hidden
        ever_hidden[-1] |= hidden

    records = evaluate(
        env_id, _agent(name, env_id, config, seed), episodes, seed, env_kwargs={"config": config}, on_step=count
    )
    col = np.array([r["collision"] for r in records], dtype=bool)
    time = np.mean([r["time_s"] for r in records])
    timeouts = sum(r["outcome"] == "timeout" for r in records)
    hidden_col = int((col & np.array(ever_hidden)).sum())
    label = "without occluders" if config.get("occluders", True) == [] else "with occluders"
    return (
        f"{env_id} {name:18s} {label:18s} n={episodes}: collisions {col.mean():.3f} ({hidden_col} of {col.sum()} "
        f"with the ado hidden at some step), timeouts {timeouts}, mean time {time:.2f} s; ado hidden in "
        f"{n['hidden']}/{n['present']} = {n['hidden'] / max(n['present'], 1):.2f} of its steps, "
        f"{n['approaching_hidden']}/{n['approaching']} = {n['approaching_hidden'] / max(n['approaching'], 1):.2f} "
        "while approaching"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="nearaccident/UnprotectedTurn-v0")
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--agents", nargs="*", default=list(AGENTS))
    parser.add_argument("--config", default="{}", help="JSON scenario keys overriding the scenario file's")
    args = parser.parse_args()
    base = json.loads(args.config)
    for config in (base, {**base, "occluders": []}):
        for name in args.agents:
            print(measure(args.env, name, args.episodes, args.seed, config), flush=True)


if __name__ == "__main__":
    main()
