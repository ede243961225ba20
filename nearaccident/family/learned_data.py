"""The family's expert demonstrations, in the seed's versioned dataset format (:mod:`nearaccident.data`).

Episode ``i`` of a run seeded ``seed`` is reset with
:func:`nearaccident.data.episode_seed` (``SeedSequence((seed, DATA_STREAM, i))``, never an
evaluation episode's ``SeedSequence((s + 10000, i))``) and labelled with mode
``MODES[i % 2]`` (:data:`nearaccident.family.experts.MODES`: timid, aggressive). At every
step both modes' throttles are recorded (``actions_all``), computed by
:func:`nearaccident.family.experts.mode_throttle` from the observation and the scenario's
config alone. As in the seed's data, the *executed* throttle carries Gaussian noise and
the driving mode is redrawn with probability ``switch_prob`` per step (DART-style; the
labels stay the clean experts'), so the data covers the states a mode-switching high
level leads to. The family has no synthetic states: its observation is five stacked,
occlusion-dependent frames, which a uniform draw over a box would not produce.

The arrays and files are :mod:`nearaccident.data`'s (``obs`` is ``(N, 35)``,
``actions_all`` ``(N, 2)``); the metadata names the family's modes.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from benchmarks import envs
from benchmarks.learners.modelio import code_version
from benchmarks.progress import Progress, null_progress
from nearaccident.data import (
    DATA_STREAM,
    FORMAT,
    FORMAT_VERSION,
    NOISE_STREAM,
    Dataset,
    roll_out_modes,
    split_episodes,
)
from nearaccident.env import OUTCOMES
from nearaccident.family.experts import MODES, Scene, mode_throttle


@dataclass(frozen=True)
class FamilyDataConfig:
    """How the family's demonstrations are collected.

    Attributes:
        episodes: total episodes, balanced across the two modes.
        action_noise: std of the Gaussian noise on the executed throttle (labels stay clean).
        switch_prob: per-step probability that the driving mode is redrawn uniformly.
        val_fraction: share of each mode's episodes held out for validation.
    """

    episodes: int = 300
    action_noise: float = 0.2
    switch_prob: float = 0.1
    val_fraction: float = 0.2


def collect(env_id: str, seed: int, config: FamilyDataConfig, *, progress: Progress | None = None) -> Dataset:
    """Roll out the family's two modes on ``env_id`` and record their demonstrations.

    Args:
        env_id: a family env ID.
        seed: seeds the episodes, the exploration noise and the split.
        config: collection settings.
        progress: optional ``progress(done, total, phase)``.
    """
    progress = progress or null_progress
    env = envs.make(env_id)
    scene = Scene(env.unwrapped.config)
    rng = np.random.default_rng(np.random.SeedSequence((seed, DATA_STREAM, NOISE_STREAM)))
    try:
        rows, ep_mode, ep_outcome, ep_seed = roll_out_modes(
            env, seed, rng, config, len(MODES), lambda obs: [mode_throttle(obs, m, scene) for m in MODES], progress
        )
        env_config = _plain(dict(env.unwrapped.config))
    finally:
        env.close()
    arrays = {
        "obs": np.asarray(rows["obs"], dtype=np.float32).reshape(-1, env.observation_space.shape[0]),
        "mode": np.asarray(rows["mode"], dtype=np.int8),
        "action": np.asarray(rows["action"], dtype=np.float32),
        "actions_all": np.asarray(rows["actions_all"], dtype=np.float32).reshape(-1, len(MODES)),
        "executed": np.asarray(rows["executed"], dtype=np.float32),
        "behaviour_mode": np.asarray(rows["behaviour_mode"], dtype=np.int8),
        "episode": np.asarray(rows["episode"], dtype=np.int32),
        "step": np.asarray(rows["step"], dtype=np.int16),
        "episode_mode": np.asarray(ep_mode, dtype=np.int8),
        "episode_outcome": np.asarray(ep_outcome, dtype=np.int8),
        "episode_seed": np.asarray(ep_seed, dtype=np.uint64),
    }
    train, val = split_episodes(config.episodes, config.val_fraction, seed, n_modes=len(MODES))
    meta = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "env_id": env_id,
        "env_config": env_config,
        "seed": seed,
        "data_config": asdict(config),
        "modes": list(MODES),
        "code_version": code_version(),
        "samples": int(arrays["obs"].shape[0]),
        "episode_samples": int(arrays["obs"].shape[0]),
        "synthetic_samples": 0,
        "samples_per_mode": {m: int(np.sum(arrays["mode"] == k)) for k, m in enumerate(MODES)},
        "episodes": config.episodes,
        "rollout_outcomes": {o: int(np.sum(arrays["episode_outcome"] == k)) for k, o in enumerate(OUTCOMES)},
        "split": {"by": "episode", "train_episodes": train, "val_episodes": val},
    }
    return Dataset(arrays, meta)


def data_key(env_id: str, seed: int, config: FamilyDataConfig) -> dict[str, Any]:
    """What a family dataset depends on (the cache key document of :mod:`nearaccident.cache`)."""
    from nearaccident import data, env, experts, scenario
    from nearaccident.cache import library_versions, source_digest
    from nearaccident.family import behaviours, learned_data, observation, occlusion
    from nearaccident.family import config as family_config
    from nearaccident.family import env as family_env
    from nearaccident.family import experts as family_experts

    return {
        "env_id": env_id,
        "env_config": _plain(family_config.env_config(env_id)),
        "seed": seed,
        "data": asdict(config),
        "code": source_digest(
            env,
            scenario,
            experts,
            data,
            family_env,
            family_config,
            behaviours,
            observation,
            occlusion,
            family_experts,
            learned_data,
        ),
        "libraries": library_versions("numpy", "highway-env", "gymnasium"),
    }


def _plain(x: Any) -> Any:
    if isinstance(x, dict):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_plain(v) for v in x]
    if isinstance(x, np.generic):
        return x.item()
    return x
