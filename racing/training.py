"""The racing training recipe, top to bottom: config -> envs -> (demos, GAIL, BC) -> SB3 -> files.

One shared policy drives all 5 cars: :func:`racing.vec_env` gives one VecEnv slot per
car, so every car's transitions train the same network (the paper's 5 identical
agents). Hyperparameters live in one YAML per agent under ``racing/configs/``, with
per-budget overrides in the style of rl-baselines3-zoo; ``inherit: <agent>`` starts
from another agent's file. :func:`load_config` resolves them.

Every trainer is ``train(env_id, seed, budget, out_dir, progress=None)`` and writes:

| file | what |
|---|---|
| ``config.yaml`` | the exact resolved config used (agent, env, seed, budget, every hyperparameter) |
| ``policy.safetensors`` / ``.json`` | the SB3 policy + VecNormalize statistics, weights-only (:mod:`benchmarks.learners.sb3`) |
| ``training_curve.csv`` | one row per ``log_every`` agent steps: ``timesteps``, ``mean_return``, ``mean_episode_length``, ``mean_laps`` (extrinsic reward, steps and laps per car-episode ended since the last row) ...; GAIL agents add ``mean_gail_reward`` (unweighted, of the current discriminator on the new samples) and the discriminator's ``gail_*`` diagnostics (:meth:`~benchmarks.learners.gail.GailRewardWrapper.diagnostics`: mean sigma(D) on expert and policy minibatches, held-out accuracy and logit gap) |
| ``demos.npz`` / ``.json`` | GAIL/BC agents: the demonstrations used (:mod:`racing.demos`) |
| ``checkpoints/<t>/`` | if ``checkpoint_every`` > 0: weights-only policy snapshots every that many agent steps |
| ``selection.json`` | if ``select`` is set: every checkpoint's held-out races and the one chosen (:func:`select_checkpoint`) |
| ``timings.json`` | seconds per phase, transitions/s, gradient steps/s; GAIL agents: the last curve row's ``gail_*`` diagnostics |
| ``timings.partial.json`` | while ``select`` races the checkpoints: the learning timings, so an interrupted selection resumes (:func:`finish_selection`, ``--finish-selection``) |

Wrapper order: ``RacingVecEnv -> VecMonitor -> [GailRewardWrapper] -> [ConstantRewardWrapper] -> VecNormalize``:
the monitor (and the curve) sees the extrinsic reward only, the discriminator sees raw
observations like the demonstrations, the normaliser sees what the policy learns from.
PPO gets the GAIL reward added at collection; SAC stores the extrinsic reward and its
replay buffer (:class:`~benchmarks.learners.gail.GailReplayBuffer`) adds the current
discriminator's reward to every sampled minibatch. ``reward_offset`` (default 0) adds a
constant per live car-step instead, the control for GAIL's offset (``ppo-offset-*``).
The VecEnv is built with ``infos="at_ends"`` (since 2026-12-17): the learners, the monitor
and the curve read a slot's race info only when it is done, and its observations, rewards
and dones are those of ``infos="every_step"`` (``tests/racing/test_vec_env.py``), so this
changes the wall time of a training, not what it learns.

GAIL/BC demonstrations come from the expert the config names in ``demos.expert``
(:func:`racing.demos.expert_source`: a model directory, ``{seed}`` substituted, or
``heuristic``); ``train_agent(demo_model=...)`` overrides it.
"""

from __future__ import annotations

import copy
import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.agents import BUDGETS
from benchmarks.errors import ConfigError
from benchmarks.progress import Progress, null_progress
from racing.catalogue import ENV_IDS, PROCEDURAL_ENV_ID, V1_ENV_IDS

CONFIG_DIR = Path(__file__).parent / "configs"
_TOP_KEYS = (
    "algo",
    "total_timesteps",
    "num_races",
    "env",
    "normalize",
    "policy",
    "hyperparams",
    "gail",
    "demos",
    "bc",
    "log_every",
    "checkpoint_every",
    "select",
    "reward_offset",
)
DEMOS_KEYS = ("steps", "expert")
BC_KEYS = ("strength", "fraction", "every", "gradient_steps", "batch_size")
SELECT_KEYS = ("from_timesteps", "races", "laps", "max_steps")
PARTIAL_TIMINGS = "timings.partial.json"
"""Written once learning is done and selection starts; replaced by ``timings.json`` at the end."""
SELECT_SEED_OFFSET = 20_000
"""Checkpoint selection races with protocol seed ``20000 + seed``: disjoint from Table I's ``10000 + seed``."""
GENERAL = "general"
"""The generalisation tier: only agents whose config has a ``budgets.general`` section have it."""


# ------------------------------------------------------------------ envs
def trainable_envs() -> list[str]:
    """The env IDs a racing trainer trains on: every shipped track at v0 and v1, and ``racing/Procedural-v1``."""
    return sorted({*ENV_IDS, *V1_ENV_IDS, PROCEDURAL_ENV_ID})


def env_kwargs(env_id: str) -> dict[str, Any]:
    """The :func:`racing.vec_env` / :func:`racing.parallel_env` keywords of a trainable env ID.

    ``racing/Oval-v0`` -> ``{"track": "oval"}``; ``racing/Oval-v1`` -> ``{"track": "oval",
    "observation": "v1"}``; ``racing/Procedural-v1`` -> ``{"track_seeds": "train",
    "observation": "v1"}`` (every race a new track drawn from the training seeds).

    Raises:
        ConfigError: not a trainable env ID.
    """
    if env_id in ENV_IDS:
        return {"track": ENV_IDS[env_id]}
    if env_id in V1_ENV_IDS:
        return {"track": V1_ENV_IDS[env_id], "observation": "v1"}
    if env_id == PROCEDURAL_ENV_ID:
        return {"track_seeds": "train", "observation": "v1"}
    raise ConfigError(f"racing trainers train on {trainable_envs()}, got {env_id!r}")


def observation_of(env_id: str) -> str:
    """The observation version of a racing env ID (its registration's ``observation``; the procedural env's is v1)."""
    import gymnasium as gym

    import racing  # noqa: F401  (registers the IDs)

    if env_id == PROCEDURAL_ENV_ID:
        return "v1"
    if env_id not in gym.registry:
        raise ConfigError(f"env {env_id!r} is not registered; racing envs: {trainable_envs()}")
    return str(gym.spec(env_id).kwargs.get("observation", "v0"))


def selection_tracks(env_id: str, seed: int, races: int) -> list[Any]:
    """The tracks the checkpoint selection of a run with ``seed`` races, one per race.

    A shipped track's env races that track every time. ``racing/Procedural-v1`` races
    ``races`` generated tracks whose seeds are drawn (with ``SeedSequence((20000 +
    seed, 0x5E1))``) from the *training* range :data:`racing.trackgen.TRAIN_TRACK_SEEDS`:
    selection never looks at a held-out track, which evaluation races.
    """
    if env_id != PROCEDURAL_ENV_ID:
        return [env_kwargs(env_id)["track"]] * races
    from racing.trackgen import TRAIN_TRACK_SEEDS, generate_track

    rng = np.random.default_rng(np.random.SeedSequence((SELECT_SEED_OFFSET + seed, 0x5E1)))
    picks = rng.choice(len(TRAIN_TRACK_SEEDS), size=races, replace=False)
    return [generate_track(int(TRAIN_TRACK_SEEDS[int(i)])) for i in picks]


# ------------------------------------------------------------------ config
def _merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    out = copy.deepcopy(base)
    for key, value in (over or {}).items():
        out[key] = (
            _merge(out[key], value)
            if isinstance(value, dict) and isinstance(out.get(key), dict)
            else copy.deepcopy(value)
        )
    return out


def agents() -> list[str]:
    """Agents with a config file, e.g. ``["ppo", "ppo-gail-0.1", ..., "sac"]``."""
    return sorted(p.stem for p in CONFIG_DIR.glob("*.yaml"))


def load_config(agent: str, budget: str) -> dict[str, Any]:
    """The resolved config of ``agent`` at ``budget``: inherited file, defaults, then budget overrides.

    Raises:
        ConfigError: unknown agent, budget or config key.
    """
    import yaml

    if budget not in BUDGETS:
        raise ConfigError(f"unknown budget {budget!r}; use one of {BUDGETS}")
    path = CONFIG_DIR / f"{agent}.yaml"
    if not path.exists():
        raise ConfigError(f"no racing config for agent {agent!r}; configs exist for {agents()}")
    doc = yaml.safe_load(path.read_text())
    if budget == GENERAL and not _has_budget(agent, GENERAL):
        have = [a for a in agents() if _has_budget(a, GENERAL)]
        raise ConfigError(
            f"racing agent {agent!r} has no {GENERAL!r} budget (the generalisation tier); "
            f"agents with one: {have}. Add budgets.general to {path}"
        )
    base = (
        load_config(doc["inherit"], budget)
        if "inherit" in doc
        else {
            "gail": None,
            "demos": None,
            "bc": None,
            "log_every": 5000,
            "checkpoint_every": 0,
            "select": None,
            "reward_offset": 0.0,
        }
    )
    cfg = _merge(_merge(base, doc.get("defaults", {})), (doc.get("budgets") or {}).get(budget, {}))
    if "algo" in doc:
        cfg["algo"] = doc["algo"]
    unknown = sorted(set(cfg) - set(_TOP_KEYS))
    if unknown:
        raise ConfigError(f"{path}: unknown key(s) {unknown}; allowed: {list(_TOP_KEYS)}")
    if cfg["algo"] not in ("SAC", "PPO"):
        raise ConfigError(f"{path}: algo must be SAC or PPO, got {cfg['algo']!r}")
    _check_select(cfg, str(path))
    _check_imitation(cfg, str(path))
    return cfg


def _has_budget(agent: str, budget: str) -> bool:
    """Whether ``agent``'s config file, or one it inherits from, has a ``budgets.<budget>`` section."""
    import yaml

    doc = yaml.safe_load((CONFIG_DIR / f"{agent}.yaml").read_text())
    if budget in (doc.get("budgets") or {}):
        return True
    return "inherit" in doc and _has_budget(doc["inherit"], budget)


def _check_imitation(cfg: dict[str, Any], where: str) -> None:
    offset = cfg.get("reward_offset", 0.0)
    if isinstance(offset, bool) or not isinstance(offset, int | float) or not np.isfinite(offset):
        raise ConfigError(f"{where}: reward_offset must be a finite number (reward per live car-step), got {offset!r}")
    if cfg["gail"]:
        from benchmarks.learners.gail import GailConfig

        try:
            GailConfig.from_dict(cfg["gail"])
        except ConfigError as exc:
            raise ConfigError(f"{where}: {exc}") from exc
    for key, allowed in (("bc", BC_KEYS), ("demos", DEMOS_KEYS)):
        if cfg[key] and sorted(cfg[key]) != sorted(allowed):
            raise ConfigError(f"{where}: {key} must set exactly {list(allowed)}, got {sorted(cfg[key])}")
    if (cfg["gail"] or cfg["bc"]) and not cfg["demos"]:
        raise ConfigError(
            f"{where}: GAIL and BC need demos: {{steps: N, expert: docs/results/racing/models/sac_s{{seed}} | heuristic}}"
        )
    if cfg["demos"] and isinstance(cfg["demos"]["expert"], str) and cfg["demos"]["expert"].startswith(AGENT_EXPERT):
        if not cfg["demos"]["expert"][len(AGENT_EXPERT) :]:
            raise ConfigError(f"{where}: demos.expert 'agent:' must name the agent, e.g. 'agent:sac'")
    elif cfg["demos"] and (not isinstance(cfg["demos"]["expert"], str) or cfg["demos"]["expert"] == "auto"):
        raise ConfigError(
            f"{where}: demos.expert must name its source: a model directory such as "
            f"'docs/results/racing/models/sac_s{{seed}}', or 'heuristic'; got {cfg['demos']['expert']!r}"
        )


def _check_select(cfg: dict[str, Any], where: str) -> None:
    sel = cfg.get("select")
    if not sel:
        return
    if not isinstance(sel, dict) or sorted(sel) != sorted(SELECT_KEYS):
        raise ConfigError(f"{where}: select must set exactly {list(SELECT_KEYS)}, got {sel!r}")
    if not int(cfg.get("checkpoint_every") or 0) > 0:
        raise ConfigError(
            f"{where}: select races the checkpoints, so checkpoint_every must be > 0, got {cfg.get('checkpoint_every')!r}"
        )
    for key in ("races", "laps", "max_steps"):
        if isinstance(sel[key], bool) or not isinstance(sel[key], int) or sel[key] < 1:
            raise ConfigError(f"{where}: select.{key} must be a positive integer, got {sel[key]!r}")
    start, total = sel["from_timesteps"], int(cfg["total_timesteps"])
    if isinstance(start, bool) or not isinstance(start, int) or not 0 <= start <= total:
        raise ConfigError(
            f"{where}: select.from_timesteps must be an integer in [0, total_timesteps={total}] "
            f"(a checkpoint must exist at or after it), got {start!r}"
        )


def _linear(start: float) -> Callable[[float], float]:
    def schedule(progress_remaining: float) -> float:
        return start * progress_remaining

    return schedule


def algo_kwargs(cfg: dict[str, Any], n_slots: int, seed: int) -> dict[str, Any]:
    """SB3 keyword arguments from the config's ``hyperparams``, scaled to ``n_slots`` cars.

    SAC's ``steps_per_update`` (agent steps per gradient step, the ML-Agents knob) becomes
    ``train_freq=1`` vector step with ``gradient_steps = n_slots / steps_per_update``
    (at least 1; fewer slots train every ``steps_per_update / n_slots`` vector steps).
    PPO's ``buffer_size`` (agent steps per update) becomes ``n_steps = buffer_size / n_slots``.
    """
    hp = dict(cfg["hyperparams"])
    lr = float(hp.pop("learning_rate"))
    kw: dict[str, Any] = {
        "learning_rate": _linear(lr) if hp.pop("learning_rate_schedule", "constant") == "linear" else lr,
        "seed": seed,
        "device": "cpu",
        "verbose": 0,
    }
    if cfg["algo"] == "SAC":
        per_update = float(hp.pop("steps_per_update"))
        if n_slots >= per_update:
            kw.update(train_freq=(1, "step"), gradient_steps=int(round(n_slots / per_update)))
        else:
            kw.update(train_freq=(max(1, int(round(per_update / n_slots))), "step"), gradient_steps=1)
    else:
        buffer = int(hp.pop("buffer_size"))
        kw["n_steps"] = max(1, buffer // n_slots)
        if kw["n_steps"] * n_slots % int(hp["batch_size"]):
            raise ConfigError(
                f"PPO buffer {kw['n_steps'] * n_slots} is not a multiple of batch_size {hp['batch_size']}"
            )
    kw.update(hp)
    return kw


# ------------------------------------------------------------------ curve
def _curve_callback(
    total: int,
    log_every: int,
    progress: Progress,
    checkpoint: Callable[[int], None] | None = None,
    checkpoint_every: int = 0,
    diagnostics: Callable[[], dict[str, float]] | None = None,
) -> Any:
    from stable_baselines3.common.callbacks import BaseCallback

    class Curve(BaseCallback):
        """One row per ``log_every`` agent steps: means over car-episodes finished since the last row."""

        def __init__(self) -> None:
            super().__init__()
            self.rows: list[dict[str, Any]] = []
            self._returns: list[float] = []
            self._lengths: list[int] = []
            self._laps: list[int] = []
            self._gail: list[float] = []
            self._next = log_every
            self._next_ckpt = checkpoint_every
            self._t0 = time.perf_counter()

        def _on_step(self) -> bool:
            for info in self.locals["infos"]:
                if "episode" in info:
                    self._returns.append(float(info["episode"]["r"]))
                    self._lengths.append(int(info["episode"]["l"]))
                    self._laps.append(int(info.get("laps", 0)))
                if "gail_reward" in info:
                    self._gail.append(info["gail_reward"])
            if self.num_timesteps >= self._next:
                self.flush()
                self._next += log_every
            if checkpoint is not None and checkpoint_every and self.num_timesteps >= self._next_ckpt:
                checkpoint(int(self.num_timesteps))
                self._next_ckpt += checkpoint_every
            progress(min(self.num_timesteps, total), total, "train")
            return True

        def flush(self) -> None:
            self.rows.append(
                {
                    "timesteps": int(self.num_timesteps),
                    "mean_return": float(np.mean(self._returns)) if self._returns else float("nan"),
                    "mean_episode_length": float(np.mean(self._lengths)) if self._lengths else float("nan"),
                    "mean_laps": float(np.mean(self._laps)) if self._laps else float("nan"),
                    "episodes": len(self._returns),
                    "mean_gail_reward": float(np.mean(self._gail)) if self._gail else float("nan"),
                    **(diagnostics() if diagnostics is not None else {}),
                    "wall_time_s": time.perf_counter() - self._t0,
                }
            )
            self._returns, self._lengths, self._laps, self._gail = [], [], [], []

    return Curve()


# ------------------------------------------------------------------ checkpoint selection
def selection_score(summary: dict[str, Any]) -> tuple[float, float, float]:
    """Lower is better: races with an unfinished car, then border contacts per car-lap, then race time."""
    race_time = summary["race_time_s"]
    per_lap = summary["border_collisions_per_lap"]
    return (
        float(summary["races_not_finished"]),
        per_lap if np.isfinite(per_lap) else np.inf,
        race_time if np.isfinite(race_time) else np.inf,
    )


def select_checkpoint(env_id: str, seed: int, out_dir: str | Path, select: dict[str, Any]) -> dict[str, Any]:
    """SB3 ``EvalCallback``'s best-model convention, on held-out races: keep the best checkpoint.

    Every ``out_dir/checkpoints/<t>/`` with ``t >= select["from_timesteps"]`` races
    ``select["races"]`` protocol races (:func:`racing.protocol.evaluate_tracks`, 5 copies of the
    policy) with seed ``20000 + seed``, never the seed Table I is raced with, on the
    tracks of :func:`selection_tracks` (the training track; for ``racing/Procedural-v1``,
    generated tracks of the training seed range, never a held-out one). The best by :func:`selection_score` is copied over ``out_dir/policy.*``
    and the record written to ``selection.json``.

    Raises:
        ConfigError: no checkpoint at or after ``from_timesteps``.
    """
    import shutil

    from benchmarks.io import atomic_write_json
    from racing import protocol

    out = Path(out_dir)
    start = int(select["from_timesteps"])
    cks = sorted(c for c in (out / "checkpoints").glob("*") if c.is_dir() and int(c.name) >= start)
    if not cks:
        raise ConfigError(f"{out}: no checkpoint at or after from_timesteps={start}; lower select.from_timesteps")
    rows = []
    tracks = selection_tracks(env_id, seed, int(select["races"]))
    observation = observation_of(env_id)
    for ck in cks:
        policy = make_policy(ck)
        s = protocol.summarize(
            protocol.evaluate_tracks(
                policy,
                tracks,
                laps=int(select["laps"]),
                seed=SELECT_SEED_OFFSET + seed,
                max_steps=int(select["max_steps"]),
                observation=observation,
            )
        )
        rows.append(
            {
                "timesteps": int(ck.name),
                "score": list(selection_score(s)),
                **{
                    k: s[k]
                    for k in ("races_not_finished", "border_collisions_per_lap", "race_time_s", "car_collisions", "dnf")
                },
            }
        )
    best = min(range(len(cks)), key=lambda i: tuple(rows[i]["score"]))
    for f in ("policy.safetensors", "policy.json"):
        shutil.copy2(cks[best] / f, out / f)
    doc = {
        "eval_seed": SELECT_SEED_OFFSET + seed,
        **select,
        "selected_timesteps": rows[best]["timesteps"],
        "checkpoints": rows,
    }
    atomic_write_json(out / "selection.json", doc)
    return doc


# ------------------------------------------------------------------ trainer


@dataclass
class Run:
    """What :func:`build` assembles: the SB3 model on its wrapped env, and the imitation parts."""

    model: Any
    norm: Any
    sb3_kwargs: dict[str, Any]
    gail: Any = None
    bc: Any = None


def build(cfg: dict[str, Any], env_id: str, seed: int, demos: Any = None) -> Run:
    """The envs (one slot per car, all sharing the policy), reward wrappers, VecNormalize, model and BC callback.

    GAIL on SAC relabels at sampling: the model gets a
    :class:`~benchmarks.learners.gail.GailReplayBuffer` holding the discriminator.
    """
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    import racing
    from benchmarks.learners.sb3 import make_model

    # the learners read a slot's race info only when it is done (episode, laps, terminal observation)
    vec_kwargs = {"infos": "at_ends", **env_kwargs(env_id), **cfg["env"]}
    venv: Any = racing.vec_env(num_races=int(cfg["num_races"]), **vec_kwargs)
    venv.seed(seed)
    venv = VecMonitor(venv)
    gail_wrapper, buffer_kwargs = None, {}
    if cfg["gail"]:
        from benchmarks.learners.gail import (
            GailConfig,
            GailReplayBuffer,
            GailRewardWrapper,
            GailTrainer,
        )

        trainer = GailTrainer(demos.observations, demos.actions, GailConfig.from_dict(cfg["gail"]), seed=seed)
        gail_wrapper = GailRewardWrapper(venv, trainer, relabel=cfg["algo"] == "SAC")
        venv = gail_wrapper
        if cfg["algo"] == "SAC":
            buffer_kwargs = {"replay_buffer_class": GailReplayBuffer, "replay_buffer_kwargs": {"gail": trainer}}
    if float(cfg.get("reward_offset") or 0.0):
        from benchmarks.learners.gail import ConstantRewardWrapper

        venv = ConstantRewardWrapper(venv, float(cfg["reward_offset"]))
    norm = VecNormalize(venv, gamma=float(cfg["hyperparams"]["gamma"]), **cfg["normalize"])
    kwargs = algo_kwargs(cfg, norm.num_envs, seed)
    model = make_model(cfg["algo"], norm, cfg["policy"], **kwargs, **buffer_kwargs)
    bc_cb = None
    if cfg["bc"]:
        from benchmarks.learners.bc import BehaviourCloningCallback

        b = dict(cfg["bc"])
        until = int(int(cfg["total_timesteps"]) * float(b.pop("fraction")))
        bc_cb = BehaviourCloningCallback(
            demos.observations,
            demos.actions,
            until_timesteps=until,
            seed=seed,
            learning_rate=float(cfg["hyperparams"]["learning_rate"]),
            **b,
        )
    return Run(model, norm, kwargs, gail_wrapper, bc_cb)


def train_agent(
    agent: str,
    env_id: str,
    seed: int,
    budget: str,
    out_dir: str | Path,
    progress: Progress | None = None,
    *,
    demo_model: str | Path | None = None,
    threads: int = 1,
) -> dict[str, Any]:
    """Train ``agent`` on ``env_id`` at ``budget`` into ``out_dir`` (see the module table).

    Args:
        agent: a config name under ``racing/configs`` (``sac``, ``ppo-gail-bc-0.1``, ...).
        env_id: one of :func:`trainable_envs`: a shipped track at observation v0
            (``racing/Oval-v0``, the published models') or v1, or ``racing/Procedural-v1``
            (a new generated training track every race).
        seed: seeds the races, torch, SB3, GAIL and BC.
        budget: smoke | quick | standard | paper | general (the generalisation tier:
            ``sac`` and ``ppo`` on ``racing/Procedural-v1``).
        out_dir: model directory.
        progress: optional ``progress(done, total, phase)``.
        demo_model: GAIL/BC: a model directory to record demonstrations from, in place
            of the config's ``demos.expert`` (:func:`racing.demos.expert_source`).
        threads: torch threads. 1 when trainings run side by side (a sweep's workers);
            2 for one training alone on this 2-core machine (SAC: 1.6x the transitions/s).

    Returns:
        Timings and throughput (also written to ``timings.json``).
    """
    import torch
    import yaml
    from stable_baselines3.common.callbacks import CallbackList

    from benchmarks.io import atomic_write_json, atomic_write_text, write_csv
    from benchmarks.learners.modelio import code_version
    from benchmarks.learners.sb3 import save_policy

    env_kwargs(env_id)  # a ConfigError for an env no racing trainer trains on
    if not isinstance(threads, int) or threads < 1:
        raise ConfigError(f"threads must be >= 1, got {threads!r}; use 1 per training when trainings share the cores")
    progress = progress or null_progress
    cfg = load_config(agent, budget)
    if (cfg["gail"] or cfg["bc"]) and env_id not in ENV_IDS:
        raise ConfigError(
            f"{agent} imitates demonstrations, which are recorded on the v0 envs {sorted(ENV_IDS)} only; got {env_id!r}"
        )
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(threads)
    torch.manual_seed(seed)
    timings: dict[str, Any] = {"torch_threads": threads}
    if cfg["select"]:
        from racing import protocol  # noqa: F401  (selection's races: imported before learning, so a broken import fails now)
    t_start = time.perf_counter()

    # --- demonstrations (GAIL / BC agents only)
    demos = None
    if cfg["gail"] or cfg["bc"]:
        from racing import demos as demo_lib

        t0 = time.perf_counter()
        model_dir = demo_model or demo_lib.expert_source(cfg["demos"]["expert"], seed)
        demos = demo_lib.record(env_id, int(cfg["demos"]["steps"]), seed=seed, model_dir=model_dir)
        demo_lib.save(demos, out / "demos")
        timings["demos_s"] = time.perf_counter() - t0
        cfg["demos"]["source"] = demos.meta["source"]

    run = build(cfg, env_id, seed, demos)
    model, norm, kwargs, gail_wrapper, bc_cb = run.model, run.norm, run.sb3_kwargs, run.gail, run.bc
    total = int(cfg["total_timesteps"])

    def checkpoint(t: int) -> None:  # weights-only snapshots, so a long run can be evaluated before it ends
        save_policy(
            out / "checkpoints" / f"{t:09d}",
            model,
            cfg["policy"],
            vec_normalize=norm,
            extra={"agent": agent, "timesteps": t},
        )
        write_csv(out / "training_curve.csv", curve.rows)  # the curve so far, readable while the run goes on

    curve = _curve_callback(
        total,
        int(cfg["log_every"]),
        progress,
        checkpoint,
        int(cfg["checkpoint_every"]),
        gail_wrapper.diagnostics if gail_wrapper is not None else None,
    )
    callbacks = [curve] + ([bc_cb] if bc_cb is not None else [])
    doc = {
        "agent": agent,
        "env_id": env_id,
        "seed": seed,
        "budget": budget,
        "code_version": code_version(),
        "sb3_kwargs": {k: (v if not callable(v) else "linear") for k, v in kwargs.items()},
        "config": cfg,
    }
    atomic_write_text(out / "config.yaml", yaml.safe_dump(doc, sort_keys=False))

    # --- learn
    t0 = time.perf_counter()
    model.learn(total_timesteps=total, callback=CallbackList(callbacks))
    curve.flush()
    learn_s = time.perf_counter() - t0
    norm.training = False

    # --- files
    save_policy(
        out, model, cfg["policy"], vec_normalize=norm, extra={"agent": agent, "env_id": env_id, "budget": budget}
    )
    write_csv(out / "training_curve.csv", curve.rows)
    grad_steps = int(getattr(model, "_n_updates", 0))
    if cfg["algo"] == "PPO":
        grad_steps = grad_steps * (model.n_steps * norm.num_envs // model.batch_size)
    timings.update(
        {
            "learn_s": learn_s,
            "timesteps": int(model.num_timesteps),
            "transitions_per_s": model.num_timesteps / learn_s,
            "gradient_steps": grad_steps,
            "gradient_steps_per_s": grad_steps / learn_s,
        }
    )
    if bc_cb is not None:
        timings["bc_losses"] = bc_cb.losses
        timings["bc_learning_rates"] = bc_cb.learning_rates
    if gail_wrapper is not None:
        timings["gail_last_loss"] = gail_wrapper.trainer.last_loss
        timings.update({k: v for k, v in curve.rows[-1].items() if k.startswith("gail_")})  # the final diagnostics
    if cfg["select"]:
        if not (out / "checkpoints" / f"{int(model.num_timesteps):09d}").is_dir():
            checkpoint(int(model.num_timesteps))  # the final model is a candidate too
        timings["total_s"] = time.perf_counter() - t_start
        atomic_write_json(out / PARTIAL_TIMINGS, timings)  # learning is done: finish_selection resumes from here
        t0 = time.perf_counter()
        chosen = select_checkpoint(env_id, seed, out, cfg["select"])
        timings.update({"select_s": time.perf_counter() - t0, "selected_timesteps": chosen["selected_timesteps"]})
    timings["total_s"] = time.perf_counter() - t_start
    atomic_write_json(out / "timings.json", timings)
    (out / PARTIAL_TIMINGS).unlink(missing_ok=True)
    norm.close()
    return timings


def finish_selection(out_dir: str | Path) -> dict[str, Any]:
    """Run the checkpoint selection of a run interrupted after learning, and write its ``timings.json``.

    Learning is done when the final model (``policy.json``) and a checkpoint at or after
    ``total_timesteps`` exist. The learning timings come from ``timings.partial.json``
    (written before selection), else, for runs of older code, from the curve's last
    ``wall_time_s`` (recorded as ``learn_s_source``). Selection is a pure function of the
    checkpoints and the seed, so the result is that of an uninterrupted run.

    Raises:
        ConfigError: the run did not select, has no config, or has not finished learning.
    """
    import csv

    import yaml

    from benchmarks.io import atomic_write_json

    out = Path(out_dir)
    if not (out / "config.yaml").is_file():
        raise ConfigError(f"{out}: no config.yaml; this is not a training run directory")
    doc = yaml.safe_load((out / "config.yaml").read_text())
    cfg = doc["config"]
    if not cfg.get("select"):
        raise ConfigError(f"{out}: its config does not select a checkpoint; nothing to finish")
    cks = [int(c.name) for c in (out / "checkpoints").glob("*") if c.is_dir()]
    if not (out / "policy.json").is_file() or not cks or max(cks) < int(cfg["total_timesteps"]):
        raise ConfigError(
            f"{out}: learning did not finish (no final policy.json or no checkpoint at "
            f"{cfg['total_timesteps']}); train the run again"
        )
    partial = out / PARTIAL_TIMINGS
    if partial.is_file():
        timings = json.loads(partial.read_text())
    else:
        with (out / "training_curve.csv").open() as f:
            rows = list(csv.DictReader(f))
        timings = {
            "learn_s": float(rows[-1]["wall_time_s"]),
            "timesteps": max(cks),
            "learn_s_source": "training_curve.csv wall_time_s (selection was interrupted)",
        }
        timings["total_s"] = timings["learn_s"]
    t0 = time.perf_counter()
    chosen = select_checkpoint(doc["env_id"], int(doc["seed"]), out, cfg["select"])
    select_s = time.perf_counter() - t0
    timings.update(
        {
            "select_s": select_s,
            "selected_timesteps": chosen["selected_timesteps"],
            "total_s": float(timings["total_s"]) + select_s,
            "selection_resumed": True,
        }
    )
    atomic_write_json(out / "timings.json", timings)
    partial.unlink(missing_ok=True)
    return timings


AGENT_EXPERT = "agent:"
"""``demos.expert: agent:NAME``: the demonstrations come from the same env's and seed's ``NAME`` model,
which the runner trains first (or takes from the published models) and passes as an input."""


def needs(agent: str) -> Callable[[str, str], tuple[str, ...]]:
    """``needs(env_id, budget)`` of ``agent``: the agent its demonstrations come from at that budget, if any."""

    def of(env_id: str, budget: str) -> tuple[str, ...]:
        cfg = load_config(agent, budget)
        expert = (cfg.get("demos") or {}).get("expert", "")
        return (expert[len(AGENT_EXPERT) :],) if isinstance(expert, str) and expert.startswith(AGENT_EXPERT) else ()

    return of


def trainer(agent: str) -> Callable[..., dict[str, Any]]:
    """The registry trainer ``train(env_id, seed, budget, out_dir, progress=None, inputs=None)`` of ``agent``.

    ``inputs`` (from the runner) holds the model of the agent its demonstrations come from (:func:`needs`).
    """

    def train(
        env_id: str, seed: int, budget: str, out_dir: str | Path, progress: Any = None, inputs: Any = None
    ) -> dict[str, Any]:
        (expert,) = needs(agent)(env_id, budget) or (None,)
        demo_model = None
        if expert is not None:
            if not inputs or expert not in inputs:
                raise ConfigError(
                    f"{agent} records its demonstrations from the same seed's {expert} model: train it with "
                    f"`drivebench run` (which trains {expert} first or takes its published model), or call "
                    f"train_agent(..., demo_model=DIR)"
                )
            demo_model = inputs[expert]
        return train_agent(agent, env_id, seed, budget, out_dir, progress, demo_model=demo_model)

    train.__name__ = "train_" + agent.replace("-", "_").replace(".", "_")
    train.__doc__ = f"Train ``{agent}`` (see :mod:`racing.training`)."
    return train


def model_env(model_dir: str | Path) -> str | None:
    """The env ID a model directory was trained on (its ``config.yaml``), or ``None`` if it records none."""
    import yaml

    path = Path(model_dir) / "config.yaml"
    if not path.is_file():
        return None
    doc = yaml.safe_load(path.read_text())
    return doc.get("env_id") if isinstance(doc, dict) else None


def make_policy(model_dir: Path, env_id: str | None = None) -> Any:
    """A trained racing policy (SB3, weights-only, with its VecNormalize statistics).

    With ``env_id``, the model's observation version (from the env it was trained
    on) must be the env's: v0 and v1 observations have the same shape but not the
    same meaning, so a v0 model would drive a v1 env blind without an error.

    Raises:
        ConfigError: the model was trained with another observation version.
    """
    from benchmarks.learners.sb3 import load_policy

    trained = model_env(model_dir)
    if env_id is not None and trained is not None and observation_of(trained) != observation_of(env_id):
        raise ConfigError(
            f"{model_dir} was trained on {trained} (observation {observation_of(trained)}) and cannot drive "
            f"{env_id} (observation {observation_of(env_id)}); evaluate it on a "
            f"{observation_of(trained)} env, or use a model trained on one of the {observation_of(env_id)} envs"
        )
    return load_policy(model_dir)


def main(argv: list[str] | None = None) -> None:
    """``python -m racing.training AGENT --budget B --seed S --out DIR``: one run, progress on stdout."""
    import argparse

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("agent", choices=agents())
    p.add_argument("--env", default="racing/Oval-v0", choices=trainable_envs())
    p.add_argument("--budget", default="standard", choices=BUDGETS)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", required=True)
    p.add_argument("--threads", type=int, default=1, help="torch threads (2 for one training alone on 2 cores)")
    p.add_argument(
        "--finish-selection", action="store_true", help="only run the checkpoint selection of --out (learning done)"
    )
    a = p.parse_args(argv)
    if a.finish_selection:
        import torch

        torch.set_num_threads(a.threads)
        print(finish_selection(a.out), flush=True)
        return
    last = [0.0]

    def show(done: int, total: int, phase: str) -> None:
        now = time.perf_counter()
        if now - last[0] > 30 or done >= total:
            last[0] = now
            print(f"{time.strftime('%H:%M:%S')} {phase} {done}/{total}", flush=True)

    print(train_agent(a.agent, a.env, a.seed, a.budget, a.out, show, threads=a.threads), flush=True)


if __name__ == "__main__":
    main()
