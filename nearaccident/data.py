"""Expert demonstrations: collection, a versioned dataset file, and the split by episode.

A dataset is two files side by side:

- ``NAME.npz`` (``numpy.savez_compressed``, read with ``allow_pickle=False``), per sample:

  | array | shape | dtype | meaning |
  |---|---|---|---|
  | obs | (N, obs_dim) | float32 | observation before the action (the seed's 4 values; the family's 35) |
  | mode | (N,) | int8 | index in the meta's ``modes`` of the episode's expert |
  | action | (N,) | float32 | that expert's throttle (the label) |
  | actions_all | (N, n_modes) | float32 | every mode's expert throttle at this state |
  | executed | (N,) | float32 | throttle actually applied (driving mode's label + noise) |
  | behaviour_mode | (N,) | int8 | mode whose expert drove this step |
  | episode | (N,) | int32 | episode index (-1: a synthetic state, see ``DataConfig``) |
  | step | (N,) | int16 | step within the episode |

  and per episode ``episode_mode`` (int8), ``episode_outcome`` (int8, index in
  ``OUTCOMES``) and ``episode_seed`` (uint64).
- ``NAME.json``: format name and version, env ID and full scenario config, seed,
  rule, noise, code version, counts, outcome counts, and the train/validation
  episode lists.

This module collects the seed scenario's (modes :data:`nearaccident.experts.MODES`) and
the family's (modes :data:`nearaccident.family.experts.MODES`; ``obs`` is ``(N, 35)``,
``actions_all`` ``(N, 2)``) in the same format, with one cache key document
(:func:`data_key`).
Episodes are balanced across modes (episode ``i`` is labelled with mode ``i % n_modes``).
The executed throttle carries Gaussian noise, and with probability ``switch_prob`` per
step the driving mode is redrawn (DART-style: labels stay the clean experts'), so the
data covers the states a learner or a switching high level drifts into; the clean experts' own success
rate is measured separately by :func:`expert_success`.
"""

from __future__ import annotations

import hashlib
import json
import sys
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks import envs
from benchmarks.errors import ModelFileError
from benchmarks.io import atomic_write_bytes, atomic_write_json
from benchmarks.learners.modelio import code_version
from benchmarks.progress import Progress, null_progress
from nearaccident.cache import plain
from nearaccident.env import OUTCOMES
from nearaccident.experts import MODES, expert_throttle

FORMAT = "drivebench-nearaccident-expert-data"
FORMAT_VERSION = 1
DATA_STREAM = 0xDA7A
"""Seed tag of data-collection episodes: reset seeds come from SeedSequence((seed, DATA_STREAM, i)),
never equal to evaluation's SeedSequence((seed, i))."""

_SPLIT_STREAM = 1
NOISE_STREAM = 2  # the exploration noise: SeedSequence((seed, DATA_STREAM, NOISE_STREAM))
_SAMPLE_ARRAYS = ("obs", "mode", "action", "actions_all", "executed", "behaviour_mode", "episode", "step")


@dataclass(frozen=True)
class DataConfig:
    """How the demonstrations are collected.

    Attributes:
        episodes: total episodes, balanced across modes (the seed: 600).
        action_noise: std of Gaussian noise added to the executed throttle (labels stay clean).
        switch_prob: per-step probability that the *driving* mode is redrawn uniformly
            (labels stay those of the episode's mode, and of every mode in ``actions_all``),
            so the data covers the states a mode-switching high level leads to.
        synthetic_states: extra states drawn uniformly over the scenario's state box (from
            the env's own config: ego from its start to success at any speed in its range,
            ado from 30 m past the crossing to the far end of its start range, at any speed
            in its range) and labelled by every mode's expert (episode -1, always in the training split). The
            expert is a function of the state, so these labels are exact; they teach the
            net states no expert visits, e.g. committed inside the zone with the ado coming.
        val_fraction: share of episodes held out for validation (the seed: 0.2).
        rule: expert rule (see :mod:`nearaccident.experts`).
    """

    episodes: int = 600
    action_noise: float = 0.2
    switch_prob: float = 0.1
    synthetic_states: int = 20000
    val_fraction: float = 0.2
    rule: str = "ttc"


@dataclass(frozen=True)
class FamilyDataConfig:
    """How a family scenario's demonstrations are collected (no synthetic states, one rule).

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


@dataclass
class Dataset:
    """Demonstrations in memory (see the module docstring for the arrays)."""

    arrays: dict[str, np.ndarray]
    meta: dict[str, Any] = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.arrays["obs"].shape[0])

    def split(self) -> tuple[np.ndarray, np.ndarray]:
        """Boolean masks ``(train, val)`` over samples, from the stored episode split."""
        ep = self.arrays["episode"]
        val = np.isin(ep, np.asarray(self.meta["split"]["val_episodes"], dtype=ep.dtype))
        return ~val, val


def episode_seed(seed: int, i: int) -> int:
    """The reset seed of data episode ``i`` of a run seeded ``seed``: ``SeedSequence((seed, DATA_STREAM, i))``."""
    return int(np.random.SeedSequence((seed, DATA_STREAM, i)).generate_state(1)[0])


def split_episodes(
    episodes: int, val_fraction: float, seed: int, n_modes: int = len(MODES)
) -> tuple[list[int], list[int]]:
    """A seeded split of episode indices into train and validation, stratified by mode.

    Each mode's episodes (``i % n_modes``) are shuffled and ``val_fraction`` of them held out.
    """
    rng = np.random.default_rng(np.random.SeedSequence((seed, DATA_STREAM, _SPLIT_STREAM)))
    train: list[int] = []
    val: list[int] = []
    for m in range(n_modes):
        ids = np.arange(m, episodes, n_modes)
        rng.shuffle(ids)
        n_val = int(round(val_fraction * len(ids)))
        val += ids[:n_val].tolist()
        train += ids[n_val:].tolist()
    return sorted(train), sorted(val)


def roll_out_modes(
    env: Any,
    seed: int,
    rng: np.random.Generator,
    config: Any,
    n_modes: int,
    labels_of: Callable[[np.ndarray], list[float]],
    progress: Progress,
) -> tuple[dict[str, list], list[int], list[int], list[int]]:
    """The demonstration rollout every near-accident collector shares (the seed scenario's and the family's).

    Episode ``i`` is labelled with mode ``i % n_modes`` and reset with
    :func:`episode_seed`. At every step ``labels_of(obs)`` gives every mode's throttle;
    with probability ``config.switch_prob`` the *driving* mode is redrawn, and the
    executed throttle is the driver's label plus ``config.action_noise`` Gaussian noise
    (DART-style: the labels stay clean). ``rng`` is drawn in that order at every step,
    so the same seed gives the same data.

    Returns:
        Per-sample lists keyed like the dataset's sample arrays, and per-episode mode,
        outcome index and reset seed.
    """
    rows: dict[str, list] = {k: [] for k in _SAMPLE_ARRAYS}
    ep_mode, ep_outcome, ep_seed = [], [], []
    for i in range(config.episodes):
        mode = i % n_modes
        s = episode_seed(seed, i)
        obs, info = env.reset(seed=s)
        t, done, driver = 0, False, mode
        while not done:
            labels = labels_of(obs)
            if rng.random() < config.switch_prob:
                driver = int(rng.integers(n_modes))
            executed = float(np.clip(labels[driver] + config.action_noise * rng.standard_normal(), -1.0, 1.0))
            for key, value in zip(
                _SAMPLE_ARRAYS, (obs, mode, labels[mode], labels, executed, driver, i, t), strict=True
            ):
                rows[key].append(value)
            obs, _, terminated, truncated, info = env.step(np.array([executed], dtype=np.float32))
            done = terminated or truncated
            t += 1
        ep_mode.append(mode)
        ep_outcome.append(OUTCOMES.index(info["outcome"]))
        ep_seed.append(s)
        progress(i + 1, config.episodes, "expert data")
    return rows, ep_mode, ep_outcome, ep_seed


def collect(
    env_id: str,
    seed: int,
    config: DataConfig | FamilyDataConfig,
    *,
    env_config: dict[str, Any] | None = None,
    progress: Progress | None = None,
) -> Dataset:
    """Roll out the env's experts and record their demonstrations.

    On the seed scenario the labels are :func:`nearaccident.experts.expert_throttle`'s
    for its three modes, plus ``config.synthetic_states`` synthetic states; on a family
    scenario they are :func:`nearaccident.family.experts.mode_throttle`'s for its two modes,
    computed from the observation and the scenario's config alone, with no synthetic
    states (its observation is five stacked, occlusion-dependent frames, which a uniform
    draw over a box would not produce). The metadata name the modes.

    Args:
        env_id: a near-accident env ID.
        seed: seeds the episodes, the exploration noise and the split.
        config: collection settings (:class:`DataConfig`; :class:`FamilyDataConfig` on the family).
        env_config: env config overrides.
        progress: optional ``progress(done, total, phase)``.
    """
    progress = progress or null_progress
    env = envs.make(env_id, **({"config": env_config} if env_config else {}))
    rng = np.random.default_rng(np.random.SeedSequence((seed, DATA_STREAM, NOISE_STREAM)))
    family = _is_family(env)
    try:
        if family:
            from nearaccident.family.experts import MODES as modes
            from nearaccident.family.experts import Scene, mode_throttle, view

            scene = Scene(env.unwrapped.config)

            def labels_of(obs: np.ndarray) -> list[float]:
                w = view(obs, scene)  # decoded once for both modes
                return [mode_throttle(w, m, scene) for m in modes]

            scenario = plain(dict(env.unwrapped.config))
        else:
            modes = MODES
            constants = _constants(env)

            def labels_of(obs: np.ndarray) -> list[float]:
                return [expert_throttle(obs, m, config.rule, constants) for m in range(len(MODES))]

            scenario = {k: v for k, v in env.unwrapped.config.items() if k in _scenario_keys()}
        rows, ep_mode, ep_outcome, ep_seed = roll_out_modes(env, seed, rng, config, len(modes), labels_of, progress)
        obs_dim = env.observation_space.shape[0]
    finally:
        env.close()
    if not family:
        _add_synthetic(rows, config, scenario, constants, rng)
    arrays = {
        "obs": np.asarray(rows["obs"], dtype=np.float32).reshape(-1, obs_dim),
        "mode": np.asarray(rows["mode"], dtype=np.int8),
        "action": np.asarray(rows["action"], dtype=np.float32),
        "actions_all": np.asarray(rows["actions_all"], dtype=np.float32).reshape(-1, len(modes)),
        "executed": np.asarray(rows["executed"], dtype=np.float32),
        "behaviour_mode": np.asarray(rows["behaviour_mode"], dtype=np.int8),
        "episode": np.asarray(rows["episode"], dtype=np.int32),
        "step": np.asarray(rows["step"], dtype=np.int16),
        "episode_mode": np.asarray(ep_mode, dtype=np.int8),
        "episode_outcome": np.asarray(ep_outcome, dtype=np.int8),
        "episode_seed": np.asarray(ep_seed, dtype=np.uint64),
    }
    train, val = split_episodes(config.episodes, config.val_fraction, seed, n_modes=len(modes))
    meta = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "env_id": env_id,
        "env_config": scenario,
        "seed": seed,
        "data_config": asdict(config),
        "modes": list(modes),
        "code_version": code_version(),
        "samples": int(arrays["obs"].shape[0]),
        "episode_samples": int(np.sum(arrays["episode"] >= 0)),
        "synthetic_samples": int(np.sum(arrays["episode"] < 0)),
        "samples_per_mode": {m: int(np.sum(arrays["mode"] == k)) for k, m in enumerate(modes)},
        "episodes": config.episodes,
        "rollout_outcomes": {o: int(np.sum(arrays["episode_outcome"] == k)) for k, o in enumerate(OUTCOMES)},
        "split": {"by": "episode", "train_episodes": train, "val_episodes": val},
    }
    return Dataset(arrays, meta)


def _is_family(env: Any) -> bool:
    from nearaccident.family.env import FamilyEnv

    return isinstance(env.unwrapped, FamilyEnv)


def data_key(env_id: str, seed: int, config: DataConfig | FamilyDataConfig) -> dict[str, Any]:
    """What a dataset of ``env_id`` depends on: the cache key document of :mod:`nearaccident.cache`.

    The env's full config (and, for a scenario file, that file's SHA-256), the seed, the
    collection config, the sources of the modules that simulate and label the env (the
    env class's module and what it imports from this package, the experts, this module:
    :func:`nearaccident.cache.code_closure`) and the numeric libraries' versions.
    """
    import gymnasium as gym

    from nearaccident.cache import code_closure, library_versions, source_digest

    spec = gym.spec(env_id)
    scenario_file = (spec.kwargs or {}).get("scenario")
    if scenario_file is None:
        from nearaccident import env

        env_config = env.scenario_config(env_id)
        roots = ["nearaccident.env", "nearaccident.experts"]
    else:
        from nearaccident.family import config as family_config

        env_config = family_config.env_config(env_id)
        roots = ["nearaccident.family.env", "nearaccident.family.experts"]
    key = {
        "env_id": env_id,
        "env_config": plain(env_config),
        "seed": seed,
        "data": plain(asdict(config)),
        "code": source_digest(*code_closure(*roots), sys.modules[__name__]),
        "libraries": library_versions("numpy", "highway-env", "gymnasium"),
    }
    if scenario_file is not None:
        key["scenario_file"] = hashlib.sha256(Path(scenario_file).read_bytes()).hexdigest()
    return key


def _add_synthetic(
    rows: dict[str, list], config: DataConfig, scenario: dict[str, Any], constants: Any, rng: np.random.Generator
) -> None:
    """Append ``config.synthetic_states`` uniformly drawn, expert-labelled states (episode -1).

    The state box is the env config ``scenario``'s (see :class:`DataConfig`).
    """
    from nearaccident.env import POS_SCALE, VEL_SCALE

    n = config.synthetic_states
    if n <= 0:
        return
    lo_v, hi_v = scenario["ego_speed_range"]
    s_lo, s_hi = scenario["ado_speed_range"]
    crossing, success = scenario["crossing_pos"], scenario["success_pos"]
    states = np.column_stack(
        [
            rng.uniform(scenario["ego_start_pos"], success, n) / POS_SCALE,
            rng.uniform(lo_v, hi_v, n) / VEL_SCALE,
            rng.uniform(crossing - 30.0, scenario["ado_pos_range"][1], n) / POS_SCALE,
            rng.uniform(s_lo, s_hi, n) / VEL_SCALE,
        ]
    ).astype(np.float32)
    for j, obs in enumerate(states):
        mode = j % len(MODES)
        labels = [expert_throttle(obs, m, config.rule, constants) for m in range(len(MODES))]
        for key, value in zip(_SAMPLE_ARRAYS, (obs, mode, labels[mode], labels, labels[mode], -1, -1, -1), strict=True):
            rows[key].append(value)


def _scenario_keys() -> set[str]:
    from nearaccident.env import SCENARIO_DEFAULTS

    return set(SCENARIO_DEFAULTS)


def _constants(env: Any) -> Any:
    from nearaccident.experts import ScenarioConstants

    return ScenarioConstants.from_config(env.unwrapped.config)


def expert_success(
    env_id: str,
    seed: int,
    episodes: int,
    rule: str = "ttc",
    modes: Sequence[str] = MODES,
    *,
    env_config: dict[str, Any] | None = None,
) -> dict[str, dict[str, int]]:
    """Outcome counts of the noise-free experts on the data episodes' start states.

    Episode ``i`` is driven by mode ``modes[i % len(modes)]``, from the same reset seed
    as data episode ``i``, so these are the demonstrators' own success rates.
    ``env_config`` overrides the env's config, as in :func:`collect`.
    """
    env = envs.make(env_id, **({"config": env_config} if env_config else {}))
    constants = _constants(env)
    counts = {m: dict.fromkeys(OUTCOMES, 0) for m in modes}
    try:
        for i in range(episodes):
            mode = modes[i % len(modes)]
            obs, info = env.reset(seed=episode_seed(seed, i))
            done = False
            while not done:
                u = expert_throttle(obs, mode, rule, constants)
                obs, _, terminated, truncated, info = env.step(np.array([u], dtype=np.float32))
                done = terminated or truncated
            counts[mode][info["outcome"]] += 1
    finally:
        env.close()
    return counts


def save(dataset: Dataset, directory: str | Path, name: str = "expert_data") -> Path:
    """Write ``NAME.npz`` and ``NAME.json`` into ``directory``; returns the npz path."""
    import io

    directory = Path(directory)
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **dataset.arrays)
    path = atomic_write_bytes(directory / f"{name}.npz", buffer.getvalue())
    atomic_write_json(directory / f"{name}.json", dataset.meta)
    return path


def load(directory: str | Path, name: str = "expert_data") -> Dataset:
    """Read a dataset written by :func:`save` (never unpickles).

    Raises:
        ModelFileError: missing, corrupt or foreign files, or a format version this code cannot read.
    """
    directory = Path(directory)
    npz, meta_path = directory / f"{name}.npz", directory / f"{name}.json"
    try:
        meta = json.loads(meta_path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ModelFileError(f"cannot read dataset metadata {meta_path}: {exc}") from exc
    if meta.get("format") != FORMAT or meta.get("format_version") != FORMAT_VERSION:
        raise ModelFileError(
            f"{meta_path} is format {meta.get('format')!r} v{meta.get('format_version')!r}; "
            f"expected {FORMAT!r} v{FORMAT_VERSION}"
        )
    try:
        with np.load(npz, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
    except (OSError, ValueError) as exc:
        raise ModelFileError(f"cannot read dataset {npz} (corrupt, or contains pickled objects): {exc}") from exc
    missing = sorted(set(_SAMPLE_ARRAYS) - set(arrays))
    if missing:
        raise ModelFileError(f"dataset {npz} lacks arrays {missing}")
    return Dataset(arrays, meta)
