"""Reference records of the seed scenario, recorded from the code before agents read the env's config.

``tests/nearaccident/data/reference_records.json`` was written by this module at
commit 922e15d (``python -m tests.nearaccident.reference tests/nearaccident/data/reference_records.json``),
before the scripted agents and data generation were changed to read the env's config.
``test_reference.py`` recomputes every entry with the current code: the seed
scenario's behaviour must not change.

The smoke models' weights are recorded once per kind of machine seen: the imitation nets'
float arithmetic differs in the last bits between the Intel Xeon where 922e15d recorded them
(torch CPU capability AVX512, the record's ``AVX512`` key) and the AMD EPYC machines (the
``AVX2`` key, recorded 2026-12-17 on one whose torch reported AVX2; on 2026-12-21 an AMD EPYC
whose torch reports AVX512 gave the same weights, so the difference follows the vendor's
kernels, not the capability torch reports). The expert data and the scripted episodes are
identical on all of them. A trained model must therefore equal one of the recorded variants.

The record names agents as they are called since each name has one meaning on every
near-accident env: the per-step random switch recorded as ``expert-switch`` and the per-step
hierarchy recorded as ``hrl`` at 922e15d are ``expert-switch-1`` and ``hrl-1`` (same code, same
interval); ``expert-switch`` and ``hrl`` now pick a mode every 0.5 s.
"""

from __future__ import annotations

import hashlib
import json
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

ENV = "nearaccident/Intersection-v0"
SCRIPTED = ("coast", "full-throttle", "expert-timid", "expert-normal", "expert-aggressive", "expert-switch-1", "oracle")
EVAL_SEED = 10000  # the standard suite's evaluation seed of cell seed 0
EPISODES = 25
DATA = {"seed": 3, "episodes": 6, "synthetic_states": 300}
SMOKE = {"seed": 1, "budget": "smoke", "agents": ("coil-timid", "bc", "hrl-1")}


def scripted_records(name: str) -> list[dict[str, Any]]:
    """Outcome, steps and exact return (``repr``) of ``name``'s first episodes."""
    from benchmarks import agents
    from benchmarks.evaluation import evaluate

    records = evaluate(ENV, agents.make(name, ENV, seed=0), EPISODES, EVAL_SEED)
    return [{"outcome": r["outcome"], "steps": r["steps"], "return": repr(r["return"])} for r in records]


def array_hashes(arrays: dict[str, np.ndarray]) -> dict[str, str]:
    """sha256 of each array's bytes."""
    return {k: hashlib.sha256(np.ascontiguousarray(v).tobytes()).hexdigest() for k, v in sorted(arrays.items())}


def data_hashes() -> dict[str, str]:
    """Hashes of a small expert dataset's arrays."""
    from nearaccident import data

    dataset = data.collect(
        ENV, DATA["seed"], data.DataConfig(episodes=DATA["episodes"], synthetic_states=DATA["synthetic_states"])
    )
    return array_hashes(dataset.arrays)


def weights_hash(path: Path) -> str:
    """sha256 over a safetensors file's tensor names and bytes (not its metadata)."""
    from safetensors.numpy import load_file

    tensors = load_file(str(path))
    return hashlib.sha256(
        b"".join(k.encode() + np.ascontiguousarray(tensors[k]).tobytes() for k in sorted(tensors))
    ).hexdigest()


def model_hashes(model_dir: Path) -> dict[str, str]:
    """``{stem: weights_hash}`` of every ``*.safetensors`` in ``model_dir``."""
    return {f.stem: weights_hash(f) for f in sorted(Path(model_dir).glob("*.safetensors"))}


def smoke_model_hashes(agent: str, **kwargs: Any) -> dict[str, str]:
    """Weights hashes of ``agent`` trained at the smoke budget (``kwargs`` go to ``train_agent``).

    At 922e15d ``train_agent`` had no cache and took no ``kwargs``.
    """
    from nearaccident.training import train_agent

    with tempfile.TemporaryDirectory() as d:
        train_agent(agent, ENV, SMOKE["seed"], SMOKE["budget"], d, **kwargs)
        return model_hashes(Path(d))


def cpu_capability() -> str:
    """torch's CPU kernel level here (``"AVX512"``, ``"AVX2"``, ...)."""
    import torch

    return str(torch.backends.cpu.get_cpu_capability())


def recorded_smoke_variants(records: dict[str, Any], agent: str) -> list[dict[str, str]]:
    """Every recorded variant of ``agent``'s smoke weights, one per kind of machine seen (see the module docstring)."""
    by_machine = records["smoke_models"]["sha256_by_torch_cpu_capability"]
    return [hashes[agent] for hashes in by_machine.values() if agent in hashes]


def record() -> dict[str, Any]:
    """Every reference entry."""
    from benchmarks.learners.modelio import code_version

    return {
        "code_version": code_version(),
        "env": ENV,
        "eval_seed": EVAL_SEED,
        "episodes": EPISODES,
        "agents": {name: scripted_records(name) for name in SCRIPTED},
        "data": {**DATA, "sha256": data_hashes()},
        "smoke_models": {
            "seed": SMOKE["seed"],
            "budget": SMOKE["budget"],
            "sha256_by_torch_cpu_capability": {cpu_capability(): {a: smoke_model_hashes(a) for a in SMOKE["agents"]}},
        },
    }


if __name__ == "__main__":
    Path(sys.argv[1]).write_text(json.dumps(record(), indent=1))
