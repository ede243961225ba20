"""Stable-Baselines3 policies in weights-only model files, rebuilt without SB3's zip loader.

SB3's ``BaseAlgorithm.load`` reads a zip whose ``data`` entry is JSON with
cloudpickled values (``stable_baselines3/common/save_util.py``: ``json_to_data`` calls
``cloudpickle.loads``), so loading a tampered zip runs its code; only its
``policy.pth`` goes through ``torch.load(weights_only=True)``. Here a policy is stored
as its ``state_dict`` (:mod:`benchmarks.learners.modelio`) plus a plain config: the
algorithm name, the observation and action spaces, and the policy keyword arguments
as plain data. Loading rebuilds the policy class from that config and loads the
state dict. Optional :class:`~stable_baselines3.common.vec_env.VecNormalize`
observation statistics are stored beside the weights and applied by the predictor.

Supported: the ``MlpPolicy`` of PPO, A2C, SAC and TD3, on ``Box`` / ``Discrete`` /
``MultiDiscrete`` / ``MultiBinary`` spaces; features extractors ``flatten`` and
``shared_mlp`` (:class:`SharedMlpExtractor`, a backbone shared by actor and critic).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import A2C, PPO, SAC, TD3
from stable_baselines3.common.distributions import (
    CategoricalDistribution,
    DiagGaussianDistribution,
    SquashedDiagGaussianDistribution,
)
from stable_baselines3.common.policies import ActorCriticPolicy, BasePolicy
from stable_baselines3.common.preprocessing import is_image_space
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor, FlattenExtractor
from stable_baselines3.sac.policies import SACPolicy
from torch import nn

from benchmarks.errors import ModelFileError
from benchmarks.learners.modelio import (
    check_state_shapes,
    load_model,
    meta_state_shapes,
    save_model,
)

KIND = "sb3-policy"

ACTIVATIONS: dict[str, type[nn.Module]] = {"tanh": nn.Tanh, "relu": nn.ReLU, "elu": nn.ELU, "leaky_relu": nn.LeakyReLU}


def _algorithms() -> dict[str, Any]:
    return {"PPO": PPO, "A2C": A2C, "SAC": SAC, "TD3": TD3}


class SharedMlpExtractor(BaseFeaturesExtractor):
    """An MLP feature backbone; with ``share_features_extractor=True`` actor and critic share it.

    Args:
        observation_space: a flat ``Box``.
        hidden: layer sizes; the last one is the feature size.
        activation: a key of :data:`ACTIVATIONS`.
    """

    def __init__(
        self, observation_space: gym.spaces.Box, hidden: tuple[int, ...] = (64, 64), activation: str = "tanh"
    ) -> None:
        hidden = tuple(int(h) for h in hidden)
        super().__init__(observation_space, features_dim=hidden[-1])
        layers: list[nn.Module] = []
        size = int(np.prod(observation_space.shape))
        for h in hidden:
            layers += [nn.Linear(size, h), ACTIVATIONS[activation]()]
            size = h
        self.net = nn.Sequential(nn.Flatten(), *layers)

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        """Features of a batch of observations."""
        return self.net(observations)


EXTRACTORS: dict[str, type[BaseFeaturesExtractor]] = {"flatten": FlattenExtractor, "shared_mlp": SharedMlpExtractor}


# ----------------------------------------------------------------- spaces
def space_to_config(space: gym.Space) -> dict[str, Any]:
    """A Gymnasium space as plain JSON data.

    Raises:
        ModelFileError: the space type is not supported.
    """
    if isinstance(space, gym.spaces.Box):
        return {
            "type": "Box",
            "low": space.low.tolist(),
            "high": space.high.tolist(),
            "shape": list(space.shape),
            "dtype": str(space.dtype),
        }
    if isinstance(space, gym.spaces.Discrete):
        return {"type": "Discrete", "n": int(space.n), "start": int(space.start)}
    if isinstance(space, gym.spaces.MultiDiscrete):
        return {"type": "MultiDiscrete", "nvec": space.nvec.tolist()}
    if isinstance(space, gym.spaces.MultiBinary):
        return {"type": "MultiBinary", "n": space.n if isinstance(space.n, int) else list(space.n)}
    raise ModelFileError(
        f"cannot store a policy for space {space!r}; supported: Box, Discrete, MultiDiscrete, MultiBinary"
    )


def space_from_config(cfg: Mapping[str, Any]) -> gym.Space:
    """Inverse of :func:`space_to_config`.

    Raises:
        ModelFileError: unknown or malformed space config.
    """
    try:
        kind = cfg["type"]
        if kind == "Box":
            return gym.spaces.Box(
                low=np.array(cfg["low"], dtype=cfg["dtype"]).reshape(cfg["shape"]),
                high=np.array(cfg["high"], dtype=cfg["dtype"]).reshape(cfg["shape"]),
                dtype=np.dtype(cfg["dtype"]),
            )
        if kind == "Discrete":
            return gym.spaces.Discrete(int(cfg["n"]), start=int(cfg.get("start", 0)))
        if kind == "MultiDiscrete":
            return gym.spaces.MultiDiscrete(cfg["nvec"])
        if kind == "MultiBinary":
            return gym.spaces.MultiBinary(cfg["n"])
    except (KeyError, TypeError, ValueError) as exc:
        raise ModelFileError(f"malformed space config {dict(cfg)!r}: {exc}") from exc
    raise ModelFileError(
        f"unknown space type {cfg.get('type')!r}; expected Box, Discrete, MultiDiscrete or MultiBinary"
    )


# --------------------------------------------------------- policy kwargs
def policy_kwargs_from_config(cfg: Mapping[str, Any]) -> dict[str, Any]:
    """SB3 ``policy_kwargs`` from plain data.

    Recognised keys: ``net_arch`` (list or dict of lists), ``activation`` (a key of
    :data:`ACTIVATIONS`), ``features_extractor`` (``{"name": "flatten"|"shared_mlp",
    "kwargs": {...}}``), and any other plain keyword of the policy class
    (``share_features_extractor``, ``log_std_init``, ``ortho_init``, ...).
    """
    cfg = dict(cfg)
    kwargs: dict[str, Any] = {}
    if "activation" in cfg:
        name = cfg.pop("activation")
        if name not in ACTIVATIONS:
            raise ModelFileError(f"unknown activation {name!r}; expected one of {sorted(ACTIVATIONS)}")
        kwargs["activation_fn"] = ACTIVATIONS[name]
    if "features_extractor" in cfg:
        fx = dict(cfg.pop("features_extractor"))
        extractors = EXTRACTORS
        if fx.get("name") not in extractors:
            raise ModelFileError(f"unknown features extractor {fx.get('name')!r}; expected one of {sorted(extractors)}")
        kwargs["features_extractor_class"] = extractors[fx["name"]]
        kw = dict(fx.get("kwargs", {}))
        if "hidden" in kw:
            kw["hidden"] = tuple(kw["hidden"])
        kwargs["features_extractor_kwargs"] = kw
    for key, value in cfg.items():
        if not isinstance(value, int | float | str | bool | list | dict | type(None)):
            raise ModelFileError(f"policy config {key}={value!r} is not plain data")
        kwargs[key] = value
    return kwargs


def make_model(algo: str, env: Any, policy_config: Mapping[str, Any], **algo_kwargs: Any) -> Any:
    """A new SB3 model of ``algo`` ("PPO", "SAC", ...) with ``MlpPolicy`` built from plain config."""
    algos = _algorithms()
    if algo not in algos:
        raise ValueError(f"unknown algorithm {algo!r}; expected one of {sorted(algos)}")
    return algos[algo]("MlpPolicy", env, policy_kwargs=policy_kwargs_from_config(policy_config), **algo_kwargs)


# ------------------------------------------------------------ save/load
def save_policy(
    directory: str | Path,
    model: Any,
    policy_config: Mapping[str, Any],
    *,
    name: str = "policy",
    vec_normalize: Any = None,
    extra: Mapping[str, Any] | None = None,
) -> Path:
    """Save an SB3 model's policy weights (and VecNormalize statistics) weights-only.

    Args:
        directory: model directory.
        model: a trained SB3 algorithm (its ``policy`` is saved, not the optimiser).
        policy_config: the plain config it was built from (see :func:`make_model`).
        name: file stem.
        vec_normalize: optional ``VecNormalize`` whose observation statistics the
            policy expects.
        extra: more plain metadata to store in the config (e.g. the hierarchy's interval).

    Returns:
        The metadata path.
    """
    algo = type(model).__name__
    tensors: dict[str, torch.Tensor] = {f"policy.{k}": v for k, v in model.policy.state_dict().items()}
    config: dict[str, Any] = {
        "algo": algo,
        "policy_config": dict(policy_config),
        "observation_space": space_to_config(model.observation_space),
        "action_space": space_to_config(model.action_space),
        "extra": dict(extra or {}),
        "vec_normalize": None,
    }
    if vec_normalize is not None:
        if isinstance(vec_normalize.obs_rms, dict):
            raise ModelFileError("dict-observation VecNormalize statistics are not supported yet")
        tensors["vecnorm.obs_mean"] = torch.as_tensor(vec_normalize.obs_rms.mean)
        tensors["vecnorm.obs_var"] = torch.as_tensor(vec_normalize.obs_rms.var)
        config["vec_normalize"] = {
            "norm_obs": bool(vec_normalize.norm_obs),
            "norm_reward": bool(vec_normalize.norm_reward),
            "clip_obs": float(vec_normalize.clip_obs),
            "clip_reward": float(vec_normalize.clip_reward),
            "epsilon": float(vec_normalize.epsilon),
            "gamma": float(vec_normalize.gamma),
            "obs_count": float(vec_normalize.obs_rms.count),
            "ret_mean": float(np.asarray(vec_normalize.ret_rms.mean).reshape(-1)[0]),
            "ret_var": float(np.asarray(vec_normalize.ret_rms.var).reshape(-1)[0]),
            "ret_count": float(vec_normalize.ret_rms.count),
        }
    return save_model(directory, name, tensors, kind=KIND, config=config)


INFERENCE_PREFIXES: dict[str, tuple[str, ...]] = {
    "PPO": ("features_extractor.", "pi_features_extractor.", "mlp_extractor.policy_net.", "action_net.", "log_std"),
    "A2C": ("features_extractor.", "pi_features_extractor.", "mlp_extractor.policy_net.", "action_net.", "log_std"),
    "SAC": ("actor.",),
    "TD3": ("actor.",),
}
"""Per algorithm, the policy parameters that acting needs: no critics or value heads."""


def export_inference(src: str | Path, dst: str | Path, name: str = "policy") -> Path:
    """Copy a saved policy without the parameters acting does not need (critics, value heads).

    The copy acts identically (deterministic or not) and is a third to a half of the size,
    small enough to publish beside results. It cannot be trained further. Its config
    says ``"inference_only": true``.

    Returns:
        The metadata path of the copy.
    """
    loaded = load_model(src, name, kind=KIND)
    algo = loaded.config.get("algo")
    if algo not in INFERENCE_PREFIXES:
        raise ModelFileError(
            f"{src}/{name}.json: unknown algorithm {algo!r}; expected one of {sorted(INFERENCE_PREFIXES)}"
        )
    keep = tuple(f"policy.{p}" for p in INFERENCE_PREFIXES[algo])
    tensors = {k: v for k, v in loaded.tensors.items() if k.startswith(keep) or not k.startswith("policy.")}
    return save_model(dst, name, tensors, kind=KIND, config={**loaded.config, "inference_only": True})


def _deterministic_head(policy: Any) -> Any:
    """The policy's deterministic action as one function of the observation tensor, or ``None``.

    SB3's ``_predict(obs, deterministic=True)`` builds a torch distribution only to take
    its mode. The mode is a plain function of the actor's output, computed here by the
    same torch operations in the same order, so the result is bit for bit SB3's:

    - PPO / A2C with a Gaussian head: the distribution's mean is ``action_net(latent)``.
    - PPO / A2C with a categorical head: ``argmax`` of ``softmax(logits - logsumexp(logits))``,
      which is how ``torch.distributions.Categorical`` forms ``probs``.
    - SAC without gSDE: ``tanh`` of the actor's mean (``mu(latent_pi)``).

    The function returns the action and the distribution's parameter tensor (mean or
    logits): a NaN there is refused by torch's argument check on SB3's path, so the
    caller takes that path then, for the same error. Anything else (TD3, gSDE, image
    or dict observations) gets ``None``: SB3's own path.
    """
    if not isinstance(policy.observation_space, gym.spaces.Box) or is_image_space(policy.observation_space):
        return None
    if isinstance(policy, ActorCriticPolicy) and not policy.use_sde:
        dist = type(policy.action_dist)

        def latent(obs: torch.Tensor) -> torch.Tensor:
            features = BasePolicy.extract_features(policy, obs, policy.pi_features_extractor)
            return policy.action_net(policy.mlp_extractor.forward_actor(features))

        if dist is DiagGaussianDistribution:

            def mean(obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
                mean_actions = latent(obs)
                return mean_actions, mean_actions

            return mean
        if dist is CategoricalDistribution:

            def mode(obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
                logits = latent(obs)
                probs = torch.softmax(logits - logits.logsumexp(dim=-1, keepdim=True), dim=-1)
                return torch.argmax(probs, dim=1), logits

            return mode
        return None
    if isinstance(policy, SACPolicy) and not policy.actor.use_sde:
        actor = policy.actor
        if type(actor.action_dist) is not SquashedDiagGaussianDistribution:
            return None

        def squashed_mean(obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
            features = actor.extract_features(obs, actor.features_extractor)
            mean_actions = actor.mu(actor.latent_pi(features))
            return torch.tanh(mean_actions), mean_actions

        return squashed_mean
    return None


class SB3Predictor:
    """A rebuilt SB3 policy with the agent protocol's ``predict``.

    Attributes:
        policy: the SB3 policy module (e.g. ``ActorCriticPolicy``), in eval mode.
        algo: the algorithm it was trained with.
        config: the stored config (spaces, policy config, extra, VecNormalize settings).
    """

    def __init__(
        self, policy: Any, algo: str, config: dict[str, Any], obs_mean: np.ndarray | None, obs_var: np.ndarray | None
    ) -> None:
        self.policy = policy
        self.algo = algo
        self.config = config
        self._obs_mean, self._obs_var = obs_mean, obs_var
        vn = config.get("vec_normalize") or {}
        self._clip = float(vn.get("clip_obs", np.inf))
        self._eps = float(vn.get("epsilon", 1e-8))
        self._head = _deterministic_head(policy) if policy.device.type == "cpu" else None

    def normalize(self, observation: Any) -> np.ndarray:
        """Apply the stored VecNormalize observation statistics (identity without them)."""
        obs = np.asarray(observation, dtype=np.float32)
        if self._obs_mean is None:
            return obs
        return np.clip((obs - self._obs_mean) / np.sqrt(self._obs_var + self._eps), -self._clip, self._clip).astype(
            np.float32
        )

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """SB3's ``policy.predict`` on the normalised observation, bit for bit.

        The policy stays in eval mode, so SB3's per-call ``set_training_mode(False)``, a
        walk over every submodule that cost a fifth of a racing evaluation, is skipped.
        A deterministic action of a PPO, A2C or SAC policy on a CPU ``Box`` observation
        comes straight from the actor (:func:`_deterministic_head`), without the torch
        distribution SB3 builds around it; everything else is SB3's ``predict`` step for
        step (same tensors, same clipping).
        """
        policy = self.policy
        obs = self.normalize(observation)
        if policy.training:
            return policy.predict(obs, state, episode_start, deterministic)
        head = self._head if deterministic else None
        space = policy.observation_space
        if head is None or obs.shape[-len(space.shape) :] != space.shape or obs.ndim > len(space.shape) + 1:
            return self._sb3_predict(obs, state, deterministic)  # SB3's path, and its shape errors
        # As obs_to_tensor: a copy, one batch dimension, torch.as_tensor (preprocess_obs then casts to float).
        obs_tensor = torch.as_tensor(np.array(obs).reshape((-1, *space.shape)))
        with torch.no_grad():
            actions, params = head(obs_tensor)
        if bool(torch.isnan(params).any()):
            return self._sb3_predict(obs, state, deterministic)  # torch's distribution refuses NaN: the same error
        return self._postprocess(actions, obs.ndim > len(space.shape)), state

    def _sb3_predict(self, obs: np.ndarray, state: Any, deterministic: bool) -> tuple[np.ndarray, Any]:
        """SB3's ``predict`` step for step, without its ``set_training_mode`` walk."""
        policy = self.policy
        obs_tensor, vectorized = policy.obs_to_tensor(obs)
        with torch.no_grad():
            actions = policy._predict(obs_tensor, deterministic=deterministic)
        return self._postprocess(actions, vectorized), state

    def _postprocess(self, actions: torch.Tensor, vectorized: bool) -> np.ndarray:
        """SB3's ``predict`` after the forward pass: reshape, unscale or clip, drop the batch dimension."""
        policy = self.policy
        actions = actions.cpu().numpy().reshape((-1, *policy.action_space.shape))
        if isinstance(policy.action_space, gym.spaces.Box):
            if policy.squash_output:
                actions = policy.unscale_action(actions)
            else:
                actions = np.clip(actions, policy.action_space.low, policy.action_space.high)
        return actions if vectorized else actions.squeeze(axis=0)


def load_policy(directory: str | Path, name: str = "policy") -> SB3Predictor:
    """Rebuild a policy saved by :func:`save_policy`; nothing is unpickled.

    Raises:
        ModelFileError: the file is missing, corrupt or foreign, or its config does
            not rebuild a policy whose parameters match the stored tensors.
    """
    loaded = load_model(directory, name, kind=KIND)
    cfg = loaded.config
    algos = _algorithms()
    algo = cfg.get("algo")
    if algo not in algos:
        raise ModelFileError(f"{directory}/{name}.json: unknown algorithm {algo!r}; expected one of {sorted(algos)}")
    state = {k[len("policy.") :]: v for k, v in loaded.tensors.items() if k.startswith("policy.")}
    inference_only = bool(cfg.get("inference_only", False))
    try:
        obs_space = space_from_config(cfg["observation_space"])
        act_space = space_from_config(cfg["action_space"])
        kwargs = policy_kwargs_from_config(cfg.get("policy_config", {}))
        policy_cls = algos[algo].policy_aliases["MlpPolicy"]
        # The config is checked against the stored tensors on torch's meta device first, so
        # an edited config (say net_arch [200000, 200000]) is refused before anything is allocated.
        meta_cls = type(
            f"Meta{policy_cls.__name__}", (policy_cls,), {"device": property(lambda self: torch.device("meta"))}
        )
        expected = meta_state_shapes(lambda: meta_cls(obs_space, act_space, lambda _: 0.0, **kwargs))
        check_state_shapes(
            expected,
            state,
            source=f"{directory}/{name}.safetensors",
            may_be_missing=(lambda k: not k.startswith(INFERENCE_PREFIXES[algo])) if inference_only else None,
        )
        policy = policy_cls(obs_space, act_space, lambda _: 0.0, **kwargs)
    except (KeyError, TypeError, ValueError) as exc:
        raise ModelFileError(f"{directory}/{name}.json: cannot rebuild the policy from its config: {exc}") from exc
    try:
        result = policy.load_state_dict(state, strict=not inference_only)
    except RuntimeError as exc:
        raise ModelFileError(f"{directory}/{name}.safetensors does not match its config's policy: {exc}") from exc
    if inference_only:  # only the parameters acting does not need may be missing
        needed = [k for k in result.missing_keys if k.startswith(INFERENCE_PREFIXES[algo])]
        if result.unexpected_keys or needed:
            raise ModelFileError(
                f"{directory}/{name}.safetensors does not match its config's policy: missing {needed}, "
                f"unexpected {list(result.unexpected_keys)}"
            )
    policy.set_training_mode(False)
    mean = loaded.tensors.get("vecnorm.obs_mean")
    var = loaded.tensors.get("vecnorm.obs_var")
    return SB3Predictor(
        policy,
        algo,
        cfg,
        None if mean is None else mean.numpy(),
        None if var is None else var.numpy(),
    )
