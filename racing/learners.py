"""What the learners of the scripted driver share (``dagger``, ``dagger-plr``, ``residual-sac``): envs, races, expert, set-up.

- :func:`trainable_envs` and :func:`race_kwargs`: the envs they train on and the
  :func:`racing.vec_env` keywords of each one's training races (procedural envs: the
  training track seeds, never a held-out one);
- :func:`expert`: the :class:`racing.heuristic.HeuristicDriver` for the env's track width;
- :func:`start_run`: the model directory, torch's threads and seed, in that order;
- :func:`write_config`: ``config.yaml`` (agent, env, seed, budget, code version, the config);
- :func:`training_races`: the seeded training races, one env per race (the shared space
  draws its own tracks, so a curriculum's sampler could not choose them).

:mod:`racing.dagger` and :mod:`racing.residual` train with them; the smoke-budget weights of
both are byte-identical to those of the code before this module existed.
"""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path
from typing import Any

from benchmarks.errors import ConfigError
from racing.catalogue import ENV_IDS, PROCEDURAL_SHAPES, V1_ENV_IDS


def trainable_envs() -> list[str]:
    """The envs the learners of the heuristic train on: the procedural envs and every shipped track (observation v0 or v1)."""
    return sorted({*PROCEDURAL_SHAPES, *ENV_IDS, *V1_ENV_IDS})


def race_kwargs(env_id: str) -> dict[str, Any]:
    """The :func:`racing.vec_env` keywords of ``env_id``'s training races (procedural: the training seeds).

    Raises:
        ConfigError: not an env they train on.
    """
    if env_id in PROCEDURAL_SHAPES:
        return {"track_seeds": "train", "shapes": PROCEDURAL_SHAPES[env_id], "observation": "v1"}
    if env_id in ENV_IDS:
        return {"track": ENV_IDS[env_id]}
    if env_id in V1_ENV_IDS:
        return {"track": V1_ENV_IDS[env_id], "observation": "v1"}
    raise ConfigError(f"dagger trains on {trainable_envs()}, got {env_id!r}")


def expert(env_id: str) -> Any:
    """The labeller and base driver: the heuristic for the env's track width (generated tracks: the generator's)."""
    from racing.heuristic import HeuristicDriver
    from racing.trackgen import TrackParams

    kwargs = race_kwargs(env_id)
    if "track" in kwargs:
        return HeuristicDriver.for_track(kwargs["track"])
    return HeuristicDriver(half_width=TrackParams().half_width)


def start_run(out_dir: str | Path, seed: int, threads: int) -> Path:
    """Make the model directory, then set torch's threads and seed; returns the directory."""
    import torch

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(threads)
    torch.manual_seed(seed)
    return out


def write_config(out: Path, agent: str, env_id: str, seed: int, budget: str, cfg: Any, **extra: Any) -> None:
    """``out/config.yaml``: the run's agent, env, seed, budget, code version and config dataclass, then ``extra``."""
    import yaml

    from benchmarks.io import atomic_write_text
    from benchmarks.learners.modelio import code_version

    doc = {
        "agent": agent,
        "env_id": env_id,
        "seed": seed,
        "budget": budget,
        "code_version": code_version(),
        "config": {**asdict(cfg), "net_arch": list(cfg.net_arch)},
        **extra,
    }
    atomic_write_text(out / "config.yaml", yaml.safe_dump(doc, sort_keys=False))


def training_races(env_id: str, num_races: int, seed: int, **race: Any) -> Any:
    """``num_races`` seeded training races of ``env_id`` (:func:`race_kwargs`), one env per race, race infos at ends.

    Args:
        race: further :func:`racing.vec_env` keywords (``laps``, ``max_steps``, ``on_finish``, ...).
    """
    import racing

    venv = racing.vec_env(num_races=num_races, shared_space=False, infos="at_ends", **race, **race_kwargs(env_id))
    venv.seed(seed)
    return venv
