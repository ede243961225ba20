"""The near-accident training recipes, top to bottom: data -> CoIL -> PPO, per agent, scenario and budget.

One recipe table (:data:`RECIPES`) serves every near-accident env ID: the seed scenario
(``nearaccident/Intersection-v0``) and every scenario file of the family. Every learned
agent's trainer is ``train(env_id, seed, budget, out_dir, progress=None)`` and writes
into ``out_dir``:

| file | what |
|---|---|
| ``config.yaml`` | the full recipe actually used (agent, env, seed, budget, every hyperparameter) |
| ``expert_data.npz`` / ``.json`` | the demonstrations (:mod:`nearaccident.data`) |
| ``coil.safetensors`` / ``.json`` | CoIL (or ``bc``) weights, weights-only |
| ``coil_loss.csv`` | CoIL train and validation loss per epoch |
| ``policy.safetensors`` / ``.json`` | the SB3 PPO policy, weights-only (:mod:`benchmarks.learners.sb3`) |
| ``training_curve.csv`` | one row per PPO training episode: return, ``mean_return`` (over the last 20 episodes), length, outcome, mode shares |
| ``selection.csv`` | family PPO agents: the checkpoint-selection returns |
| ``timings.json`` | seconds per phase |

The agents (:data:`RECIPES`):

| agent | what | scenarios |
|---|---|---|
| ``coil-<mode>`` | the scenario's CoIL net (one branch per mode) held in one mode | all |
| ``bc`` | H-ReIL's IL baseline: the same net with one branch, cloned on the mixed-mode labels, no mode input | all |
| ``hrl`` | SB3 PPO picks the mode every 0.5 s (H-ReIL's interval: ``round(0.5 * policy_frequency)`` steps, 5 at 10 Hz), the frozen CoIL net drives | all |
| ``hrl-1`` | ``hrl`` with a mode every step (0.1 s, the seed report's system) | all |
| ``hrl-scratch`` | ``hrl-1`` whose low level is learned by RL without demonstrations | seed |
| ``ppo`` | flat SB3 PPO on the throttle, with the hierarchy's whole budget (data + PPO episodes) | all |

Budgets (:data:`BUDGET_TABLE`; ``smoke`` takes seconds, for tests; ``standard`` is the
seed report's and the family's results'), per scenario kind:

| kind | budget | expert episodes | CoIL max epochs | PPO episodes (hierarchies) | flat ppo episodes | selection episodes |
|---|---|---|---|---|---|---|
| seed | smoke | 12 | 2 | 8 | 20 | - |
| seed | quick | 150 | 8 | 200 | 350 | - |
| seed | standard | 600 | 15 | 500 | 1100 | - |
| seed | paper | 600 | 15 | 2000 | 2600 | - |
| family | smoke | 6 | 2 | 6 | 12 | 3 |
| family | quick | 60 | 10 | 150 | 210 | 20 |
| family | standard | 200 | 20 | 600 | 800 | 40 |
| family | paper | 600 | 30 | 3000 | 3600 | 100 |

``hrl-scratch`` spends the expert episodes on RL for its low level. On the family, PPO
(:data:`FAMILY_PPO`) sees observations normalised by running statistics and keeps the
checkpoint whose deterministic policy scores best on the selection episodes of the
training seed (``selection.csv``; every 60 training episodes and at the end).

Shared artefacts are built once: the expert data of one (env config, seed, budget) and
the CoIL (or BC) net trained on it come from a content-addressed cache
(:mod:`nearaccident.cache`), so the ``coil-*``, ``bc`` and hierarchy runs of a
seed collect the data once and train CoIL once. A cached artefact is the one the
recipe would compute (same bytes of every weight; tests/nearaccident/test_cache.py).
``timings.json`` says ``built`` or ``reused`` per cached stage.

Seeding: data episode ``i`` of run seed ``s`` resets with ``SeedSequence((s, 0xDA7A, i))``,
PPO's env and torch with :func:`ppo_seed`, selection episodes with :func:`select_seed`; the
runner evaluates cell seed ``s`` on ``SeedSequence((s + 10000, j))``
(tests/nearaccident/test_family_learned.py checks that the sets are disjoint).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.agents import BUDGETS
from benchmarks.errors import ConfigError
from benchmarks.progress import Progress, null_progress
from nearaccident.cache import ArtefactCache, plain
from nearaccident.cache import resolve as resolve_cache
from nearaccident.coil import CoILConfig
from nearaccident.data import DataConfig, FamilyDataConfig

PPO_STREAM = 0x9090  # seed tag of PPO's env/torch seeding: SeedSequence((seed, PPO_STREAM, k))
CURVE_WINDOW = 20  # training episodes averaged into the curve's mean_return


@dataclass(frozen=True)
class PPOConfig:
    """SB3 PPO hyperparameters (the seed report's, with GAE really used).

    Attributes:
        episodes: training episodes; learning stops after this many.
        learning_rate: Adam step size.
        gamma: discount.
        gae_lambda: GAE lambda (SB3 uses it; the seed's code ignored it).
        clip_range: PPO ratio clip.
        ent_coef: entropy bonus coefficient.
        vf_coef: value loss coefficient.
        max_grad_norm: gradient clipping norm.
        n_steps: env steps per update ("updates every 200 steps").
        batch_size: minibatch size.
        n_epochs: passes over each rollout.
        backbone: hidden sizes of the actor-critic's *shared* backbone.
        activation: backbone activation.
    """

    episodes: int = 500
    learning_rate: float = 1e-4
    gamma: float = 0.99
    gae_lambda: float = 0.95
    clip_range: float = 0.2
    ent_coef: float = 0.1
    vf_coef: float = 0.5
    max_grad_norm: float = 0.5
    n_steps: int = 200
    batch_size: int = 50
    n_epochs: int = 10
    backbone: tuple[int, ...] = (64, 64)
    activation: str = "tanh"

    def policy_config(self) -> dict[str, Any]:
        """Plain SB3 policy config: one MLP backbone shared by actor and critic, linear heads."""
        return {
            "features_extractor": {
                "name": "shared_mlp",
                "kwargs": {"hidden": list(self.backbone), "activation": self.activation},
            },
            "share_features_extractor": True,
            "net_arch": {"pi": [], "vf": []},
        }


FAMILY_PPO = PPOConfig(learning_rate=1e-3, ent_coef=0.01, n_steps=100, batch_size=50, n_epochs=20)
"""The family's PPO (high level and flat): the seed's, with a larger step size, 20 passes
per rollout, a small entropy bonus (two actions; rewards are seconds) and an update
every 100 decisions. Chosen on run seed 99 (evaluation run seed 20099, never a reported
one): with lr 3e-4, or with no entropy bonus, the high level ended all-aggressive."""

HIGH_LEVEL_PERIOD_S = 0.5
"""``hrl``'s decision period [s] (H-ReIL's), on every near-accident env: ``round(0.5 * policy_frequency)`` steps."""

SELECT_STREAM = 0x5E1E
"""Seed tag of the checkpoint-selection episodes: ``SeedSequence((seed, SELECT_STREAM, i))``."""


@dataclass(frozen=True)
class Recipe:
    """Everything one training run uses.

    Attributes:
        agent: registered agent name.
        data: expert data collection (unused by ``ppo``; RL episodes for ``hrl-scratch``'s low level).
        coil: CoIL / BC training.
        ppo: the high-level (or flat) PPO (``episodes`` 0: none).
        interval: env steps per mode decision (hierarchies).
        low_level_ppo: ``hrl-scratch``: PPO of the RL low level (its ``episodes`` = ``data.episodes``).
        margin_penalty: ``hrl-scratch``: per-step penalty for breaking the mode's TTC margin.
        normalize_obs: family: PPO sees observations normalised by running statistics (SB3's
            ``VecNormalize``, stored with the policy): the braking cue is a 0.1-0.3
            difference between frames of values scaled to about 1.
        select_every: family PPO agents: training episodes between checkpoint selections.
        select_episodes: family PPO agents: selection episodes per checkpoint (see :func:`_selection_callback`).
    """

    agent: str
    data: DataConfig | FamilyDataConfig = field(default_factory=DataConfig)
    coil: CoILConfig = field(default_factory=CoILConfig)
    ppo: PPOConfig = field(default_factory=PPOConfig)
    interval: int = 1
    low_level_ppo: PPOConfig | None = None
    margin_penalty: float = 0.5
    normalize_obs: bool = True
    select_every: int = 60
    select_episodes: int = 40


@dataclass(frozen=True)
class Kind:
    """What a recipe takes from its scenario kind (the seed scenario, or a family scenario file).

    Attributes:
        name: ``"seed"`` or ``"family"``.
        data: the demonstrations' config class.
        ppo: the PPO hyperparameters (episodes set by the budget).
        modes: the CoIL branches' mode names, stored in the model files (``None``: the seed's default).
        n_modes: CoIL branches.
        recipe_fields: the :class:`Recipe` fields this kind uses (what ``config.yaml`` records).
    """

    name: str
    data: type
    ppo: PPOConfig
    modes: tuple[str, ...] | None
    n_modes: int
    recipe_fields: tuple[str, ...]


_COMMON_FIELDS = ("agent", "data", "coil", "ppo", "interval")
KINDS = {
    "seed": Kind("seed", DataConfig, PPOConfig(), None, 3, (*_COMMON_FIELDS, "low_level_ppo", "margin_penalty")),
    "family": Kind(
        "family",
        FamilyDataConfig,
        FAMILY_PPO,
        ("timid", "aggressive"),
        2,
        (*_COMMON_FIELDS, "normalize_obs", "select_every", "select_episodes"),
    ),
}

BUDGET_TABLE: dict[str, dict[str, tuple[int, int, int, int]]] = {
    # kind: {budget: (expert episodes, CoIL max epochs, PPO episodes, selection episodes)}
    "seed": {
        "smoke": (12, 2, 8, 0),
        "quick": (150, 8, 200, 0),
        "standard": (600, 15, 500, 0),
        "paper": (600, 15, 2000, 0),
    },
    "family": {
        "smoke": (6, 2, 6, 3),
        "quick": (60, 10, 150, 20),
        "standard": (200, 20, 600, 40),
        "paper": (600, 30, 3000, 100),
    },
}
"""The budgets of the module table, per scenario kind."""

PERIOD = "period"
"""An interval of :data:`HIGH_LEVEL_PERIOD_S` (in env steps of the scenario's policy frequency)."""

RECIPES: dict[str, tuple[str, dict[str, int | str]]] = {
    # agent: (what it trains, {scenario kind: env steps per mode decision})
    "bc": ("bc", {"seed": 1, "family": 1}),
    "coil-timid": ("coil", {"seed": 1, "family": 1}),
    "coil-normal": ("coil", {"seed": 1}),
    "coil-aggressive": ("coil", {"seed": 1, "family": 1}),
    "hrl": ("hierarchy", {"seed": PERIOD, "family": PERIOD}),
    "hrl-1": ("hierarchy", {"seed": 1, "family": 1}),
    "hrl-scratch": ("scratch", {"seed": 1}),
    "ppo": ("flat", {"seed": 1, "family": 1}),
}
"""The one recipe table: each learned agent's stages and, per scenario kind it serves, its interval."""


def scenario_kind(env_id: str) -> Kind:
    """The :class:`Kind` of ``env_id``: ``family`` for a scenario file's env ID, else ``seed``."""
    import gymnasium as gym

    import nearaccident  # noqa: F401  (registers the env IDs)

    spec = gym.registry.get(env_id)
    return KINDS["family" if spec is not None and (spec.kwargs or {}).get("scenario") else "seed"]


def agents_for(kind: str) -> tuple[str, ...]:
    """The learned agents of scenario kind ``kind``, in :data:`RECIPES` order."""
    return tuple(a for a, (_, intervals) in RECIPES.items() if kind in intervals)


def interval_steps(env_id: str) -> int:
    """Env steps in :data:`HIGH_LEVEL_PERIOD_S` on ``env_id`` (5 at 10 Hz)."""
    if scenario_kind(env_id).name == "family":
        from nearaccident.family.config import env_config as config_of
    else:
        from nearaccident.env import scenario_config as config_of

    frequency = config_of(env_id)["policy_frequency"]
    return max(1, round(HIGH_LEVEL_PERIOD_S * frequency))


def recipe(agent: str, budget: str, env_id: str = "nearaccident/Intersection-v0") -> Recipe:
    """The recipe of ``agent`` at ``budget`` on ``env_id`` (see the module tables).

    Raises:
        ConfigError: unknown budget, or an agent with no recipe for ``env_id``'s scenario kind.
    """
    kind = scenario_kind(env_id)
    budgets = BUDGET_TABLE[kind.name]
    if budget not in budgets:
        raise ConfigError(
            f"unknown budget {budget!r} for near-accident agents; use one of {sorted(budgets)} "
            f"({'general is the racing generalisation tier' if budget in BUDGETS else f'tiers: {BUDGETS}'})"
        )
    stage, intervals = RECIPES.get(agent, ("", {}))
    if kind.name not in intervals:
        raise ConfigError(
            f"no training recipe for agent {agent!r} on {env_id}; its learned agents are {agents_for(kind.name)}"
        )
    data_episodes, epochs, ppo_episodes, select_episodes = budgets[budget]
    data = kind.data(episodes=data_episodes)
    coil = CoILConfig(max_epochs=epochs)
    ppo = replace(kind.ppo, episodes=ppo_episodes)
    interval = interval_steps(env_id) if intervals[kind.name] == PERIOD else int(intervals[kind.name])
    select = {"select_episodes": select_episodes} if kind.name == "family" else {}
    if stage == "hierarchy":
        return Recipe(agent, data, coil, ppo, interval=interval, **select)
    if stage in ("bc", "coil"):
        return Recipe(agent, data, coil, replace(ppo, episodes=0))
    if stage == "flat":
        total = data.episodes + ppo.episodes
        return Recipe(agent, replace(data, episodes=0), coil, replace(ppo, episodes=total), **select)
    return Recipe(agent, data, coil, ppo, interval=interval, low_level_ppo=replace(ppo, episodes=data.episodes))


def select_seed(seed: int, i: int) -> int:
    """Reset seed of checkpoint-selection episode ``i`` of a run seeded ``seed`` (never an evaluation episode's)."""
    return int(np.random.SeedSequence((seed, SELECT_STREAM, i)).generate_state(1)[0])


def run_name(env_id: str, agent: str, seed: int) -> str:
    """Reproducible run name, e.g. ``nearaccident-Intersection-v0__hrl__s0``."""
    return f"{env_id.replace('/', '-')}__{agent}__s{seed}"


# ------------------------------------------------------------------ helpers
def write_config(out: Path, env_id: str, seed: int, budget: str, r: Recipe) -> None:
    """Write ``config.yaml``: the run name, env, seed, budget, code version and the recipe ``r``
    (the fields its scenario kind uses, :attr:`Kind.recipe_fields`)."""
    import yaml

    from benchmarks.io import atomic_write_text
    from benchmarks.learners.modelio import code_version

    fields = scenario_kind(env_id).recipe_fields
    doc = {
        "run": run_name(env_id, r.agent, seed),
        "env_id": env_id,
        "seed": seed,
        "budget": budget,
        "code_version": code_version(),
        "recipe": plain({k: v for k, v in asdict(r).items() if k in fields}),
    }
    atomic_write_text(out / "config.yaml", yaml.safe_dump(doc, sort_keys=False))


def stage_data_and_coil(
    env_id: str,
    seed: int,
    r: Recipe,
    out: Path,
    progress: Progress,
    timings: dict,
    cache: ArtefactCache | None,
    *,
    n_modes: int | None = None,
    name: str = "coil",
) -> Any:
    """Expert data (:func:`nearaccident.data.collect`), then the CoIL (``n_modes`` branches,
    default: the scenario's modes) or BC net, into ``out``; each from ``cache`` when it has them."""
    import shutil

    from benchmarks.io import write_csv
    from nearaccident import coil, data

    kind = scenario_kind(env_id)
    n_modes = kind.n_modes if n_modes is None else n_modes

    def collect() -> Any:
        return data.collect(env_id, seed, r.data, progress=progress)

    t0 = time.perf_counter()
    if cache is None:
        dataset = collect()
        data.save(dataset, out)
        data_key = None
    else:
        entry = cache.entry("expert_data", data.data_key(env_id, seed, r.data), lambda d: data.save(collect(), d))
        for suffix in (".npz", ".json"):
            shutil.copy2(entry.path / f"expert_data{suffix}", out / f"expert_data{suffix}")
        dataset = data.load(entry.path)
        data_key = entry.key
        timings["expert_data_cache"] = f"{'built' if entry.built else 'reused'} {entry.key}"
    timings["expert_data_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    files = (f"{name}.safetensors", f"{name}.json", f"{name}_loss.csv")

    def build(d: Path) -> Any:
        net, history = coil.train(dataset, r.coil, seed, n_modes=n_modes, progress=progress)
        coil.save(d, net, r.coil, name=name, modes=kind.modes)
        write_csv(d / f"{name}_loss.csv", history)
        return net

    if cache is None:
        net = build(out)
    else:
        entry = cache.entry(name, _coil_key(data_key, r.coil, seed, n_modes), build)
        for f in files:
            shutil.copy2(entry.path / f, out / f)
        net = coil.load(out, name)
        timings[f"{name}_cache"] = f"{'built' if entry.built else 'reused'} {entry.key}"
    timings[f"{name}_s"] = time.perf_counter() - t0
    return net


def _coil_key(data_key: str, cfg: CoILConfig, seed: int, n_modes: int) -> dict[str, Any]:
    """What a CoIL / BC net depends on: its data, config, seed, branches, code and libraries."""
    from nearaccident import coil
    from nearaccident.cache import library_versions, source_digest

    return {
        "expert_data": data_key,
        "coil": plain(asdict(cfg)),
        "seed": seed,
        "n_modes": n_modes,
        "code": source_digest(coil),
        "libraries": library_versions("numpy", "torch"),
    }


class _CurveCallback:
    """Builds the SB3 callback that logs one row per finished episode and stops at ``episodes``."""

    @staticmethod
    def make(episodes: int, progress: Progress, phase: str, modes: tuple[str, ...] | None = None) -> Any:
        from stable_baselines3.common.callbacks import BaseCallback

        from nearaccident.experts import MODES

        names = MODES if modes is None else modes

        class Curve(BaseCallback):
            def __init__(self) -> None:
                super().__init__()
                self.rows: list[dict[str, Any]] = []

            def _on_step(self) -> bool:
                for done, info in zip(self.locals["dones"], self.locals["infos"], strict=True):
                    if not done or "episode" not in info:
                        continue
                    ret = float(info["episode"]["r"])
                    recent = [r["return"] for r in self.rows[-(CURVE_WINDOW - 1) :]] + [ret]
                    row = {
                        "episode": len(self.rows) + 1,
                        "timesteps": int(self.num_timesteps),
                        "return": ret,
                        "mean_return": float(np.mean(recent)),
                        "length": int(info["episode"]["l"]),
                        "outcome": info.get("outcome"),
                    }
                    counts = info.get("mode_counts")
                    if counts is not None:
                        total = max(int(np.sum(counts)), 1)
                        row.update({f"mode_share_{m}": float(counts[i]) / total for i, m in enumerate(names)})
                    self.rows.append(row)
                    progress(len(self.rows), episodes, phase)
                return len(self.rows) < episodes

        return Curve()


def ppo_seed(seed: int, k: int) -> int:
    """SB3's seed of the ``k``-th PPO of a run seeded ``seed`` (its env's first reset seed, torch's seed)."""
    return int(np.random.SeedSequence((seed, PPO_STREAM, k)).generate_state(1)[0] % (2**31))


def train_ppo(
    env: Any,
    cfg: PPOConfig,
    seed: int,
    k: int,
    progress: Progress,
    phase: str,
    modes: tuple[str, ...] | None = None,
    *,
    normalize_obs: bool = False,
    callbacks: list[Any] | None = None,
) -> tuple[Any, list[dict[str, Any]]]:
    """Train SB3 PPO on one (Monitor-wrapped) env for ``cfg.episodes`` episodes.

    Args:
        modes: the curve's mode names (default: the seed's).
        normalize_obs: wrap the env in SB3's ``VecNormalize`` (observations only; the
            statistics are ``model.get_vec_normalize_env()``, saved with the policy).
        callbacks: more SB3 callbacks, run after the curve's (e.g. checkpoint selection).
    """
    import torch
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from benchmarks.learners.sb3 import make_model

    torch.set_num_threads(1)
    vec = DummyVecEnv([lambda: Monitor(env)])
    if normalize_obs:
        vec = VecNormalize(vec, norm_obs=True, norm_reward=False)
    model = make_model(
        "PPO",
        vec,
        cfg.policy_config(),
        learning_rate=cfg.learning_rate,
        gamma=cfg.gamma,
        gae_lambda=cfg.gae_lambda,
        clip_range=cfg.clip_range,
        ent_coef=cfg.ent_coef,
        vf_coef=cfg.vf_coef,
        max_grad_norm=cfg.max_grad_norm,
        n_steps=cfg.n_steps,
        batch_size=cfg.batch_size,
        n_epochs=cfg.n_epochs,
        seed=ppo_seed(seed, k),
        device="cpu",
        verbose=0,
    )
    curve = _CurveCallback.make(cfg.episodes, progress, phase, modes)
    callback: Any = curve
    if callbacks:
        from stable_baselines3.common.callbacks import CallbackList

        callback = CallbackList([curve, *callbacks])
    # An upper bound on steps; the callback stops at cfg.episodes episodes.
    model.learn(total_timesteps=cfg.episodes * 200 + cfg.n_steps, callback=callback)
    vec.close()
    return model, curve.rows


def _make_env(env_id: str) -> Any:
    from benchmarks import envs

    return envs.make(env_id)


def _selection_callback(make_env: Callable[[], Any], seed: int, every: int, episodes: int) -> Any:
    """An SB3 callback that keeps the best deterministic policy seen (the family's PPO agents).

    Every ``every`` training episodes (at the end of a rollout) and at the end of
    training, the current policy drives ``episodes`` selection episodes (reset seeds
    :func:`select_seed`, drawn from the training seed, disjoint from evaluation's),
    deterministically; the policy weights and observation statistics with the best mean
    return are restored when training ends. PPO's deterministic policy swings between
    updates (a 1,200-episode run on run seed 99 ended all-aggressive after passing a
    good switcher), so the last update is not the run's result.
    """
    import copy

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


# ----------------------------------------------------------------- trainers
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
    """Run ``agent``'s whole recipe at ``budget`` on ``env_id`` into ``out_dir``.

    Args:
        agent: an agent of :data:`RECIPES` that serves ``env_id``'s scenario kind.
        env_id: a near-accident env ID.
        seed: the run seed (data, CoIL and PPO streams are derived from it).
        budget: smoke | quick | standard | paper.
        out_dir: model directory.
        progress: optional ``progress(done, total, phase)``.
        cache_dir: where shared artefacts (expert data, CoIL nets) are cached; ``None``:
            the default root of :mod:`nearaccident.cache`; ``False``: no cache.

    Returns:
        Seconds per phase, and per cached stage whether it was built or reused (also
        written to ``timings.json``).
    """
    import torch

    from benchmarks.io import atomic_write_json, write_csv
    from benchmarks.learners.sb3 import save_policy
    from nearaccident.hierarchy import ModeConditionedEnv, ModeSelectionEnv, rl_low_level

    progress = progress or null_progress
    r = recipe(agent, budget, env_id)
    kind = scenario_kind(env_id)
    stage = RECIPES[agent][0]
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    # --- seeding: every stream below derives from `seed`
    torch.manual_seed(seed)
    torch.set_num_threads(1)
    cache = resolve_cache(cache_dir)
    write_config(out, env_id, seed, budget, r)
    timings: dict[str, Any] = {}
    t_start = time.perf_counter()

    if stage == "bc":
        stage_data_and_coil(env_id, seed, r, out, progress, timings, cache, n_modes=1, name="bc")
    elif stage == "coil":
        stage_data_and_coil(env_id, seed, r, out, progress, timings, cache)
    elif kind.name == "family":  # hierarchy or flat: PPO on normalised observations, checkpoint selection
        if stage == "flat":
            low = None
            phase, extra, modes = "ppo (throttle)", {"agent": agent}, None
        else:
            low = stage_data_and_coil(env_id, seed, r, out, progress, timings, cache).numpy_policy()
            phase, modes = "ppo (modes)", kind.modes
            extra = {"interval": r.interval, "low_level": "coil", "agent": agent, "modes": list(kind.modes)}

        def make_env() -> Any:
            env = _make_env(env_id)
            return env if low is None else ModeSelectionEnv(env, low, r.interval, kind.modes)

        t0 = time.perf_counter()
        select = _selection_callback(make_env, seed, r.select_every, r.select_episodes)
        model, rows = train_ppo(
            make_env(), r.ppo, seed, 0, progress, phase, modes, normalize_obs=r.normalize_obs, callbacks=[select]
        )
        save_policy(out, model, r.ppo.policy_config(), vec_normalize=model.get_vec_normalize_env(), extra=extra)
        write_csv(out / "training_curve.csv", rows)
        write_csv(out / "selection.csv", select.history)
        timings["ppo_s"] = time.perf_counter() - t0
    elif stage == "hierarchy":
        net = stage_data_and_coil(env_id, seed, r, out, progress, timings, cache)
        t0 = time.perf_counter()
        env = ModeSelectionEnv(_make_env(env_id), net.numpy_policy(), r.interval)
        model, rows = train_ppo(env, r.ppo, seed, 0, progress, "ppo (modes)")
        save_policy(
            out, model, r.ppo.policy_config(), extra={"interval": r.interval, "low_level": "coil", "agent": agent}
        )
        write_csv(out / "training_curve.csv", rows)
        timings["ppo_s"] = time.perf_counter() - t0
    elif stage == "flat":
        t0 = time.perf_counter()
        model, rows = train_ppo(_make_env(env_id), r.ppo, seed, 0, progress, "ppo (throttle)")
        save_policy(out, model, r.ppo.policy_config(), extra={"agent": agent})
        write_csv(out / "training_curve.csv", rows)
        timings["ppo_s"] = time.perf_counter() - t0
    else:  # scratch
        t0 = time.perf_counter()
        low_env = ModeConditionedEnv(_make_env(env_id), r.margin_penalty)
        low_model, low_rows = train_ppo(low_env, r.low_level_ppo, seed, 1, progress, "ppo (low level, no demos)")
        save_policy(out, low_model, r.low_level_ppo.policy_config(), name="low_level", extra={"agent": agent})
        write_csv(out / "low_level_curve.csv", low_rows)
        timings["low_level_ppo_s"] = time.perf_counter() - t0
        from benchmarks.learners.sb3 import load_policy

        t0 = time.perf_counter()
        low = rl_low_level(load_policy(out, "low_level"))
        env = ModeSelectionEnv(_make_env(env_id), low, r.interval)
        model, rows = train_ppo(env, r.ppo, seed, 0, progress, "ppo (modes)")
        save_policy(
            out, model, r.ppo.policy_config(), extra={"interval": r.interval, "low_level": "rl", "agent": agent}
        )
        write_csv(out / "training_curve.csv", rows)
        timings["ppo_s"] = time.perf_counter() - t0
    timings["total_s"] = time.perf_counter() - t_start
    atomic_write_json(out / "timings.json", timings)
    return timings


def trainer(agent: str) -> Callable[..., dict[str, Any]]:
    """The registry trainer ``train(env_id, seed, budget, out_dir, progress=None, cache_dir=None)`` of ``agent``.

    A runner that offers ``cache_dir`` (e.g. a directory inside its sweep) gets the
    shared artefacts cached there; otherwise :func:`train_agent`'s default applies.
    """

    def train(
        env_id: str,
        seed: int,
        budget: str,
        out_dir: str | Path,
        progress: Progress | None = None,
        cache_dir: str | Path | None = None,
    ) -> dict[str, Any]:
        return train_agent(agent, env_id, seed, budget, out_dir, progress, cache_dir=cache_dir)

    train.__name__ = "train_" + agent.replace("-", "_")
    train.__doc__ = f"Train ``{agent}`` (see :mod:`nearaccident.training`)."
    return train


# ---------------------------------------------------------------- factories
def make_bc(model_dir: Path) -> Any:
    """BC: one MLP cloned on the mixed-mode data, no mode input (H-ReIL's IL baseline)."""
    from nearaccident.coil import CoILAgent

    return CoILAgent(model_dir, None, name="bc")


def coil_factory(mode: str) -> Callable[[Path], Any]:
    """Factory of ``coil-<mode>``: the CoIL net of ``model_dir`` held in ``mode``."""

    def make(model_dir: Path) -> Any:
        from nearaccident.coil import CoILAgent

        return CoILAgent(model_dir, mode)

    make.__doc__ = f"CoIL network held in {mode} mode (reads coil.* from a coil-* or hrl model dir)."
    return make


def make_hrl(model_dir: Path) -> Any:
    """Hierarchy: SB3 PPO picks timid/normal/aggressive, the frozen low level drives."""
    from nearaccident.hierarchy import load_hrl

    return load_hrl(model_dir)


def make_ppo(model_dir: Path) -> Any:
    """Flat SB3 PPO on the throttle (the report's "without hierarchy" ablation)."""
    from benchmarks.learners.sb3 import load_policy

    return load_policy(model_dir)
