"""The near-accident training recipes, top to bottom: data -> CoIL -> PPO, per agent and budget.

Every learned agent's trainer is ``train(env_id, seed, budget, out_dir, progress=None)``
and writes into ``out_dir``:

| file | what |
|---|---|
| ``config.yaml`` | the full recipe actually used (agent, env, seed, budget, every hyperparameter) |
| ``expert_data.npz`` / ``.json`` | the demonstrations (:mod:`nearaccident.data`) |
| ``coil.safetensors`` / ``.json`` | CoIL (or ``bc``) weights, weights-only |
| ``coil_loss.csv`` | CoIL train and validation loss per epoch |
| ``policy.safetensors`` / ``.json`` | the SB3 PPO policy, weights-only (:mod:`benchmarks.learners.sb3`) |
| ``training_curve.csv`` | one row per PPO training episode: return, ``mean_return`` (over the last 20 episodes), length, outcome, mode shares |
| ``timings.json`` | seconds per phase |

Budgets (``smoke`` takes seconds, for tests; ``standard`` is the seed report's):

| budget | expert episodes | CoIL max epochs | PPO episodes (hrl, hrl-1) | flat ppo episodes |
|---|---|---|---|---|
| smoke | 12 | 2 | 8 | 20 |
| quick | 150 | 8 | 200 | 350 |
| standard | 600 | 15 | 500 | 1100 |
| paper | 600 | 15 | 2000 | 2600 |

``hrl`` picks a mode every 5 steps (0.5 s, H-ReIL's interval) and ``hrl-1`` every step
(0.1 s, the seed report's system), as on every near-accident env. Flat ``ppo`` gets the
hierarchy's whole interaction budget (expert episodes + PPO episodes), and ``hrl-scratch``
(``hrl-1`` with an RL low level) spends the expert episodes on RL for its low level.

The family's scenarios (:mod:`nearaccident.family`) have their own budgets and
recipes in :mod:`nearaccident.family.learned`, built from this module's stages
(:func:`stage_data_and_coil`, :func:`train_ppo`).

Shared artefacts are built once: the expert data of one (env config, seed, budget) and
the CoIL (or BC) net trained on it come from a content-addressed cache
(:mod:`nearaccident.cache`), so the ``coil-*``, ``bc``, ``hrl`` and ``hrl-1`` runs of a
seed collect the data once and train CoIL once. A cached artefact is the one the
recipe would compute (same bytes of every weight; tests/nearaccident/test_cache.py).
``timings.json`` says ``built`` or ``reused`` per cached stage.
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
from nearaccident.cache import ArtefactCache
from nearaccident.cache import resolve as resolve_cache
from nearaccident.coil import CoILConfig
from nearaccident.data import DataConfig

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


@dataclass(frozen=True)
class Recipe:
    """Everything one training run uses.

    Attributes:
        agent: registered agent name.
        data: expert data collection (unused by ``ppo``; RL episodes for ``hrl-scratch``'s low level).
        coil: CoIL / BC training.
        ppo: the high-level (or flat) PPO.
        interval: env steps per mode decision (hierarchies).
        low_level_ppo: ``hrl-scratch``: PPO of the RL low level (its ``episodes`` = ``data.episodes``).
        margin_penalty: ``hrl-scratch``: per-step penalty for breaking the mode's TTC margin.
    """

    agent: str
    data: DataConfig = field(default_factory=DataConfig)
    coil: CoILConfig = field(default_factory=CoILConfig)
    ppo: PPOConfig = field(default_factory=PPOConfig)
    interval: int = 1
    low_level_ppo: PPOConfig | None = None
    margin_penalty: float = 0.5


_DATA_EPISODES = {"smoke": 12, "quick": 150, "standard": 600, "paper": 600}
_COIL_EPOCHS = {"smoke": 2, "quick": 8, "standard": 15, "paper": 15}
_PPO_EPISODES = {"smoke": 8, "quick": 200, "standard": 500, "paper": 2000}
HRL_INTERVAL = 5
"""``hrl``'s env steps per mode decision: H-ReIL's 0.5 s at the seed's 10 Hz (``hrl-1``: every step)."""


def recipe(agent: str, budget: str) -> Recipe:
    """The recipe of ``agent`` at ``budget`` (see the module table).

    Raises:
        ConfigError: unknown budget or agent.
    """
    if budget not in _DATA_EPISODES:
        raise ConfigError(
            f"unknown budget {budget!r} for near-accident agents; use one of {sorted(_DATA_EPISODES)} "
            f"({'general is the racing generalisation tier' if budget in BUDGETS else f'tiers: {BUDGETS}'})"
        )
    data = DataConfig(episodes=_DATA_EPISODES[budget])
    coil = CoILConfig(max_epochs=_COIL_EPOCHS[budget])
    ppo = PPOConfig(episodes=_PPO_EPISODES[budget])
    if agent in ("hrl", "hrl-1"):
        return Recipe(agent, data, coil, ppo, interval=HRL_INTERVAL if agent == "hrl" else 1)
    if agent == "bc" or agent.startswith("coil-"):
        return Recipe(agent, data, coil, replace(ppo, episodes=0))
    if agent == "ppo":
        return Recipe(agent, replace(data, episodes=0), coil, replace(ppo, episodes=data.episodes + ppo.episodes))
    if agent == "hrl-scratch":
        return Recipe(agent, data, coil, ppo, interval=1, low_level_ppo=replace(ppo, episodes=data.episodes))
    raise ConfigError(f"no training recipe for agent {agent!r}")


def run_name(env_id: str, agent: str, seed: int) -> str:
    """Reproducible run name, e.g. ``nearaccident-Intersection-v0__hrl__s0``."""
    return f"{env_id.replace('/', '-')}__{agent}__s{seed}"


# ------------------------------------------------------------------ helpers
def write_config(out: Path, env_id: str, seed: int, budget: str, r: Any) -> None:
    """Write ``config.yaml``: the run name, env, seed, budget, code version and the recipe ``r`` (a dataclass)."""
    import yaml

    from benchmarks.io import atomic_write_text
    from benchmarks.learners.modelio import code_version

    doc = {
        "run": run_name(env_id, r.agent, seed),
        "env_id": env_id,
        "seed": seed,
        "budget": budget,
        "code_version": code_version(),
        "recipe": _plain(asdict(r)),
    }
    atomic_write_text(out / "config.yaml", yaml.safe_dump(doc, sort_keys=False))


def _plain(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_plain(v) for v in x]
    return x


def stage_data_and_coil(
    env_id: str,
    seed: int,
    r: Recipe,
    out: Path,
    progress: Progress,
    timings: dict,
    cache: ArtefactCache | None,
    *,
    n_modes: int = 3,
    name: str = "coil",
    collect: Callable[[], Any] | None = None,
    data_key_doc: dict[str, Any] | None = None,
    modes: tuple[str, ...] | None = None,
) -> Any:
    """Expert data, then the CoIL (``n_modes`` branches) or BC net, into ``out``; each from ``cache`` when it has them.

    ``collect()`` returns the dataset and ``data_key_doc`` is what it depends on (the
    cache key document); both default to the seed scenario's (:mod:`nearaccident.data`).
    ``modes`` names the branches in the model file (default: the seed's).
    """
    import shutil

    from benchmarks.io import write_csv
    from nearaccident import coil, data

    if collect is None:

        def collect() -> Any:
            return data.collect(env_id, seed, r.data, progress=progress)

    t0 = time.perf_counter()
    if cache is None:
        dataset = collect()
        data.save(dataset, out)
        data_key = None
    else:
        entry = cache.entry(
            "expert_data",
            _data_key(env_id, seed, r.data) if data_key_doc is None else data_key_doc,
            lambda d: data.save(collect(), d),
        )
        for suffix in (".npz", ".json"):
            shutil.copy2(entry.path / f"expert_data{suffix}", out / f"expert_data{suffix}")
        dataset = data.load(entry.path)
        data_key = entry.key
        timings["expert_data_cache"] = f"{'built' if entry.built else 'reused'} {entry.key}"
    timings["expert_data_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    files = (f"{name}.safetensors", f"{name}.json", f"{name}_loss.csv")
    if cache is None:
        net, history = coil.train(dataset, r.coil, seed, n_modes=n_modes, progress=progress)
        coil.save(out, net, r.coil, name=name, modes=modes)
        write_csv(out / f"{name}_loss.csv", history)
    else:

        def build(d: Path) -> None:
            net, history = coil.train(dataset, r.coil, seed, n_modes=n_modes, progress=progress)
            coil.save(d, net, r.coil, name=name, modes=modes)
            write_csv(d / f"{name}_loss.csv", history)

        entry = cache.entry(name, _coil_key(data_key, r.coil, seed, n_modes), build)
        for f in files:
            shutil.copy2(entry.path / f, out / f)
        net = coil.load(out, name)
        timings[f"{name}_cache"] = f"{'built' if entry.built else 'reused'} {entry.key}"
    timings[f"{name}_s"] = time.perf_counter() - t0
    return net


def _data_key(env_id: str, seed: int, cfg: DataConfig) -> dict[str, Any]:
    """What the expert data depends on (:mod:`nearaccident.cache`)."""
    from nearaccident import data, env, experts, scenario
    from nearaccident.cache import library_versions, source_digest

    return {
        "env_id": env_id,
        "env_config": _plain(env.scenario_config(env_id)),
        "seed": seed,
        "data": _plain(asdict(cfg)),
        "code": source_digest(env, scenario, experts, data),
        "libraries": library_versions("numpy", "highway-env", "gymnasium"),
    }


def _coil_key(data_key: str, cfg: CoILConfig, seed: int, n_modes: int) -> dict[str, Any]:
    """What a CoIL / BC net depends on: its data, config, seed, branches, code and libraries."""
    from nearaccident import coil
    from nearaccident.cache import library_versions, source_digest

    return {
        "expert_data": data_key,
        "coil": _plain(asdict(cfg)),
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
    """Run ``agent``'s whole recipe at ``budget`` into ``out_dir``.

    Args:
        agent: "hrl", "hrl-1", "hrl-scratch", "ppo", "bc" or "coil-<mode>".
        env_id: the near-accident env ID.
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
    r = recipe(agent, budget)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    # --- seeding: every stream below derives from `seed`
    torch.manual_seed(seed)
    torch.set_num_threads(1)
    cache = resolve_cache(cache_dir)
    write_config(out, env_id, seed, budget, r)
    timings: dict[str, Any] = {}
    t_start = time.perf_counter()

    if agent == "bc":
        stage_data_and_coil(env_id, seed, r, out, progress, timings, cache, n_modes=1, name="bc")
    elif agent.startswith("coil-"):
        stage_data_and_coil(env_id, seed, r, out, progress, timings, cache)
    elif agent in ("hrl", "hrl-1"):
        net = stage_data_and_coil(env_id, seed, r, out, progress, timings, cache)
        t0 = time.perf_counter()
        env = ModeSelectionEnv(_make_env(env_id), net.numpy_policy(), r.interval)
        model, rows = train_ppo(env, r.ppo, seed, 0, progress, "ppo (modes)")
        save_policy(
            out, model, r.ppo.policy_config(), extra={"interval": r.interval, "low_level": "coil", "agent": agent}
        )
        write_csv(out / "training_curve.csv", rows)
        timings["ppo_s"] = time.perf_counter() - t0
    elif agent == "ppo":
        t0 = time.perf_counter()
        model, rows = train_ppo(_make_env(env_id), r.ppo, seed, 0, progress, "ppo (throttle)")
        save_policy(out, model, r.ppo.policy_config(), extra={"agent": agent})
        write_csv(out / "training_curve.csv", rows)
        timings["ppo_s"] = time.perf_counter() - t0
    elif agent == "hrl-scratch":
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
    else:
        raise ConfigError(f"no training recipe for agent {agent!r}")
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
