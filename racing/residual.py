"""Residual SAC on the scripted driver, top to bottom: config -> races -> residual actions -> SAC -> files.

``residual-sac`` drives ``clip(heuristic(obs) + scale * a, -1, 1)``: SAC (the published
agents' hyperparameters and network, ``racing/configs/sac.yaml``) learns only a bounded
correction ``a`` in [-1, 1]^2 to :class:`racing.heuristic.HeuristicDriver`'s action
(Trumpp et al. 2023: residual RL on a classical controller, faster on known and
unknown tracks). With ``a = 0`` it is the heuristic, which finishes every car on the
circuit and on 200 generated tracks of each shape set; ``scale`` bounds how far from
it the learner can steer, so it starts from a driver that finishes and learns to be
faster (the reward is the env's: progress, laps, contact penalties).

Why this and not ``sac-dagger`` (SAC started from ``dagger``'s actor and demonstrations):
a fine-tuned actor is changed by the gradients of a critic that starts untrained, and
can forget how to finish before the critic is useful; here the finishing driver is not
a weight the learner can overwrite, only the bounded correction is learned.

Wrapper order: ``RacingVecEnv -> VecMonitor -> ResidualActions -> VecNormalize``: the
heuristic reads raw observations, SAC normalised ones. Files as :mod:`racing.training`'s
SAC runs (``config.yaml``, weights-only ``policy.*`` with the VecNormalize statistics
and ``{"residual_scale": ...}`` in its ``extra``, ``checkpoints/``, ``timings.json``);
:func:`make_policy` rebuilds the driver ``heuristic + scale * SAC``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.errors import ConfigError
from benchmarks.progress import Progress, null_progress

AGENT = "residual-sac"


@dataclass(frozen=True)
class ResidualConfig:
    """Residual SAC's settings; SAC's hyperparameters are ``sac.yaml``'s ``standard`` ones.

    Attributes:
        scale: the correction's bound: the action is ``heuristic + scale * a``, ``a`` in [-1, 1].
        total_timesteps: agent steps (transitions), summed over cars.
        checkpoint_every: agent steps between weights-only snapshots.
        num_races: races of 5 cars driven side by side.
        laps: laps of a training race.
        max_steps: control steps of a training race at most.
        learning_starts: transitions before SAC's first update.
        net_arch: SAC's actor and critic layers.
    """

    scale: float = 0.3
    total_timesteps: int = 150_000
    checkpoint_every: int = 50_000
    num_races: int = 1
    laps: int = 5
    max_steps: int = 1_000
    learning_starts: int = 5_000
    net_arch: tuple[int, ...] = (256, 256, 256)

    def __post_init__(self) -> None:
        if not 0.0 < self.scale <= 1.0:
            raise ConfigError(f"ResidualConfig.scale must be in (0, 1], got {self.scale!r}")


BUDGETS: dict[str, dict[str, Any]] = {
    "smoke": {
        "total_timesteps": 400,
        "checkpoint_every": 200,
        "max_steps": 200,
        "learning_starts": 100,
        "net_arch": (32, 32, 32),
    },
    "quick": {"total_timesteps": 50_000, "checkpoint_every": 25_000},
    "general": {},
}
"""Overrides of :class:`ResidualConfig` per budget (``general``: train on ``racing/Procedural-v2``)."""


def load_config(budget: str) -> ResidualConfig:
    """The config at ``budget``.

    Raises:
        ConfigError: a budget residual SAC has no tier for.
    """
    if budget not in BUDGETS:
        raise ConfigError(f"{AGENT} has no {budget!r} budget; use one of {list(BUDGETS)}")
    return replace(ResidualConfig(), **BUDGETS[budget])


def _wrapper_class() -> type:
    from stable_baselines3.common.vec_env import VecEnvWrapper

    class ResidualActions(VecEnvWrapper):
        """The wrapped env drives ``clip(expert(obs) + scale * action, -1, 1)`` on the raw observation."""

        def __init__(self, venv: Any, expert: Any, scale: float) -> None:
            super().__init__(venv)
            self.expert, self.scale = expert, float(scale)
            self._obs: np.ndarray | None = None

        def reset(self) -> np.ndarray:
            self._obs = self.venv.reset()
            return self._obs

        def step_async(self, actions: np.ndarray) -> None:
            base = self.expert.predict(self._obs)[0]
            self.venv.step_async(np.clip(base + self.scale * np.asarray(actions), -1.0, 1.0).astype(np.float32))

        def step_wait(self) -> Any:
            obs, rewards, dones, infos = self.venv.step_wait()
            self._obs = obs
            return obs, rewards, dones, infos

    return ResidualActions


def residual_actions(venv: Any, expert: Any, scale: float) -> Any:
    """``venv`` driven by ``expert`` plus ``scale`` times the learner's action (a VecEnvWrapper)."""
    return _wrapper_class()(venv, expert, scale)


class ResidualPolicy:
    """The agent protocol over ``clip(expert + scale * policy, -1, 1)``, as trained."""

    def __init__(self, policy: Any, expert: Any, scale: float) -> None:
        self.policy, self.expert, self.scale = policy, expert, float(scale)

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """The heuristic's action plus the bounded correction, for one observation (44,) or a batch (N, 44)."""
        base = self.expert.predict(observation)[0]
        correction = self.policy.predict(observation, state, episode_start, deterministic)[0]
        return np.clip(base + self.scale * correction, -1.0, 1.0).astype(np.float32), state


def make_policy(model_dir: Path, env_id: str | None = None) -> ResidualPolicy:
    """The trained residual driver: the saved SAC policy on the heuristic for ``env_id``'s track.

    Raises:
        ModelFileError: the model directory is not a residual SAC run (no ``residual_scale``).
    """
    from benchmarks.errors import ModelFileError
    from racing.agents import _heuristic
    from racing.training import make_policy as make_sac

    policy = make_sac(model_dir, env_id)
    scale = policy.config.get("extra", {}).get("residual_scale")
    if scale is None:
        raise ModelFileError(f"{model_dir}/policy.json has no extra.residual_scale: not a {AGENT} model")
    return ResidualPolicy(policy, _heuristic(env_id or "racing/Procedural-v2"), scale)


def train_agent(
    agent: str,
    env_id: str,
    seed: int,
    budget: str,
    out_dir: str | Path,
    progress: Progress | None = None,
    *,
    threads: int = 1,
) -> dict[str, Any]:
    """Train ``residual-sac`` on ``env_id`` at ``budget`` into ``out_dir``.

    Args:
        agent: ``"residual-sac"``.
        env_id: a procedural env or shipped track (:func:`racing.learners.trainable_envs`).
        seed: seeds the races, torch and SB3.
        budget: a key of :data:`BUDGETS`.
        out_dir: model directory.
        progress: optional ``progress(done, total, phase)``.
        threads: torch threads.

    Returns:
        Timings (also written to ``timings.json``).
    """
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from benchmarks.io import atomic_write_json
    from benchmarks.learners.sb3 import make_model, save_policy
    from racing import training
    from racing.learners import expert, race_kwargs, start_run, training_races, write_config

    if agent != AGENT:
        raise ConfigError(f"racing.residual trains {AGENT!r}, got {agent!r}")
    race_kwargs(env_id)  # refuses an env it does not train on, before anything is written
    cfg = load_config(budget)
    sac = training.load_config("sac", "smoke" if budget == "smoke" else "standard")
    progress = progress or null_progress

    # --- seeding
    out = start_run(out_dir, seed, threads)

    # --- races (one env per race), the residual, SAC
    env = {**sac["env"], "laps": cfg.laps, "max_steps": cfg.max_steps}
    venv: Any = training_races(env_id, cfg.num_races, seed, **env)
    venv = residual_actions(VecMonitor(venv), expert(env_id), cfg.scale)
    norm = VecNormalize(venv, gamma=float(sac["hyperparams"]["gamma"]), **sac["normalize"])
    sac["hyperparams"]["learning_starts"] = cfg.learning_starts
    sac["total_timesteps"] = cfg.total_timesteps
    policy_config = {**sac["policy"], "net_arch": list(cfg.net_arch)}
    algo_kwargs = training.algo_kwargs(sac, norm.num_envs, seed)
    model = make_model("SAC", norm, policy_config, **algo_kwargs)
    extra = {"agent": agent, "env_id": env_id, "residual_scale": cfg.scale}
    sb3_kwargs = {k: (v if not callable(v) else "linear") for k, v in algo_kwargs.items()}
    write_config(out, agent, env_id, seed, budget, cfg, sac=sac, sb3_kwargs=sb3_kwargs)

    class Snapshots(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.next = cfg.checkpoint_every

        def _on_step(self) -> bool:
            if self.num_timesteps >= self.next:
                save_policy(
                    out / "checkpoints" / f"{self.num_timesteps:09d}",
                    model,
                    policy_config,
                    vec_normalize=norm,
                    extra={**extra, "timesteps": int(self.num_timesteps)},
                )
                self.next += cfg.checkpoint_every
            progress(min(self.num_timesteps, cfg.total_timesteps), cfg.total_timesteps, "train")
            return True

    # --- learn
    t0 = time.perf_counter()
    model.learn(total_timesteps=cfg.total_timesteps, callback=Snapshots())
    learn_s = time.perf_counter() - t0
    norm.training = False
    save_policy(out, model, policy_config, vec_normalize=norm, extra={**extra, "budget": budget})
    timings = {
        "torch_threads": threads,
        "learn_s": learn_s,
        "timesteps": int(model.num_timesteps),
        "transitions_per_s": model.num_timesteps / learn_s,
        "total_s": learn_s,
    }
    atomic_write_json(out / "timings.json", timings)
    norm.close()
    return timings


def trainer(agent: str = AGENT) -> Any:
    """The registry trainer ``train(env_id, seed, budget, out_dir, progress=None)`` of ``residual-sac``."""
    from benchmarks.agents import bound_trainer

    return bound_trainer(train_agent, agent, "racing.residual")
