"""Behavioural cloning beside an SB3 learner, with ML-Agents' strength.

:class:`BehaviourCloningCallback` runs supervised steps on the demonstrations while
the RL algorithm trains (the paper applied BC during the first 5 M of 15 M steps).
The loss is the negative log-likelihood of the demonstrated actions under the
policy's action distribution; it works for PPO (``ActorCriticPolicy``) and SAC
(squashed Gaussian actor) alike. When the env is wrapped in ``VecNormalize``,
demonstrations are normalised with its current statistics before each step, as the
policy sees.

The strength works as in ML-Agents' BC module (docs/provenance.md, "ML-Agents GAIL and
BC"): BC has its own Adam optimiser whose learning rate is ``policy learning rate x
strength``, decayed linearly to 0 at ``until_timesteps``. The loss itself is not scaled:
Adam cancels a constant factor on a loss, so scaling it would make every strength the same.
"""

from __future__ import annotations

import numpy as np
import torch
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import unwrap_vec_normalize

from benchmarks.errors import ConfigError

_EPS = 1e-4  # keep squashed actions strictly inside (-1, 1) for atanh


def imitation_loss(model: BaseAlgorithm, obs: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
    """Mean negative log-likelihood of ``actions`` under ``model``'s policy at ``obs``."""
    policy = model.policy
    if hasattr(policy, "evaluate_actions"):  # PPO / A2C
        _, log_prob, _ = policy.evaluate_actions(obs, actions)
        return -log_prob.mean()
    actor = policy.actor  # SAC / TD3-style actor with a squashed Gaussian
    mean, log_std, kwargs = actor.get_action_dist_params(obs)
    dist = actor.action_dist.proba_distribution(mean, log_std, **kwargs)
    clipped = actions.clamp(-1 + _EPS, 1 - _EPS)
    return -dist.log_prob(clipped).mean()


def _policy_parameters(model: BaseAlgorithm) -> list[torch.nn.Parameter]:
    policy = model.policy
    return list(policy.actor.parameters()) if hasattr(policy, "actor") else list(policy.parameters())


class BehaviourCloningCallback(BaseCallback):
    """BC on demonstrations, learning rate ``learning_rate x strength`` decaying linearly to 0 at ``until_timesteps``.

    Args:
        observations: demonstration observations, raw (unnormalised).
        actions: demonstrated actions, in the policy's action scale ([-1, 1] for SB3 Box).
        strength: scales BC's learning rate (the paper used the GAIL strength).
        until_timesteps: env steps over which the learning rate decays to 0 (ML-Agents'
            ``steps``); BC stops there.
        learning_rate: the policy's (initial) learning rate, the base BC's is scaled from.
        every: env steps between BC rounds.
        gradient_steps: minibatches per round.
        batch_size: samples per minibatch.
        seed: minibatch sampling seed.

    Raises:
        ConfigError: a negative strength or learning rate, or ``until_timesteps`` < 1.
    """

    def __init__(
        self,
        observations: np.ndarray,
        actions: np.ndarray,
        strength: float,
        until_timesteps: int,
        learning_rate: float = 3e-4,
        every: int = 1000,
        gradient_steps: int = 10,
        batch_size: int = 256,
        seed: int = 0,
    ) -> None:
        super().__init__()
        if not strength >= 0 or not learning_rate > 0:
            raise ConfigError(
                f"bc strength must be >= 0 and the learning rate > 0, got {strength!r} and {learning_rate!r}"
            )
        if until_timesteps < 1:
            raise ConfigError(
                f"bc until_timesteps must be >= 1 (the steps its learning rate decays over), got {until_timesteps!r}"
            )
        self.observations = np.asarray(observations, dtype=np.float32)
        self.actions = np.asarray(actions, dtype=np.float32)
        self.strength = strength
        self.until_timesteps = until_timesteps
        self.every = every
        self.gradient_steps = gradient_steps
        self.batch_size = batch_size
        self.learning_rate = learning_rate
        self.rng = np.random.default_rng(seed)
        self.optimizer: torch.optim.Optimizer | None = None
        self.losses: list[float] = []
        self.learning_rates: list[float] = []
        self._last_round = 0

    def _on_training_start(self) -> None:
        self.optimizer = torch.optim.Adam(_policy_parameters(self.model), lr=self.learning_rate)

    def _on_step(self) -> bool:
        t = self.num_timesteps
        if t <= self.until_timesteps and t - self._last_round >= self.every:
            self._last_round = t
            self.bc_round()
        return True

    def current_learning_rate(self) -> float:
        """``learning_rate x strength x (1 - t / until_timesteps)`` at the model's step ``t``, at least 0."""
        t = self.model.num_timesteps if self.model is not None else 0
        return self.learning_rate * self.strength * max(0.0, 1.0 - t / self.until_timesteps)

    def bc_round(self) -> float:
        """Run ``gradient_steps`` BC minibatches now, at :meth:`current_learning_rate`; returns the mean loss."""
        if self.optimizer is None:
            self._on_training_start()
        lr = self.current_learning_rate()
        for group in self.optimizer.param_groups:
            group["lr"] = lr
        self.learning_rates.append(lr)
        normalizer = unwrap_vec_normalize(self.model.get_env()) if self.model.get_env() is not None else None
        losses = []
        for _ in range(self.gradient_steps):
            idx = self.rng.integers(0, len(self.observations), self.batch_size)
            obs = self.observations[idx]
            if normalizer is not None:
                obs = normalizer.normalize_obs(obs)
            obs_t = torch.as_tensor(obs, dtype=torch.float32, device=self.model.device)
            act_t = torch.as_tensor(self.actions[idx], device=self.model.device)
            loss = imitation_loss(self.model, obs_t, act_t)
            self.optimizer.zero_grad()
            loss.backward()
            self.optimizer.step()
            losses.append(float(loss.detach()))
        self.losses.append(float(np.mean(losses)))
        if getattr(self.model, "_logger", None) is not None:  # set once learn() has started
            self.logger.record("bc/loss", self.losses[-1])
        return self.losses[-1]
