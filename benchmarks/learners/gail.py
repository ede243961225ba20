"""GAIL (Ho & Ermon, 2016) on top of Stable-Baselines3, small enough to read in one sitting.

The ``imitation`` library cannot be installed beside our stack (it pins gymnasium
0.29), so GAIL is written here:

- :class:`Discriminator`: an MLP ``(observation, action) -> logit``, trained to tell
  demonstrations (label 1) from the learner's own samples (label 0) with binary
  cross-entropy plus a gradient penalty on interpolated samples (the stabiliser
  ML-Agents uses too).
- :class:`GailRewardWrapper`: a ``VecEnvWrapper`` that adds
  ``strength x r_gail(s, a)`` to the env's (extrinsic) reward, where
  ``r_gail = -log(1 - D(s, a))``. It keeps the learner's recent ``(s, a)`` pairs and
  updates the discriminator every ``update_every`` vector steps, so discriminator
  and policy updates interleave whatever the algorithm (PPO or SAC).

Put it *inside* ``VecNormalize``: the discriminator then sees raw observations, the
same as the demonstrations, and the normaliser scales the combined reward.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper
from torch import nn


@dataclass(frozen=True)
class GailConfig:
    """Hyperparameters of the GAIL reward.

    Attributes:
        strength: weight of the GAIL reward added to the extrinsic one (the
            extrinsic keeps strength 1.0, as in the paper's configs).
        hidden: widths of the discriminator's hidden layers.
        learning_rate: Adam learning rate of the discriminator.
        batch_size: samples per class per discriminator minibatch.
        update_every: vector steps between discriminator updates.
        updates_per_round: minibatches per update.
        buffer_size: learner (s, a) pairs kept for discriminator training.
        gradient_penalty: weight of the zero-centred gradient penalty on
            interpolates of demonstration and learner samples (0 disables it).
    """

    strength: float = 0.1
    hidden: tuple[int, ...] = (128, 128)
    learning_rate: float = 3e-4
    batch_size: int = 256
    update_every: int = 256
    updates_per_round: int = 4
    buffer_size: int = 50_000
    gradient_penalty: float = 0.1


class Discriminator(nn.Module):
    """``(observation, action) -> logit`` that the sample came from the demonstrations."""

    def __init__(self, obs_dim: int, act_dim: int, hidden: tuple[int, ...] = (128, 128)) -> None:
        super().__init__()
        layers: list[nn.Module] = []
        width = obs_dim + act_dim
        for h in hidden:
            layers += [nn.Linear(width, h), nn.Tanh()]
            width = h
        layers.append(nn.Linear(width, 1))
        self.net = nn.Sequential(*layers)

    def forward(self, obs: torch.Tensor, act: torch.Tensor) -> torch.Tensor:
        """Logits of shape ``(batch,)``."""
        return self.net(torch.cat([obs, act], dim=-1)).squeeze(-1)

    def reward(self, obs: np.ndarray, act: np.ndarray) -> np.ndarray:
        """``-log(1 - D(s, a))``: high where the pair looks like a demonstration."""
        with torch.no_grad():
            logits = self(torch.as_tensor(obs, dtype=torch.float32), torch.as_tensor(act, dtype=torch.float32))
            # -log(1 - sigmoid(x)) = softplus(x), computed stably.
            return nn.functional.softplus(logits).numpy()


class GailTrainer:
    """Owns a discriminator, its optimiser and the demonstrations; one call = one update round."""

    def __init__(
        self, expert_obs: np.ndarray, expert_act: np.ndarray, config: GailConfig, seed: int = 0
    ) -> None:
        if len(expert_obs) != len(expert_act) or len(expert_obs) == 0:
            raise ValueError(
                f"demonstrations need as many observations as actions, and at least one; "
                f"got {len(expert_obs)} observations and {len(expert_act)} actions"
            )
        torch.manual_seed(seed)
        self.config = config
        self.rng = np.random.default_rng(seed)
        self.expert_obs = np.asarray(expert_obs, dtype=np.float32)
        self.expert_act = np.asarray(expert_act, dtype=np.float32)
        self.discriminator = Discriminator(self.expert_obs.shape[1], self.expert_act.shape[1], config.hidden)
        self.optimizer = torch.optim.Adam(self.discriminator.parameters(), lr=config.learning_rate)
        self.last_loss = float("nan")

    def update(self, policy_obs: np.ndarray, policy_act: np.ndarray, rounds: int | None = None) -> float:
        """Train on demonstrations vs ``policy_*`` samples; returns the mean loss."""
        cfg = self.config
        losses = []
        for _ in range(rounds or cfg.updates_per_round):
            e = self.rng.integers(0, len(self.expert_obs), cfg.batch_size)
            p = self.rng.integers(0, len(policy_obs), cfg.batch_size)
            eo, ea = torch.as_tensor(self.expert_obs[e]), torch.as_tensor(self.expert_act[e])
            po = torch.as_tensor(policy_obs[p], dtype=torch.float32)
            pa = torch.as_tensor(policy_act[p], dtype=torch.float32)
            bce = nn.functional.binary_cross_entropy_with_logits
            d_e, d_p = self.discriminator(eo, ea), self.discriminator(po, pa)
            loss = bce(d_e, torch.ones_like(d_e)) + bce(d_p, torch.zeros_like(d_p))
            if cfg.gradient_penalty > 0:
                alpha = torch.rand(cfg.batch_size, 1)
                mix_o = (alpha * eo + (1 - alpha) * po).requires_grad_(True)
                mix_a = (alpha * ea + (1 - alpha) * pa).requires_grad_(True)
                out = self.discriminator(mix_o, mix_a)
                grads = torch.autograd.grad(out.sum(), [mix_o, mix_a], create_graph=True)
                norm = torch.cat(grads, dim=-1).norm(dim=-1)
                loss = loss + cfg.gradient_penalty * (norm**2).mean()  # zero-centred penalty
            self.optimizer.zero_grad()
            loss.backward()
            self.optimizer.step()
            losses.append(float(loss.detach()))
        self.last_loss = float(np.mean(losses))
        return self.last_loss


class GailRewardWrapper(VecEnvWrapper):
    """Adds ``strength x r_gail`` to every reward and trains the discriminator as it goes.

    ``infos[i]["gail_reward"]`` holds the unweighted GAIL reward of each step and
    ``infos[i]["extrinsic_reward"]`` the env's own, so both can be logged.
    """

    def __init__(self, venv: VecEnv, trainer: GailTrainer) -> None:
        super().__init__(venv)
        self.trainer = trainer
        cfg = trainer.config
        obs_dim = int(np.prod(venv.observation_space.shape))
        act_dim = int(np.prod(venv.action_space.shape))
        self._obs_buf = np.zeros((cfg.buffer_size, obs_dim), dtype=np.float32)
        self._act_buf = np.zeros((cfg.buffer_size, act_dim), dtype=np.float32)
        self._filled = 0
        self._cursor = 0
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
        gail = self.trainer.discriminator.reward(prev, self._actions)
        self._remember(prev, self._actions)
        self._steps += 1
        cfg = self.trainer.config
        if self._steps % cfg.update_every == 0 and self._filled >= cfg.batch_size:
            self.trainer.update(self._obs_buf[: self._filled], self._act_buf[: self._filled])
        for i, info in enumerate(infos):
            info["gail_reward"] = float(gail[i])
            info["extrinsic_reward"] = float(rewards[i])
        self._last_obs = obs
        return obs, rewards + cfg.strength * gail.astype(rewards.dtype), dones, infos

    def _remember(self, obs: np.ndarray, act: np.ndarray) -> None:
        n, size = len(obs), len(self._obs_buf)
        idx = (self._cursor + np.arange(n)) % size
        self._obs_buf[idx], self._act_buf[idx] = obs, act
        self._cursor = int((self._cursor + n) % size)
        self._filled = min(self._filled + n, size)
