"""The seed report's and H-ReIL's learned agents on the scenario family: recipes, trainers, registration.

Registered for every family env ID (:data:`nearaccident.family.FAMILY_ENV_IDS`: a new
scenario file gets them with no code), trained by the runner like the seed scenario's:

| agent | what |
|---|---|
| ``coil-timid``, ``coil-aggressive`` | the scenario's CoIL net (one branch per family mode, 35-value stacked-frame input) held in one mode |
| ``bc`` | H-ReIL's IL baseline: the same net with one branch, cloned on the mixed-mode labels, no mode input |
| ``hrl`` | SB3 PPO picks the mode every 0.5 s (H-ReIL's interval: ``round(0.5 * policy_frequency)`` steps), the frozen CoIL net drives |
| ``hrl-1`` | the same, a mode every step (0.1 s, the seed report's interval) |
| ``ppo`` | flat SB3 PPO on the throttle, with the hierarchy's whole budget (data + PPO episodes) |

The recipe, top to bottom: expert data (:mod:`nearaccident.family.learned_data`) ->
CoIL / BC (:mod:`nearaccident.coil`) -> PPO (:func:`nearaccident.training.train_ppo`, on
observations normalised by running statistics), keeping the checkpoint whose
deterministic policy scores best on the selection episodes of the training seed
(``selection.csv``; every 60 training episodes and at the end).
The data and each net come from the content-addressed cache (:mod:`nearaccident.cache`),
so the ``coil-*``, ``bc``, ``hrl`` and ``hrl-1`` cells of one (scenario, seed) collect the
data once and train CoIL once. Model files are weights-only, as the seed's.

Budgets (per scenario and seed; ``standard`` is what the family's results use):

| budget | expert episodes | CoIL max epochs | PPO episodes (``hrl``, ``hrl-1``) | flat ``ppo`` episodes | selection episodes |
|---|---|---|---|---|---|
| smoke | 6 | 2 | 6 | 12 | 3 |
| quick | 60 | 10 | 150 | 210 | 20 |
| standard | 200 | 20 | 600 | 800 | 40 |
| paper | 600 | 30 | 3000 | 3600 | 100 |

Seeding: data episode ``i`` of run seed ``s`` resets with ``SeedSequence((s, 0xDA7A, i))``,
PPO's env and torch with :func:`nearaccident.training.ppo_seed`, selection episodes with
:func:`select_seed`; the runner evaluates
cell seed ``s`` on ``SeedSequence((s + 10000, j))`` (tests/nearaccident/test_family_learned.py
checks that the sets are disjoint).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from benchmarks.agents import BUDGETS, register
from benchmarks.errors import ConfigError
from benchmarks.progress import Progress, null_progress
from nearaccident.coil import CoILConfig
from nearaccident.family import FAMILY_ENV_IDS
from nearaccident.family.experts import MODES
from nearaccident.family.learned_data import FamilyDataConfig
from nearaccident.training import PPOConfig

AGENTS: tuple[str, ...] = ("coil-timid", "coil-aggressive", "bc", "hrl", "hrl-1", "ppo")
"""The family's learned agents."""

HIGH_LEVEL_PERIOD_S = 0.5
"""``hrl``'s decision period [s] (H-ReIL's)."""

PPO = PPOConfig(learning_rate=1e-3, ent_coef=0.01, n_steps=100, batch_size=50, n_epochs=20)
"""The family's PPO (high level and flat): the seed's, with a larger step size, 20 passes
per rollout, a small entropy bonus (two actions; rewards are seconds) and an update
every 100 decisions. Chosen on run seed 99 (evaluation run seed 20099, never a reported
one): with lr 3e-4, or with no entropy bonus, the high level ended all-aggressive."""

SELECT_STREAM = 0x5E1E
"""Seed tag of the checkpoint-selection episodes: ``SeedSequence((seed, SELECT_STREAM, i))``."""

_DATA_EPISODES = {"smoke": 6, "quick": 60, "standard": 200, "paper": 600}
_COIL_EPOCHS = {"smoke": 2, "quick": 10, "standard": 20, "paper": 30}
_PPO_EPISODES = {"smoke": 6, "quick": 150, "standard": 600, "paper": 3000}
_SELECT_EPISODES = {"smoke": 3, "quick": 20, "standard": 40, "paper": 100}


@dataclass(frozen=True)
class FamilyRecipe:
    """Everything one family training run uses.

    Attributes:
        agent: registered agent name.
        data: expert data collection (unused by ``ppo``).
        coil: CoIL / BC training.
        ppo: the high-level (or flat) PPO (``episodes`` 0: none).
        interval: env steps per mode decision (hierarchies).
        select_every: PPO agents: training episodes between checkpoint selections.
        select_episodes: PPO agents: selection episodes per checkpoint (see :func:`_selection_callback`).
        normalize_obs: PPO sees observations normalised by running statistics (SB3's
            ``VecNormalize``, stored with the policy): the braking cue is a 0.1-0.3
            difference between frames of values scaled to about 1.
    """

    agent: str
    data: FamilyDataConfig = field(default_factory=FamilyDataConfig)
    coil: CoILConfig = field(default_factory=lambda: CoILConfig(max_epochs=20))
    ppo: PPOConfig = PPO
    interval: int = 1
    normalize_obs: bool = True
    select_every: int = 60
    select_episodes: int = 40


def select_seed(seed: int, i: int) -> int:
    """Reset seed of checkpoint-selection episode ``i`` of a run seeded ``seed`` (never an evaluation episode's)."""
    import numpy as np

    return int(np.random.SeedSequence((seed, SELECT_STREAM, i)).generate_state(1)[0])


def _selection_callback(make_env: Callable[[], Any], seed: int, every: int, episodes: int) -> Any:
    """An SB3 callback that keeps the best deterministic policy seen (see :class:`FamilyRecipe`).

    Every ``every`` training episodes (at the end of a rollout) and at the end of
    training, the current policy drives ``episodes`` selection episodes (reset seeds
    :func:`select_seed`, drawn from the training seed, disjoint from evaluation's),
    deterministically; the policy weights and observation statistics with the best mean
    return are restored when training ends. PPO's deterministic policy swings between
    updates (a 1,200-episode run on run seed 99 ended all-aggressive after passing a
    good switcher), so the last update is not the run's result.
    """
    import copy

    import numpy as np
    from stable_baselines3.common.callbacks import BaseCallback

    class Select(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.env = make_env()
            self.best: tuple[float, Any, Any] | None = None
            self.episodes_seen = self.last = 0
            self.history: list[dict[str, float]] = []

        def _on_step(self) -> bool:
            self.episodes_seen += int(np.sum(self.locals["dones"]))
            return True

        def _on_rollout_end(self) -> None:
            if self.episodes_seen - self.last >= every:
                self._validate()

        def _on_training_end(self) -> None:
            self._validate()
            _, state, rms = self.best
            self.model.policy.load_state_dict(state)
            vec = self.model.get_vec_normalize_env()
            if vec is not None:
                vec.obs_rms = rms
            self.env.close()

        def _validate(self) -> None:
            self.last = self.episodes_seen
            vec = self.model.get_vec_normalize_env()
            total = 0.0
            for i in range(episodes):
                obs, _ = self.env.reset(seed=select_seed(seed, i))
                done = False
                while not done:
                    x = vec.normalize_obs(obs) if vec is not None else obs
                    action, _ = self.model.policy.predict(x, deterministic=True)
                    obs, reward, terminated, truncated, _ = self.env.step(action)
                    total += float(reward)
                    done = terminated or truncated
            mean = total / episodes
            self.history.append({"training_episodes": self.episodes_seen, "selection_return": mean})
            if self.best is None or mean > self.best[0]:
                state = copy.deepcopy(self.model.policy.state_dict())
                self.best = (mean, state, copy.deepcopy(vec.obs_rms) if vec is not None else None)

    return Select()


def interval_steps(env_id: str) -> int:
    """Env steps in :data:`HIGH_LEVEL_PERIOD_S` on ``env_id`` (5 at 10 Hz)."""
    from nearaccident.family.config import env_config

    return max(1, round(HIGH_LEVEL_PERIOD_S * env_config(env_id)["policy_frequency"]))


def recipe(agent: str, budget: str, env_id: str) -> FamilyRecipe:
    """The recipe of ``agent`` at ``budget`` on the family scenario ``env_id`` (see the module table).

    Raises:
        ConfigError: unknown budget or agent.
    """
    if budget not in _DATA_EPISODES:
        raise ConfigError(
            f"unknown budget {budget!r} for near-accident agents; use one of {sorted(_DATA_EPISODES)} "
            f"({'general is the racing generalisation tier' if budget in BUDGETS else f'tiers: {BUDGETS}'})"
        )
    data = FamilyDataConfig(episodes=_DATA_EPISODES[budget])
    coil = CoILConfig(max_epochs=_COIL_EPOCHS[budget])
    ppo = replace(PPO, episodes=_PPO_EPISODES[budget])
    select = {"select_episodes": _SELECT_EPISODES[budget]}
    if agent in ("hrl", "hrl-1"):
        interval = interval_steps(env_id) if agent == "hrl" else 1
        return FamilyRecipe(agent, data, coil, ppo, interval=interval, **select)
    if agent == "bc" or agent in ("coil-timid", "coil-aggressive"):
        return FamilyRecipe(agent, data, coil, replace(ppo, episodes=0))
    if agent == "ppo":
        total = data.episodes + ppo.episodes
        return FamilyRecipe(agent, replace(data, episodes=0), coil, replace(ppo, episodes=total), **select)
    raise ConfigError(f"no family training recipe for agent {agent!r}; the family's learned agents are {AGENTS}")


def train_agent(
    agent: str,
    env_id: str,
    seed: int,
    budget: str,
    out_dir: str | Path,
    progress: Progress | None = None,
    *,
    cache_dir: str | Path | bool | None = None,
) -> dict[str, Any]:
    """Run ``agent``'s family recipe at ``budget`` into ``out_dir`` (files as :mod:`nearaccident.training`'s).

    Args:
        agent: one of :data:`AGENTS`.
        env_id: a family env ID.
        seed: the run seed (data, CoIL and PPO streams derive from it).
        budget: smoke | quick | standard | paper.
        out_dir: model directory.
        progress: optional ``progress(done, total, phase)``.
        cache_dir: shared-artefact cache root; ``None``: :mod:`nearaccident.cache`'s default; ``False``: none.

    Returns:
        Seconds per phase and the cache's built/reused per stage (also ``timings.json``).
    """
    import torch

    from benchmarks import envs
    from benchmarks.io import atomic_write_json, write_csv
    from benchmarks.learners.sb3 import save_policy
    from nearaccident.cache import resolve
    from nearaccident.family import learned_data
    from nearaccident.hierarchy import ModeSelectionEnv
    from nearaccident.training import stage_data_and_coil, train_ppo, write_config

    if env_id not in FAMILY_ENV_IDS:
        raise ConfigError(f"{env_id!r} is not a family scenario; the family is {FAMILY_ENV_IDS}")
    progress = progress or null_progress
    r = recipe(agent, budget, env_id)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    # --- seeding: every stream below derives from `seed`
    torch.manual_seed(seed)
    torch.set_num_threads(1)
    cache = resolve(cache_dir)
    write_config(out, env_id, seed, budget, r)
    timings: dict[str, Any] = {}
    t_start = time.perf_counter()

    def stage(n_modes: int, name: str) -> Any:
        return stage_data_and_coil(
            env_id,
            seed,
            r,
            out,
            progress,
            timings,
            cache,
            n_modes=n_modes,
            name=name,
            collect=lambda: learned_data.collect(env_id, seed, r.data, progress=progress),
            data_key_doc=learned_data.data_key(env_id, seed, r.data),
            modes=MODES,
        )

    if agent == "bc":
        stage(1, "bc")
    elif agent.startswith("coil-"):
        stage(len(MODES), "coil")
    elif agent in ("hrl", "hrl-1", "ppo"):
        if agent == "ppo":
            low = None
            phase, extra, modes = "ppo (throttle)", {"agent": agent}, None
        else:
            low = stage(len(MODES), "coil").numpy_policy()
            phase, modes = "ppo (modes)", MODES
            extra = {"interval": r.interval, "low_level": "coil", "agent": agent, "modes": list(MODES)}

        def make_env() -> Any:
            env = envs.make(env_id)
            return env if low is None else ModeSelectionEnv(env, low, r.interval, MODES)

        t0 = time.perf_counter()
        select = _selection_callback(make_env, seed, r.select_every, r.select_episodes)
        model, rows = train_ppo(
            make_env(), r.ppo, seed, 0, progress, phase, modes, normalize_obs=r.normalize_obs, callbacks=[select]
        )
        save_policy(out, model, r.ppo.policy_config(), vec_normalize=model.get_vec_normalize_env(), extra=extra)
        write_csv(out / "training_curve.csv", rows)
        write_csv(out / "selection.csv", select.history)
        timings["ppo_s"] = time.perf_counter() - t0
    timings["total_s"] = time.perf_counter() - t_start
    atomic_write_json(out / "timings.json", timings)
    return timings


def trainer(agent: str) -> Callable[..., dict[str, Any]]:
    """The registry trainer ``train(env_id, seed, budget, out_dir, progress=None, cache_dir=None)`` of ``agent``."""

    def train(
        env_id: str,
        seed: int,
        budget: str,
        out_dir: str | Path,
        progress: Progress | None = None,
        cache_dir: str | Path | None = None,
    ) -> dict[str, Any]:
        return train_agent(agent, env_id, seed, budget, out_dir, progress, cache_dir=cache_dir)

    train.__name__ = "train_family_" + agent.replace("-", "_")
    train.__doc__ = f"Train the family's ``{agent}`` (see :mod:`nearaccident.family.learned`)."
    return train


# ---------------------------------------------------------------- factories
def coil_factory(mode: str) -> Callable[[Path], Any]:
    """Factory of the family's ``coil-<mode>``: the CoIL net of ``model_dir`` held in ``mode``."""

    def make(model_dir: Path) -> Any:
        from nearaccident.coil import CoILAgent

        return CoILAgent(model_dir, mode)

    make.__doc__ = f"Family CoIL network held in {mode} mode (reads coil.* from a coil-* or hrl model dir)."
    return make


def make_bc(model_dir: Path) -> Any:
    """BC: one net cloned on the mixed-mode family data, no mode input (H-ReIL's IL)."""
    from nearaccident.coil import CoILAgent

    return CoILAgent(model_dir, None, name="bc")


def make_hrl(model_dir: Path) -> Any:
    """Hierarchy: SB3 PPO picks timid/aggressive, the frozen family CoIL net drives."""
    from nearaccident.hierarchy import load_hrl

    return load_hrl(model_dir)


def make_ppo(model_dir: Path) -> Any:
    """Flat SB3 PPO on the throttle."""
    from benchmarks.learners.sb3 import load_policy

    return load_policy(model_dir)


DESCRIPTIONS = {
    "coil-timid": "family CoIL net (stacked frames) held in timid mode",
    "coil-aggressive": "family CoIL net (stacked frames) held in aggressive mode",
    "bc": "H-ReIL IL: one net cloned on the mixed-mode family data, no mode input",
    "hrl": "H-ReIL: PPO picks the mode every 0.5 s, the frozen family CoIL net drives",
    "hrl-1": "hrl with the seed report's interval: a mode every step (0.1 s)",
    "ppo": "flat PPO on the throttle, the hierarchy's whole budget",
}
FACTORIES: dict[str, Callable[[Path], Any]] = {
    "coil-timid": coil_factory("timid"),
    "coil-aggressive": coil_factory("aggressive"),
    "bc": make_bc,
    "hrl": make_hrl,
    "hrl-1": make_hrl,
    "ppo": make_ppo,
}
TRAINERS = {name: trainer(name) for name in AGENTS}

for _env_id in FAMILY_ENV_IDS:
    for _name in AGENTS:
        register(_name, FACTORIES[_name], envs=_env_id, train=TRAINERS[_name], description=DESCRIPTIONS[_name])
