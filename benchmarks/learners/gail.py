"""GAIL (Ho & Ermon, 2016) on top of Stable-Baselines3, as ML-Agents does it, small enough to read in one sitting.

The ``imitation`` library cannot be installed beside our stack (it pins gymnasium
0.29), so GAIL is written here, following ML-Agents' GAIL reward signal (the racing
paper's toolkit; docs/provenance.md, "ML-Agents GAIL and BC"):

- :class:`Discriminator`: an MLP ``state -> logit`` (``use_actions=False``, ML-Agents'
  default: it sees states only; ``use_actions=True`` appends the action), trained to tell
  demonstrations (label 1) from the learner's own samples (label 0) with binary
  cross-entropy plus ML-Agents' gradient penalty: ``weight x (||grad sigma(D)|| - 1)^2``,
  one-centred on the *sigmoid output*, at points interpolated element-wise between
  expert and policy samples, weight 10. (drivebench before 2026-12-17 applied a
  zero-centred penalty on the gradient of the *logit* with the same weight 10, which kept
  the discriminator at chance; ``penalty="logit-zero-centred"`` keeps that variant, only
  to measure it.)
- The reward is ``softplus(D) = -log(1 - sigma(D))`` (ML-Agents), or the logit itself,
  ``log sigma(D) - log(1 - sigma(D))``, centred at chance (``reward="logit"``).
- :class:`GailRewardWrapper`: a ``VecEnvWrapper`` between the env and ``VecNormalize``.
  For an on-policy learner (PPO) it adds ``strength x r_gail(s)`` to the env's
  (extrinsic) reward at collection time and updates the discriminator every
  ``update_every`` vector steps on its own buffer of recent learner samples. For SAC
  (``relabel=True``) it leaves the reward extrinsic; :class:`GailReplayBuffer` then adds
  ``strength x r_gail`` of the *current* discriminator to every sampled minibatch and
  updates the discriminator on replay samples every ``update_every`` sampled minibatches
  (ML-Agents' SAC re-evaluates reward signals on each sampled minibatch).
- Parked cars (``info["parked"]``, the racing VecEnv's ``on_finish="park"``) get no
  GAIL reward and their frozen states never reach the discriminator.
- Held out: the last ``heldout_fraction`` of the demonstrations and every
  ``1 / heldout_fraction``-th learner sample never train the discriminator; they measure it
  (:meth:`GailRewardWrapper.diagnostics`: mean ``sigma(D)`` on expert and policy samples, the
  held-out accuracy and logit gap).

Put the wrapper *inside* ``VecNormalize``: the discriminator then sees raw observations,
the same as the demonstrations.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

import numpy as np
import torch
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.type_aliases import ReplayBufferSamples
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper
from torch import nn

from benchmarks.errors import ConfigError

PENALTIES = ("sigmoid-one-centred", "logit-zero-centred")
REWARDS = ("softplus", "logit")
_EPS = 1e-7  # ML-Agents' EPSILON in the safe gradient norm

# What a learner sample is to the discriminator (recorded per replay-buffer slot).
PARKED, TRAIN, HELDOUT = 0, 1, 2


@dataclass(frozen=True)
class GailConfig:
    """Hyperparameters of the GAIL reward (defaults: ML-Agents' GAIL reward signal).

    Attributes:
        strength: weight of the GAIL reward added to the extrinsic one (the
            extrinsic keeps strength 1.0, as in the paper's configs).
        hidden: widths of the discriminator's hidden layers.
        learning_rate: Adam learning rate of the discriminator.
        batch_size: samples per class per discriminator minibatch.
        update_every: vector env steps between discriminator updates (PPO, on the
            wrapper's buffer); with ``relabel`` (SAC), sampled minibatches (gradient steps)
            between discriminator updates on replay samples.
        updates_per_round: minibatches per update.
        buffer_size: learner samples kept for discriminator training (PPO; SAC trains
            on its replay buffer).
        gradient_penalty: weight of the gradient penalty (0 disables it).
        penalty: ``"sigmoid-one-centred"``: ML-Agents' ``(||grad sigma(D)|| - 1)^2``;
            ``"logit-zero-centred"``: ``||grad D||^2``, drivebench's old penalty, kept only
            to measure it.
        use_actions: whether the discriminator sees the action beside the state
            (ML-Agents' default: no).
        reward: ``"softplus"`` (``-log(1 - sigma(D))``, ML-Agents) or ``"logit"``
            (``D`` itself: ``log sigma(D) - log(1 - sigma(D))``, zero at chance).
        heldout_fraction: share of the demonstrations (the last rows) and of the
            learner's samples (every ``round(1 / heldout_fraction)``-th) held out of
            discriminator training, to measure it.
        heldout_size: newest held-out learner samples kept.
    """

    strength: float = 0.1
    hidden: tuple[int, ...] = (128, 128)
    learning_rate: float = 3e-4
    batch_size: int = 256
    update_every: int = 50
    updates_per_round: int = 1
    buffer_size: int = 50_000
    gradient_penalty: float = 10.0
    penalty: str = "sigmoid-one-centred"
    use_actions: bool = False
    reward: str = "softplus"
    heldout_fraction: float = 0.1
    heldout_size: int = 4096

    def __post_init__(self) -> None:
        if self.penalty not in PENALTIES:
            raise ConfigError(f"gail.penalty must be one of {PENALTIES}, got {self.penalty!r}")
        if self.reward not in REWARDS:
            raise ConfigError(f"gail.reward must be one of {REWARDS}, got {self.reward!r}")
        if not 0.0 < self.heldout_fraction < 0.5:
            raise ConfigError(f"gail.heldout_fraction must be in (0, 0.5), got {self.heldout_fraction!r}")
        for key in ("batch_size", "update_every", "updates_per_round", "buffer_size", "heldout_size"):
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ConfigError(f"gail.{key} must be a positive integer, got {value!r}")

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> GailConfig:
        """From a config's ``gail`` mapping.

        Raises:
            ConfigError: an unknown key (the allowed ones are listed) or a bad value.
        """
        allowed = [f.name for f in fields(cls)]
        unknown = sorted(set(d) - set(allowed))
        if unknown:
            raise ConfigError(f"unknown gail key(s) {unknown}; allowed: {allowed}")
        d = dict(d)
        if "hidden" in d:
            d["hidden"] = tuple(int(h) for h in d["hidden"])
        return cls(**d)


class Discriminator(nn.Module):
    """``state (, action) -> logit`` that the sample came from the demonstrations."""

    def __init__(
        self, obs_dim: int, act_dim: int, hidden: tuple[int, ...] = (128, 128), use_actions: bool = False
    ) -> None:
        super().__init__()
        self.use_actions = use_actions
        layers: list[nn.Module] = []
        width = obs_dim + (act_dim if use_actions else 0)
        for h in hidden:
            layers += [nn.Linear(width, h), nn.Tanh()]
            width = h
        layers.append(nn.Linear(width, 1))
        self.net = nn.Sequential(*layers)

    def inputs(self, obs: torch.Tensor, act: torch.Tensor) -> torch.Tensor:
        """What the network reads: the state, and the action if ``use_actions``."""
        return torch.cat([obs, act], dim=-1) if self.use_actions else obs

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Logits of shape ``(batch,)`` of inputs built by :meth:`inputs`."""
        return self.net(x).squeeze(-1)

    def logits(self, obs: np.ndarray, act: np.ndarray) -> np.ndarray:
        """Logits of raw ``(obs, act)`` arrays, without gradients."""
        with torch.no_grad():
            x = self.inputs(torch.as_tensor(obs, dtype=torch.float32), torch.as_tensor(act, dtype=torch.float32))
            return self(x).numpy()


def gail_reward(logits: np.ndarray, kind: str = "softplus") -> np.ndarray:
    """``softplus(D) = -log(1 - sigma(D))`` (high where a state looks demonstrated), or the logit ``D``."""
    if kind == "logit":
        return np.asarray(logits, dtype=np.float32)
    return np.logaddexp(0.0, logits).astype(np.float32)  # softplus, stable for large |D|


class GailTrainer:
    """Owns a discriminator, its optimiser and the demonstrations; one :meth:`update` = one round.

    The last ``heldout_fraction`` of the demonstration rows are held out (they are
    recorded race after race, so these are mostly whole races never trained on).
    """

    def __init__(self, expert_obs: np.ndarray, expert_act: np.ndarray, config: GailConfig, seed: int = 0) -> None:
        if len(expert_obs) != len(expert_act) or len(expert_obs) < 2:
            raise ConfigError(
                f"demonstrations need as many observations as actions, and at least two; "
                f"got {len(expert_obs)} observations and {len(expert_act)} actions"
            )
        torch.manual_seed(seed)
        self.config = config
        self.rng = np.random.default_rng(seed)
        obs = np.asarray(expert_obs, dtype=np.float32)
        act = np.asarray(expert_act, dtype=np.float32).reshape(len(obs), -1)
        cut = len(obs) - max(1, int(round(config.heldout_fraction * len(obs))))
        self.expert_obs, self.expert_act = obs[:cut], act[:cut]
        self.heldout_obs, self.heldout_act = obs[cut:], act[cut:]
        self.discriminator = Discriminator(obs.shape[1], act.shape[1], config.hidden, config.use_actions)
        self.optimizer = torch.optim.Adam(self.discriminator.parameters(), lr=config.learning_rate)
        self.updates = 0
        self.last_loss = float("nan")
        self._since: list[tuple[float, float, float]] = []  # (loss, mean sigma(D) expert, policy) per minibatch

    def reward(self, obs: np.ndarray, act: np.ndarray) -> np.ndarray:
        """The unweighted GAIL reward of the current discriminator."""
        return gail_reward(self.discriminator.logits(obs, act), self.config.reward)

    def _penalty(self, e: torch.Tensor, p: torch.Tensor) -> torch.Tensor:
        cfg = self.config
        if cfg.penalty == "sigmoid-one-centred":  # ML-Agents: element-wise interpolation, on sigma(D)
            eps = torch.rand(p.shape)
            mix = (eps * p + (1 - eps) * e).requires_grad_(True)
            out = torch.sigmoid(self.discriminator(mix)).sum()
            (grad,) = torch.autograd.grad(out, [mix], create_graph=True)
            norm = (grad.pow(2).sum(dim=-1) + _EPS).sqrt()
            return ((norm - 1) ** 2).mean()
        alpha = torch.rand(len(p), 1)  # the old drivebench penalty: per-sample interpolation, on the logit
        mix = (alpha * e + (1 - alpha) * p).requires_grad_(True)
        (grad,) = torch.autograd.grad(self.discriminator(mix).sum(), [mix], create_graph=True)
        return grad.norm(dim=-1).pow(2).mean()

    def update(self, policy_obs: np.ndarray, policy_act: np.ndarray, rounds: int | None = None) -> float:
        """Train on demonstrations vs minibatches drawn from ``policy_*``; returns the mean loss."""
        cfg = self.config
        disc = self.discriminator
        bce = nn.functional.binary_cross_entropy_with_logits
        losses = []
        for _ in range(rounds or cfg.updates_per_round):
            e = self.rng.integers(0, len(self.expert_obs), cfg.batch_size)
            p = self.rng.integers(0, len(policy_obs), cfg.batch_size)
            x_e = disc.inputs(torch.as_tensor(self.expert_obs[e]), torch.as_tensor(self.expert_act[e]))
            x_p = disc.inputs(
                torch.as_tensor(policy_obs[p], dtype=torch.float32),
                torch.as_tensor(policy_act[p], dtype=torch.float32).reshape(cfg.batch_size, -1),
            )
            d_e, d_p = disc(x_e), disc(x_p)
            loss = bce(d_e, torch.ones_like(d_e)) + bce(d_p, torch.zeros_like(d_p))
            if cfg.gradient_penalty > 0:
                loss = loss + cfg.gradient_penalty * self._penalty(x_e, x_p)
            self.optimizer.zero_grad()
            loss.backward()
            self.optimizer.step()
            self.updates += 1
            losses.append(float(loss.detach()))
            self._since.append(
                (losses[-1], float(torch.sigmoid(d_e.detach()).mean()), float(torch.sigmoid(d_p.detach()).mean()))
            )
        self.last_loss = float(np.mean(losses))
        return self.last_loss

    def heldout(self, policy_obs: np.ndarray, policy_act: np.ndarray) -> dict[str, float]:
        """The discriminator on held-out demonstrations vs the held-out ``policy_*`` samples.

        Returns:
            ``heldout_accuracy`` (the mean of the two classes' accuracies at sigma(D) = 0.5),
            ``heldout_expert_d`` / ``heldout_policy_d`` (mean sigma(D)),
            ``heldout_logit_gap`` (mean logit on expert minus on policy samples) and the
            mean GAIL reward on each. NaN without policy samples.
        """
        if len(policy_obs) == 0:
            keys = ("accuracy", "expert_d", "policy_d", "logit_gap", "expert_reward", "policy_reward")
            return {f"heldout_{k}": float("nan") for k in keys}
        le = self.discriminator.logits(self.heldout_obs, self.heldout_act)
        lp = self.discriminator.logits(policy_obs, policy_act)

        def sig(x: np.ndarray) -> float:
            return float(np.mean(1.0 / (1.0 + np.exp(-x))))

        return {
            "heldout_accuracy": 0.5 * (float(np.mean(le > 0)) + float(np.mean(lp < 0))),
            "heldout_expert_d": sig(le),
            "heldout_policy_d": sig(lp),
            "heldout_logit_gap": float(le.mean() - lp.mean()),
            "heldout_expert_reward": float(gail_reward(le, self.config.reward).mean()),
            "heldout_policy_reward": float(gail_reward(lp, self.config.reward).mean()),
        }

    def training_stats(self) -> dict[str, float]:
        """Means over the minibatches since the last call: loss, sigma(D) on expert and on policy samples."""
        rows = np.array(self._since, dtype=float).reshape(-1, 3)
        self._since = []
        mean = rows.mean(axis=0) if len(rows) else np.full(3, np.nan)
        return {"loss": float(mean[0]), "expert_d": float(mean[1]), "policy_d": float(mean[2]), "updates": self.updates}


class _Fifo:
    """The newest ``size`` rows of (obs, act)."""

    def __init__(self, size: int, obs_dim: int, act_dim: int) -> None:
        self.obs = np.zeros((size, obs_dim), dtype=np.float32)
        self.act = np.zeros((size, act_dim), dtype=np.float32)
        self.filled = 0
        self._cursor = 0

    def add(self, obs: np.ndarray, act: np.ndarray) -> None:
        n, size = len(obs), len(self.obs)
        if n == 0:
            return
        idx = (self._cursor + np.arange(n)) % size
        self.obs[idx], self.act[idx] = obs, act
        self._cursor = int((self._cursor + n) % size)
        self.filled = min(self.filled + n, size)

    def rows(self) -> tuple[np.ndarray, np.ndarray]:
        return self.obs[: self.filled], self.act[: self.filled]


class GailRewardWrapper(VecEnvWrapper):
    """GAIL on a VecEnv: ``strength x r_gail`` added to the reward (or, with ``relabel``, at sampling).

    ``infos[i]["gail_reward"]`` holds the unweighted GAIL reward of each step under the
    current discriminator (0 for a parked car), ``infos[i]["extrinsic_reward"]`` the env's
    own, and ``infos[i]["gail_role"]`` what the sample is to the discriminator
    (:data:`PARKED`, :data:`TRAIN` or :data:`HELDOUT`), which :class:`GailReplayBuffer` records.

    Args:
        venv: the env (raw observations).
        trainer: the discriminator and demonstrations.
        relabel: SAC: do not add the reward here nor train the discriminator;
            :class:`GailReplayBuffer` does both at sampling.
    """

    def __init__(self, venv: VecEnv, trainer: GailTrainer, relabel: bool = False) -> None:
        super().__init__(venv)
        self.trainer = trainer
        self.relabel = relabel
        cfg = trainer.config
        obs_dim = int(np.prod(venv.observation_space.shape))
        act_dim = int(np.prod(venv.action_space.shape))
        self.train_samples = _Fifo(1 if relabel else cfg.buffer_size, obs_dim, act_dim)
        self.heldout_samples = _Fifo(cfg.heldout_size, obs_dim, act_dim)
        self._every_heldout = max(2, int(round(1.0 / cfg.heldout_fraction)))
        self._eligible = 0  # learner samples seen that were not parked
        self._steps = 0
        self._last_obs: np.ndarray | None = None
        self._actions: np.ndarray | None = None

    def reset(self) -> np.ndarray:
        self._last_obs = self.venv.reset()
        return self._last_obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions, dtype=np.float32).reshape(self.num_envs, -1)
        self.venv.step_async(actions)

    def step_wait(self) -> tuple:
        obs, rewards, dones, infos = self.venv.step_wait()
        prev = np.asarray(self._last_obs, dtype=np.float32).reshape(self.num_envs, -1)
        live = np.array([not info.get("parked", False) for info in infos])
        roles = np.full(self.num_envs, PARKED, dtype=np.int8)
        order = self._eligible + np.cumsum(live) - 1  # running index of each live sample
        roles[live] = np.where(order[live] % self._every_heldout == self._every_heldout - 1, HELDOUT, TRAIN)
        self._eligible += int(live.sum())
        self.heldout_samples.add(prev[roles == HELDOUT], self._actions[roles == HELDOUT])
        gail = self.trainer.reward(prev, self._actions) * live
        self._steps += 1
        cfg = self.trainer.config
        if not self.relabel:
            self.train_samples.add(prev[roles == TRAIN], self._actions[roles == TRAIN])
            if self._steps % cfg.update_every == 0 and self.train_samples.filled >= cfg.batch_size:
                self.trainer.update(*self.train_samples.rows())
        for i, info in enumerate(infos):
            info["gail_reward"] = float(gail[i])
            info["extrinsic_reward"] = float(rewards[i])
            info["gail_role"] = int(roles[i])
        self._last_obs = obs
        if not self.relabel:
            rewards = rewards + cfg.strength * gail.astype(rewards.dtype)
        return obs, rewards, dones, infos

    def diagnostics(self) -> dict[str, float]:
        """For the training curve: training minibatch means since the last call, then held-out figures.

        Keys: ``gail_loss``, ``gail_expert_d``, ``gail_policy_d`` (mean sigma(D) on the training
        minibatches), ``gail_updates`` and ``gail_heldout_*`` (:meth:`GailTrainer.heldout`).
        """
        stats = {f"gail_{k}": v for k, v in self.trainer.training_stats().items()}
        held = self.trainer.heldout(*self.heldout_samples.rows())
        return {**stats, **{f"gail_{k}": v for k, v in held.items()}}


class GailReplayBuffer(ReplayBuffer):
    """SAC's replay buffer with GAIL relabelled at sampling, as ML-Agents' SAC does.

    Stored rewards are extrinsic only. Every sampled minibatch gets
    ``extrinsic + strength x r_gail`` of the *current* discriminator on its raw stored
    states (0 for parked cars); every ``update_every`` sampled minibatches the
    discriminator first trains on ``updates_per_round`` minibatches of stored learner
    samples (neither parked nor held out). Set :attr:`gail` (the trainer) before sampling.

    SAC stores original (unnormalised) observations when the env is wrapped in
    ``VecNormalize``; the configs use ``norm_reward: false``, so the GAIL reward is added
    unnormalised, like the extrinsic one.
    """

    def __init__(self, *args: Any, gail: GailTrainer | None = None, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        if self.optimize_memory_usage:
            raise ConfigError("GailReplayBuffer does not support optimize_memory_usage=True; leave it off")
        self.gail = gail
        self.roles = np.full((self.buffer_size, self.n_envs), PARKED, dtype=np.int8)
        self.samples_drawn = 0

    def add(
        self,
        obs: np.ndarray,
        next_obs: np.ndarray,
        action: np.ndarray,
        reward: np.ndarray,
        done: np.ndarray,
        infos: list[dict[str, Any]],
    ) -> None:
        self.roles[self.pos] = [info.get("gail_role", PARKED if info.get("parked", False) else TRAIN) for info in infos]
        super().add(obs, next_obs, action, reward, done, infos)

    def _train_discriminator(self) -> None:
        gail = self.gail
        upper = self.buffer_size if self.full else self.pos
        rows, envs = np.nonzero(self.roles[:upper] == TRAIN)
        if len(rows) < gail.config.batch_size:
            return
        pick = gail.rng.integers(0, len(rows), gail.config.batch_size * gail.config.updates_per_round)
        obs = self.observations[rows[pick], envs[pick]].reshape(len(pick), -1)
        act = self.actions[rows[pick], envs[pick]].reshape(len(pick), -1)
        gail.update(obs, act)

    def _get_samples(self, batch_inds: np.ndarray, env: Any = None) -> ReplayBufferSamples:
        if self.gail is None:
            raise ConfigError("GailReplayBuffer.gail is not set; give it the GailTrainer before training")
        self.samples_drawn += 1
        if self.samples_drawn % self.gail.config.update_every == 0:
            self._train_discriminator()
        env_indices = np.random.randint(0, high=self.n_envs, size=(len(batch_inds),))  # as SB3's ReplayBuffer
        return self.relabelled(batch_inds, env_indices, env)

    def relabelled(self, batch_inds: np.ndarray, env_indices: np.ndarray, env: Any = None) -> ReplayBufferSamples:
        """The minibatch at ``(batch_inds, env_indices)``, rewards relabelled by the current discriminator."""
        raw_obs = self.observations[batch_inds, env_indices, :]
        actions = self.actions[batch_inds, env_indices, :]
        live = self.roles[batch_inds, env_indices] != PARKED
        gail = self.gail.reward(raw_obs.reshape(len(batch_inds), -1), actions.reshape(len(batch_inds), -1)) * live
        extrinsic = self._normalize_reward(self.rewards[batch_inds, env_indices].reshape(-1, 1), env)
        data = (
            self._normalize_obs(raw_obs, env),
            actions,
            self._normalize_obs(self.next_observations[batch_inds, env_indices, :], env),
            (self.dones[batch_inds, env_indices] * (1 - self.timeouts[batch_inds, env_indices])).reshape(-1, 1),
            (extrinsic + self.gail.config.strength * gail.reshape(-1, 1)).astype(np.float32),
        )
        return ReplayBufferSamples(*tuple(map(self.to_torch, data)))


class ConstantRewardWrapper(VecEnvWrapper):
    """Adds a constant ``offset`` to the reward of every live (not parked) car-step: GAIL's control.

    A chance-level discriminator pays a nearly constant bonus (``softplus(0) = ln 2`` times
    the strength); training with this wrapper and no discriminator separates "imitation
    hurts" from "a constant offset hurts". ``infos[i]["extrinsic_reward"]`` keeps the env's own
    (put it outside a :class:`GailRewardWrapper`, which sets that key first).
    """

    def __init__(self, venv: VecEnv, offset: float) -> None:
        super().__init__(venv)
        if not np.isfinite(offset):
            raise ConfigError(f"reward_offset must be finite, got {offset!r}")
        self.offset = float(offset)

    def reset(self) -> np.ndarray:
        return self.venv.reset()

    def step_wait(self) -> tuple:
        obs, rewards, dones, infos = self.venv.step_wait()
        live = np.array([not info.get("parked", False) for info in infos])
        for info, r in zip(infos, rewards, strict=True):
            info.setdefault("extrinsic_reward", float(r))  # a GailRewardWrapper inside has set it already
        return obs, rewards + (self.offset * live).astype(rewards.dtype), dones, infos
