"""Racing demonstrations for GAIL and BC, recorded automatically as the paper did (section III-E2).

All 5 cars of a race are driven by the expert, deterministically, and every live car's
``(observation, action)`` is recorded. The expert is named explicitly
(:func:`expert_source`): a model directory (the GAIL/BC configs name the published
``docs/results/racing/models/sac_s{seed}``) or ``heuristic``; it never depends on which
other trainings happen to have finished.

Between races the start slots (the env deals a random grid permutation per reset seed,
jittered by the protocol's ``START_JITTER`` m) and the pit slots (the
``pit_order="random"`` reset option) change, the paper's variation. Races are short
(``laps`` laps, default 2) so that many starts are seen.

A dataset is ``<stem>.npz`` (``observations`` (N, 44) float32 raw, ``actions`` (N, 2)
float32 in [-1, 1], ``race`` (N,) int32) plus ``<stem>.json`` metadata: format
version, source (model path or ``heuristic``), env, seed, races, car-steps, driving
time in car-seconds and in race seconds.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.errors import ConfigError
from racing.protocol import START_JITTER

FORMAT = "drivebench-racing-demos"
VERSION = 1
PROJECT_ROOT = Path(__file__).resolve().parents[1]
"""Relative expert directories resolve against this (the checkout holding ``racing/``), from any working directory."""


@dataclass
class Demos:
    """Demonstrations: raw observations, actions in [-1, 1], the race index of each row, metadata."""

    observations: np.ndarray
    actions: np.ndarray
    race: np.ndarray
    meta: dict[str, Any]


def expert_source(spec: str, seed: int) -> Path | None:
    """The expert a config's ``demos.expert`` names: ``None`` for ``heuristic``, else a model directory.

    ``spec`` is ``heuristic`` or a model directory (``{seed}`` is replaced by ``seed``;
    a relative path is relative to :data:`PROJECT_ROOT`), e.g. the published
    ``docs/results/racing/models/sac_s{seed}``.

    Raises:
        ConfigError: ``spec`` is not a string, or the directory holds no ``policy.json``.
    """
    if not isinstance(spec, str) or not spec:
        raise ConfigError(
            f"demos.expert must be 'heuristic' or a model directory such as "
            f"'docs/results/racing/models/sac_s{{seed}}', got {spec!r}"
        )
    if spec == "heuristic":
        return None
    path = Path(spec.replace("{seed}", str(seed)))
    path = path if path.is_absolute() else PROJECT_ROOT / path
    if not (path / "policy.json").is_file():
        raise ConfigError(
            f"demos.expert {spec!r} (seed {seed}): no model at {path} (no policy.json); "
            f"train or publish that model, or set demos.expert to 'heuristic' or another model directory"
        )
    return path


def _expert(model_dir: str | Path | None) -> tuple[Any, str]:
    if model_dir is None:
        from racing.heuristic import HeuristicDriver

        return HeuristicDriver(), "heuristic"
    if not (Path(model_dir) / "policy.json").is_file():
        raise ConfigError(
            f"no model to record demonstrations from at {model_dir} (no policy.json); "
            f"pass a trained model directory, or none for the heuristic"
        )
    from benchmarks.learners.sb3 import load_policy

    path = Path(model_dir).resolve()
    if path.is_relative_to(PROJECT_ROOT):  # recorded as a clone would type it
        path = path.relative_to(PROJECT_ROOT)
    return load_policy(model_dir), str(path)


def record(
    env_id: str, steps: int, *, seed: int = 0, model_dir: str | Path | None = None, laps: int = 2, max_steps: int = 2000
) -> Demos:
    """Record at least ``steps`` car-steps of demonstrations on ``env_id``'s track.

    Args:
        env_id: ``racing/Oval-v0`` or ``racing/Circuit-v0``.
        steps: car-steps to record (the last race is cut at ``steps``).
        seed: seeds the race resets and the pit permutations.
        model_dir: a trained model directory; ``None`` for the heuristic.
        laps, max_steps: race length of each recorded race.

    Raises:
        ConfigError: unknown env, ``steps`` < 1, or no model at ``model_dir``.
    """
    import racing

    if env_id not in racing.ENV_IDS:
        raise ConfigError(f"demonstrations are recorded on {sorted(racing.ENV_IDS)}, got {env_id!r}")
    if steps < 1:
        raise ConfigError(f"steps must be a positive integer, got {steps!r}")
    expert, source = _expert(model_dir)
    env = racing.parallel_env(track=racing.ENV_IDS[env_id], laps=laps, max_steps=max_steps, start_jitter=START_JITTER)
    rng = np.random.default_rng(np.random.SeedSequence((seed, 0xDE305)))
    obs_rows: list[np.ndarray] = []
    act_rows: list[np.ndarray] = []
    race_rows: list[np.ndarray] = []
    n, races, race_time = 0, 0, 0.0
    while n < steps:
        # grid slots and jitter vary with the reset seed, pit slots with the option
        obs, _ = env.reset(seed=int(rng.integers(2**31)), options={"pit_order": "random"})
        while env.agents and n < steps:
            live = list(env.agents)
            batch = np.stack([obs[a] for a in live]).astype(np.float32)
            actions, _ = expert.predict(batch, deterministic=True)
            actions = np.clip(np.asarray(actions, dtype=np.float32).reshape(len(live), 2), -1.0, 1.0)
            take = min(len(live), steps - n)
            obs_rows.append(batch[:take])
            act_rows.append(actions[:take])
            race_rows.append(np.full(take, races, dtype=np.int32))
            n += take
            obs, _, _, _, _ = env.step(dict(zip(live, actions, strict=True)))
            race_time += env.dt
        races += 1
    env.close()
    meta = {
        "format": FORMAT,
        "version": VERSION,
        "source": source,
        "env_id": env_id,
        "seed": seed,
        "laps_per_race": laps,
        "races": races,
        "car_steps": n,
        "control_hz": 1.0 / env.dt,
        "driving_time_car_s": n * env.dt,
        "race_time_s": race_time,
        "varied": [
            "grid slots (per reset seed)",
            f"grid positions (start_jitter {START_JITTER} m)",
            "pit slots (permuted per race)",
        ],
    }
    return Demos(np.concatenate(obs_rows), np.concatenate(act_rows), np.concatenate(race_rows), meta)


def save(demos: Demos, stem: str | Path) -> Path:
    """Write ``<stem>.npz`` and ``<stem>.json``; returns the npz path."""
    from benchmarks.io import atomic_write_bytes, atomic_write_json

    stem = Path(stem)
    import io

    buf = io.BytesIO()
    np.savez_compressed(buf, observations=demos.observations, actions=demos.actions, race=demos.race)
    path = atomic_write_bytes(stem.with_suffix(".npz"), buf.getvalue())
    atomic_write_json(stem.with_suffix(".json"), demos.meta)
    return path


def load(stem: str | Path) -> Demos:
    """Read a dataset written by :func:`save`.

    Raises:
        ConfigError: not a racing demonstration file, or an unsupported version.
    """
    stem = Path(stem)
    meta = json.loads(stem.with_suffix(".json").read_text())
    if meta.get("format") != FORMAT or meta.get("version") != VERSION:
        raise ConfigError(
            f"{stem}.json is not a {FORMAT} v{VERSION} file (got {meta.get('format')!r} v{meta.get('version')!r})"
        )
    with np.load(stem.with_suffix(".npz"), allow_pickle=False) as z:
        return Demos(z["observations"], z["actions"], z["race"], meta)


def main(argv: list[str] | None = None) -> None:
    """``python -m racing.demos --steps N --out STEM [--expert DIR|heuristic]``: record a dataset."""
    import argparse

    p = argparse.ArgumentParser(description="Record racing demonstrations (a model directory, or the heuristic).")
    p.add_argument("--env", default="racing/Oval-v0")
    p.add_argument("--steps", type=int, default=100_000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--expert", default="heuristic", help="'heuristic' or a model directory ({seed} is replaced by --seed)"
    )
    p.add_argument("--out", required=True)
    a = p.parse_args(argv)
    d = record(a.env, a.steps, seed=a.seed, model_dir=expert_source(a.expert, a.seed))
    print(save(d, a.out), json.dumps(d.meta))


if __name__ == "__main__":
    main()
