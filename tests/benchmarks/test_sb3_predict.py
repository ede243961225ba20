"""SB3Predictor's deterministic fast path gives exactly SB3's own ``policy.predict``.

On the published models (racing sac_s0 and ppo_s0, near-accident ppo_s0 and hrl_s0's
mode policy) and a few hundred observations of real rollouts, one at a time and
batched; plus SB3 models of the other heads and SB3's errors on bad input.
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch

from benchmarks.learners import sb3

ROOT = Path(__file__).resolve().parents[2]
MODELS = {
    "racing/sac_s0": ("docs/results/racing/models/sac_s0", "racing/Oval-v0"),
    "racing/ppo_s0": ("docs/results/racing/models/ppo_s0", "racing/Oval-v0"),
    "nearaccident/ppo_s0": ("docs/results/nearaccident/models/Intersection-v0/ppo_s0", "nearaccident/Intersection-v0"),
    "nearaccident/hrl_s0": ("docs/results/nearaccident/models/Intersection-v0/hrl_s0", "nearaccident/Intersection-v0"),
}


def _racing_observations(steps: int = 60) -> np.ndarray:
    """Every car's observation over ``steps`` steps of a heuristic race (5 x steps rows)."""
    import racing
    from racing.heuristic import HeuristicDriver

    env = racing.parallel_env(track="oval")
    obs, _ = env.reset(seed=3)
    driver = HeuristicDriver()
    rows = []
    for _ in range(steps):
        batch = np.stack([obs[a] for a in env.agents])
        rows.append(batch)
        actions, _ = driver.predict(batch, deterministic=True)
        obs, *_ = env.step(dict(zip(env.agents, actions, strict=True)))
    return np.concatenate(rows)


def _nearaccident_observations(count: int = 300) -> np.ndarray:
    """``count`` observations of near-accident episodes under random actions."""
    import nearaccident  # noqa: F401  (registers the env IDs)

    env = gym.make("nearaccident/Intersection-v0")
    env.action_space.seed(0)
    obs, _ = env.reset(seed=0)
    rows = []
    while len(rows) < count:
        rows.append(obs)
        obs, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            obs, _ = env.reset()
    env.close()
    return np.stack(rows).astype(np.float32)


@pytest.fixture(scope="module")
def observations() -> dict[str, np.ndarray]:
    return {"racing": _racing_observations(), "nearaccident": _nearaccident_observations()}


def _sb3_reference(predictor: sb3.SB3Predictor, obs: np.ndarray) -> np.ndarray:
    """SB3's own ``policy.predict`` on the normalised observation."""
    return predictor.policy.predict(predictor.normalize(obs), deterministic=True)[0]


@pytest.mark.parametrize("name", list(MODELS))
def test_fast_path_is_sb3_predict_bit_for_bit(name, observations):
    directory, env_id = MODELS[name]
    predictor = sb3.load_policy(ROOT / directory)
    assert predictor._head is not None, f"{name} should take the fast path"
    obs = observations[env_id.split("/")[0]]
    assert len(obs) >= 300
    batched = predictor.predict(obs, deterministic=True)[0]
    expected = _sb3_reference(predictor, obs)
    assert batched.dtype == expected.dtype and batched.shape == expected.shape
    np.testing.assert_array_equal(batched, expected)
    for chunk in np.array_split(obs, len(obs) // 5):  # the self-play protocol's batches of 5 cars
        np.testing.assert_array_equal(predictor.predict(chunk)[0], _sb3_reference(predictor, chunk))
    for row in obs:
        single = predictor.predict(row, deterministic=True)[0]
        reference = _sb3_reference(predictor, row)
        assert single.shape == reference.shape
        np.testing.assert_array_equal(single, reference)


@pytest.mark.parametrize(
    ("algo", "env_id", "share"),
    [("A2C", "Pendulum-v1", True), ("PPO", "CartPole-v1", False), ("TD3", "Pendulum-v1", False)],
)
def test_other_heads_match_sb3(tmp_path, algo, env_id, share):
    """A2C's Gaussian, PPO's categorical head with separate extractors, TD3 (SB3's path)."""
    env = gym.make(env_id)
    config = {
        "features_extractor": {"name": "shared_mlp", "kwargs": {"hidden": [16]}},
        "share_features_extractor": share,
        "net_arch": {"pi": [8], "vf": [8], "qf": [8]},
    }
    if algo == "TD3":
        config = {"net_arch": {"pi": [8], "qf": [8]}}
    kwargs = {"TD3": {"learning_starts": 32, "batch_size": 32}, "PPO": {"n_steps": 64, "batch_size": 32}}
    model = sb3.make_model(algo, env, config, seed=0, device="cpu", **kwargs.get(algo, {"n_steps": 16}))
    model.learn(64)
    sb3.save_policy(tmp_path, model, config)
    predictor = sb3.load_policy(tmp_path)
    assert (predictor._head is None) == (algo == "TD3")
    obs = np.stack([env.observation_space.sample() for _ in range(200)]).astype(np.float32)
    np.testing.assert_array_equal(predictor.predict(obs)[0], _sb3_reference(predictor, obs))
    for row in obs[:50]:
        np.testing.assert_array_equal(predictor.predict(row)[0], _sb3_reference(predictor, row))


def test_stochastic_and_bad_input_take_sb3_path(observations):
    predictor = sb3.load_policy(ROOT / MODELS["racing/ppo_s0"][0])
    obs = observations["racing"][:20]
    torch.manual_seed(5)
    ours = predictor.predict(obs, deterministic=False)[0]
    torch.manual_seed(5)
    theirs = predictor.policy.predict(predictor.normalize(obs), deterministic=False)[0]
    np.testing.assert_array_equal(ours, theirs)
    assert not np.array_equal(ours, predictor.predict(obs)[0])  # sampled, not the mean
    plain = sb3.load_policy(ROOT / MODELS["nearaccident/ppo_s0"][0])
    with pytest.raises(ValueError, match="Unexpected observation shape"):
        plain.predict(np.zeros(3, dtype=np.float32))
    bad = obs[:2].copy()
    bad[0, 0] = np.nan
    with pytest.raises(ValueError, match="loc"):  # torch's Normal refuses a NaN mean, on either path
        predictor.policy.predict(predictor.normalize(bad), deterministic=True)
    with pytest.raises(ValueError, match="loc"):
        predictor.predict(bad)
