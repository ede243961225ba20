"""Behaviour pins: digests of every near-accident rollout, to refactor against.

``python -m nearaccident.pins record|check [--envs ID ...] [--episodes N]``

For each near-accident env ID and each scripted agent registered for it, ``record`` rolls
out ``N`` episodes (200 by default) the way the runner evaluates cell seed 0 (the agent
built with ``seed=0`` and the env's action space, episode ``i`` reset with
:func:`benchmarks.evaluation.episode_seed` of the evaluation seed 10,000) and stores a
SHA-256 over every step's outputs: the observation's bytes, the reward, ``terminated``,
``truncated`` and the info dict in a canonical JSON form (and the reset's observation and
info, the agent's actions and its ``episode_metrics()``), with the per-episode digests of the first episodes. It pins
the first 20 episodes of seed 0 of every published learned model of each env
(``docs/results/nearaccident/models/<Env>-v0/<agent>_s0``, copied and loaded as the runner
does) the same way. ``check`` replays and compares; it exits 1 on any difference.
The pins live in ``tests/nearaccident/data/pins.json``; ``tests/nearaccident/test_pins.py``
replays a few episodes of each.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import shutil
import struct
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
PINS = ROOT / "tests" / "nearaccident" / "data" / "pins.json"
MODELS = ROOT / "docs" / "results" / "nearaccident" / "models"
EVAL_SEED = 10_000
"""The runner's evaluation seed of cell seed 0 (``benchmarks.runner.cells.EVAL_SEED_OFFSET``)."""
SCRIPTED_EPISODES = 200
MODEL_EPISODES = 20
FIRST = 5
"""Per-episode digests kept for the first episodes (what the quick test replays)."""


def _canonical(value: Any) -> Any:
    """``value`` as plain JSON data: numpy scalars and arrays become exact Python values."""
    if isinstance(value, dict):
        return {str(k): _canonical(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_canonical(v) for v in value]
    if isinstance(value, np.ndarray):
        return {"dtype": str(value.dtype), "shape": list(value.shape), "hex": value.tobytes().hex()}
    if isinstance(value, np.bool_ | bool):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating | float):
        x = float(value)
        return x.hex() if not math.isfinite(x) else x
    return value


def _array_bytes(value: Any) -> bytes:
    a = np.asarray(value)
    return f"{a.dtype}{a.shape}".encode() + np.ascontiguousarray(a).tobytes()


def _info_bytes(info: dict) -> bytes:
    return json.dumps(_canonical(info), sort_keys=True, separators=(",", ":")).encode()


def rollout(env_id: str, agent: Any, episodes: int, seed: int = EVAL_SEED) -> list[str]:
    """One SHA-256 per episode over every output of ``agent`` in ``env_id``.

    The loop is :func:`benchmarks.evaluation.evaluate`'s (the same env, binding, resets,
    seeds and ``predict`` calls, one torch thread), hashing as it goes.
    """
    from benchmarks import envs
    from benchmarks.evaluation import episode_seed

    torch = sys.modules.get("torch")
    previous = torch.get_num_threads() if torch is not None else None
    if torch is not None:
        torch.set_num_threads(1)
    env = envs.make(env_id)
    if hasattr(env.unwrapped, "bind_agent"):
        env.unwrapped.bind_agent(agent)
    digests: list[str] = []
    try:
        for i in range(episodes):
            h = hashlib.sha256()
            obs, info = env.reset(seed=episode_seed(seed, i))
            h.update(_array_bytes(obs) + _info_bytes(info))
            if hasattr(agent, "reset"):
                agent.reset()
            state = None
            episode_start = np.ones((1,), dtype=bool)
            terminated = truncated = False
            while not (terminated or truncated):
                action, state = agent.predict(obs, state=state, episode_start=episode_start, deterministic=True)
                episode_start = np.zeros((1,), dtype=bool)
                obs, reward, terminated, truncated, info = env.step(action)
                h.update(
                    _array_bytes(action) + _array_bytes(obs) + struct.pack("<d??", float(reward), terminated, truncated)
                )
                h.update(_info_bytes(info))
            if hasattr(agent, "episode_metrics"):
                h.update(_info_bytes(agent.episode_metrics()))
            digests.append(h.hexdigest())
    finally:
        env.close()
        if previous is not None:
            torch.set_num_threads(previous)
    return digests


def env_ids() -> tuple[str, ...]:
    import nearaccident

    return nearaccident.ENV_IDS


def scripted_agents(env_id: str) -> list[str]:
    """The agents registered for ``env_id`` that need no trained model."""
    from benchmarks import agents

    return [n for n in agents.available(env_id) if not agents.get(n, env_id).trainable]


def published_models(env_id: str) -> list[str]:
    """The agents with a published seed-0 model for ``env_id``."""
    d = MODELS / env_id.split("/", 1)[1]
    return sorted(p.name[: -len("_s0")] for p in d.glob("*_s0") if p.is_dir()) if d.is_dir() else []


def _make(env_id: str, name: str, model_dir: Path | None) -> Any:
    from benchmarks import agents, envs

    probe = envs.make(env_id)
    action_space = probe.action_space
    probe.close()
    return agents.make(name, env_id, model_dir=model_dir, seed=0, action_space=action_space)


def digests_of(env_id: str, name: str, episodes: int, *, learned: bool) -> list[str]:
    """The per-episode digests of agent ``name`` (scripted, or its published seed-0 model) on ``env_id``."""
    if not learned:
        return rollout(env_id, _make(env_id, name, None), episodes)
    with tempfile.TemporaryDirectory() as tmp:
        model_dir = Path(tmp) / "model"
        _copy_model(MODELS / env_id.split("/", 1)[1] / f"{name}_s0", model_dir)
        return rollout(env_id, _make(env_id, name, model_dir), episodes)


def _copy_model(source: Path, dest: Path) -> None:
    """The runner's copy of a published model (``benchmarks.runner.publish.copy_model``, which a suite may
    not import): the directory, with its shared weights from the models directory's ``blobs/``."""
    shutil.copytree(source, dest)
    provenance = source / "provenance.json"
    if provenance.is_file():
        for name, blob in (json.loads(provenance.read_text(encoding="utf-8")).get("shared") or {}).items():
            shutil.copy2(source.parent / blob, dest / name)


def pin(digests: list[str]) -> dict[str, Any]:
    """What is stored of one rollout: its episode count, the digest over all episodes, the first episodes'."""
    total = hashlib.sha256("".join(digests).encode()).hexdigest()
    return {"episodes": len(digests), "digest": total, "first": digests[:FIRST]}


def compare(stored: dict[str, Any], digests: list[str]) -> str | None:
    """``None`` if ``digests`` match ``stored`` (all of it, or its first episodes for a shorter run), else why not."""
    if len(digests) == stored["episodes"]:
        return None if pin(digests)["digest"] == stored["digest"] else "digest over all episodes differs"
    if len(digests) > stored["episodes"]:
        return f"only {stored['episodes']} episodes are pinned"
    n = min(len(digests), len(stored["first"]))
    for i in range(n):
        if digests[i] != stored["first"][i]:
            return f"episode {i} differs"
    return None


def _load() -> dict[str, Any]:
    return json.loads(PINS.read_text()) if PINS.is_file() else {"scripted": {}, "models": {}}


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m nearaccident.pins", description=__doc__.splitlines()[0])
    p.add_argument("command", choices=("record", "check"))
    p.add_argument("--envs", nargs="+", default=None, help="env IDs (default: all near-accident ones)")
    p.add_argument("--agents", nargs="+", default=None, help="only these agents")
    p.add_argument("--episodes", type=int, default=None, help=f"scripted episodes (default {SCRIPTED_EPISODES})")
    p.add_argument("--model-episodes", type=int, default=None, help=f"learned episodes (default {MODEL_EPISODES})")
    p.add_argument("--no-models", action="store_true", help="skip the published models")
    args = p.parse_args(argv)
    pins = _load()
    envs = args.envs or list(env_ids())
    failures = 0
    for env_id in envs:
        jobs = [(n, False) for n in scripted_agents(env_id)]
        if not args.no_models:
            jobs += [(n, True) for n in published_models(env_id)]
        for name, learned in jobs:
            if args.agents and name not in args.agents:
                continue
            kind = "models" if learned else "scripted"
            default = MODEL_EPISODES if learned else SCRIPTED_EPISODES
            episodes = (args.model_episodes if learned else args.episodes) or default
            digests = digests_of(env_id, name, episodes, learned=learned)
            if args.command == "record":
                pins.setdefault(kind, {}).setdefault(env_id, {})[name] = pin(digests)
                print(f"recorded {env_id} {kind} {name}: {episodes} episodes", flush=True)
                continue
            stored = pins.get(kind, {}).get(env_id, {}).get(name)
            why = "not pinned" if stored is None else compare(stored, digests)
            failures += why is not None
            print(
                f"{'FAIL' if why else 'ok  '} {env_id} {kind} {name} ({episodes} episodes){': ' + why if why else ''}"
            )
            sys.stdout.flush()
        if args.command == "check":
            for kind in ("scripted", "models"):
                if kind == "models" and args.no_models:
                    continue
                have = set(scripted_agents(env_id) if kind == "scripted" else published_models(env_id))
                for name in sorted(set(pins.get(kind, {}).get(env_id, {})) - have):
                    if not args.agents or name in args.agents:
                        failures += 1
                        print(f"FAIL {env_id} {kind} {name}: pinned but no longer available")
    if args.command == "record":
        PINS.parent.mkdir(parents=True, exist_ok=True)
        PINS.write_text(json.dumps(pins, indent=1, sort_keys=True) + "\n")
        print(f"wrote {PINS}")
        return 0
    print(f"{'FAILED' if failures else 'passed'}: {failures} difference(s)")
    return 1 if failures else 0


if __name__ == "__main__":
    raise SystemExit(main())
