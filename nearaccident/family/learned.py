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
CoIL / BC (:mod:`nearaccident.coil`) -> PPO (:func:`nearaccident.training.train_ppo`).
The data and each net come from the content-addressed cache (:mod:`nearaccident.cache`),
so the ``coil-*``, ``bc``, ``hrl`` and ``hrl-1`` cells of one (scenario, seed) collect the
data once and train CoIL once. Model files are weights-only, as the seed's.

Budgets (per scenario and seed; ``standard`` is what the family's results use):

| budget | expert episodes | CoIL max epochs | PPO episodes (``hrl``, ``hrl-1``) | flat ``ppo`` episodes |
|---|---|---|---|---|
| smoke | 6 | 2 | 6 | 12 |
| quick | 60 | 10 | 150 | 210 |
| standard | 200 | 20 | 600 | 800 |
| paper | 600 | 30 | 3000 | 3600 |

Seeding: data episode ``i`` of run seed ``s`` resets with ``SeedSequence((s, 0xDA7A, i))``,
PPO's env and torch with :func:`nearaccident.training.ppo_seed`; the runner evaluates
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

PPO = PPOConfig(learning_rate=3e-4, ent_coef=0.01, n_steps=100, batch_size=50)
"""The family's PPO (high level and flat): the seed's, with a larger step size, a small
entropy bonus (two actions; rewards are seconds) and an update every 100 decisions."""

_DATA_EPISODES = {"smoke": 6, "quick": 60, "standard": 200, "paper": 600}
_COIL_EPOCHS = {"smoke": 2, "quick": 10, "standard": 20, "paper": 30}
_PPO_EPISODES = {"smoke": 6, "quick": 150, "standard": 600, "paper": 3000}


@dataclass(frozen=True)
class FamilyRecipe:
    """Everything one family training run uses.

    Attributes:
        agent: registered agent name.
        data: expert data collection (unused by ``ppo``).
        coil: CoIL / BC training.
        ppo: the high-level (or flat) PPO (``episodes`` 0: none).
        interval: env steps per mode decision (hierarchies).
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


def interval_steps(env_id: str) -> int:
    """Env steps in :data:`HIGH_LEVEL_PERIOD_S` on ``env_id`` (5 at 10 Hz)."""
    from nearaccident.family.config import env_config

    return max(1, round(HIGH_LEVEL_PERIOD_S * env_config(env_id)["policy_frequency"]))


def recipe(agent: str, budget: str, env_id: str) -> FamilyRecipe:
    """The recipe of ``agent`` at ``budget`` on the family scenario ``env_id`` (see the module table).

    Raises:
        ConfigError: unknown budget or agent.
    """
    if budget not in BUDGETS:
        raise ConfigError(f"unknown budget {budget!r}; use one of {BUDGETS}")
    data = FamilyDataConfig(episodes=_DATA_EPISODES[budget])
    coil = CoILConfig(max_epochs=_COIL_EPOCHS[budget])
    ppo = replace(PPO, episodes=_PPO_EPISODES[budget])
    if agent in ("hrl", "hrl-1"):
        return FamilyRecipe(agent, data, coil, ppo, interval=interval_steps(env_id) if agent == "hrl" else 1)
    if agent == "bc" or agent in ("coil-timid", "coil-aggressive"):
        return FamilyRecipe(agent, data, coil, replace(ppo, episodes=0))
    if agent == "ppo":
        return FamilyRecipe(agent, replace(data, episodes=0), coil, replace(ppo, episodes=data.episodes + ppo.episodes))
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
    elif agent in ("hrl", "hrl-1"):
        net = stage(len(MODES), "coil")
        t0 = time.perf_counter()
        env = ModeSelectionEnv(envs.make(env_id), net.numpy_policy(), r.interval, MODES)
        model, rows = train_ppo(env, r.ppo, seed, 0, progress, "ppo (modes)", MODES, normalize_obs=r.normalize_obs)
        extra = {"interval": r.interval, "low_level": "coil", "agent": agent, "modes": list(MODES)}
        save_policy(out, model, r.ppo.policy_config(), vec_normalize=model.get_vec_normalize_env(), extra=extra)
        write_csv(out / "training_curve.csv", rows)
        timings["ppo_s"] = time.perf_counter() - t0
    else:  # ppo
        t0 = time.perf_counter()
        model, rows = train_ppo(
            envs.make(env_id), r.ppo, seed, 0, progress, "ppo (throttle)", normalize_obs=r.normalize_obs
        )
        save_policy(
            out, model, r.ppo.policy_config(), vec_normalize=model.get_vec_normalize_env(), extra={"agent": agent}
        )
        write_csv(out / "training_curve.csv", rows)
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
