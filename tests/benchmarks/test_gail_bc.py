"""GAIL and BC on toy problems: the discriminator learns, the reward arrives, BC imitates."""

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from benchmarks.learners.bc import BehaviourCloningCallback, imitation_loss
from benchmarks.learners.gail import GailConfig, GailRewardWrapper, GailTrainer

torch.set_num_threads(1)


def expert_policy(obs):
    w = np.array([[0.8, -0.5, 0.3]], dtype=np.float32)
    return np.tanh(obs @ w.T)


def toy_data(n, seed):
    rng = np.random.default_rng(seed)
    obs = rng.normal(size=(n, 3)).astype(np.float32)
    return obs, expert_policy(obs), rng.uniform(-1, 1, size=(n, 1)).astype(np.float32)


def test_discriminator_separates_expert_from_random():
    obs, expert_act, _ = toy_data(4000, 0)
    trainer = GailTrainer(obs, expert_act, GailConfig(batch_size=128, learning_rate=1e-3), seed=0)
    policy_obs, _, random_act = toy_data(4000, 1)
    for _ in range(300):
        trainer.update(policy_obs, random_act, rounds=1)
    test_obs, test_expert, test_random = toy_data(1000, 2)
    r_expert = trainer.discriminator.reward(test_obs, test_expert)
    r_random = trainer.discriminator.reward(test_obs, test_random)
    # Reward -log(1-D) > log 2 means D > 0.5: "looks like a demonstration".
    accuracy = 0.5 * ((r_expert > np.log(2)).mean() + (r_random < np.log(2)).mean())
    assert accuracy > 0.75, accuracy  # 0.80 measured; chance is 0.5
    assert r_expert.mean() > r_random.mean()


@pytest.mark.parametrize("strength", [0.0, 0.5])
def test_gail_reward_reaches_the_learner_with_its_strength(strength):
    venv = DummyVecEnv([lambda: gym.make("Pendulum-v1")] * 2)
    obs, act, _ = toy_data(500, 0)
    trainer = GailTrainer(np.zeros((500, 3), np.float32), act, GailConfig(strength=strength, batch_size=32, update_every=8))
    wrapped = GailRewardWrapper(venv, trainer)
    wrapped.seed(0)
    wrapped.reset()
    rng = np.random.default_rng(0)
    for _ in range(20):
        _, rewards, _, infos = wrapped.step(rng.uniform(-2, 2, size=(2, 1)).astype(np.float32))
        for r, info in zip(rewards, infos, strict=True):
            assert info["gail_reward"] >= 0.0
            assert r == pytest.approx(info["extrinsic_reward"] + strength * info["gail_reward"], rel=1e-5)
    assert not np.isnan(trainer.last_loss)  # the discriminator trained in between


def demos(n=2000, seed=0):
    rng = np.random.default_rng(seed)
    obs = rng.normal(size=(n, 3)).astype(np.float32)
    return obs, expert_policy(obs).astype(np.float32)


@pytest.mark.parametrize("algo", [PPO, SAC])
def test_bc_lowers_the_imitation_loss(algo):
    venv = VecNormalize(DummyVecEnv([lambda: gym.make("Pendulum-v1")]), norm_reward=False)
    model = algo("MlpPolicy", venv, seed=0, device="cpu")
    obs, act = demos()
    callback = BehaviourCloningCallback(obs, act / 1.0, strength=1.0, until_timesteps=10**9, gradient_steps=60, batch_size=128)
    callback.init_callback(model)
    normalizer = venv

    def loss():
        with torch.no_grad():
            return float(imitation_loss(model, torch.as_tensor(normalizer.normalize_obs(obs)), torch.as_tensor(act)))

    before = loss()
    callback.bc_round()
    after = loss()
    assert after < before - 0.05, (before, after)


def test_bc_stops_after_its_share_of_the_budget():
    venv = DummyVecEnv([lambda: gym.make("Pendulum-v1")])
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=64, n_epochs=1, seed=0, device="cpu")
    obs, act = demos(256)
    callback = BehaviourCloningCallback(obs, act, strength=0.5, until_timesteps=128, every=32, gradient_steps=1, batch_size=32)
    model.learn(256, callback=callback)
    assert len(callback.losses) == 4  # rounds at 32, 64, 96, 128; none after
