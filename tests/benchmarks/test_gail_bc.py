"""GAIL and BC on toy problems: the discriminator learns, the reward arrives, SAC relabels, BC's strength matters."""

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv, VecEnvWrapper, VecNormalize

from benchmarks.errors import ConfigError
from benchmarks.learners.bc import BehaviourCloningCallback, imitation_loss
from benchmarks.learners.gail import (
    HELDOUT,
    PARKED,
    TRAIN,
    ConstantRewardWrapper,
    GailConfig,
    GailReplayBuffer,
    GailRewardWrapper,
    GailTrainer,
    gail_reward,
)

torch.set_num_threads(1)


def expert_policy(obs):
    w = np.array([[0.8, -0.5, 0.3]], dtype=np.float32)
    return np.tanh(obs @ w.T)


def toy_data(n, seed):
    rng = np.random.default_rng(seed)
    obs = rng.normal(size=(n, 3)).astype(np.float32)
    return obs, expert_policy(obs), rng.uniform(-1, 1, size=(n, 1)).astype(np.float32)


def test_discriminator_with_actions_separates_expert_from_random_actions_held_out():
    obs, expert_act, _ = toy_data(4000, 0)  # the same states: only the actions tell them apart
    # Penalty weight 1: at 10 (the racing configs', where whole states differ) this fine, action-only
    # distinction stays near chance; tests/racing/test_agents.py checks the production config on racing.
    cfg = GailConfig(batch_size=64, learning_rate=1e-3, use_actions=True, gradient_penalty=1.0)
    trainer = GailTrainer(obs, expert_act, cfg, seed=0)
    policy_obs, _, random_act = toy_data(4000, 1)
    for _ in range(200):
        trainer.update(policy_obs, random_act, rounds=1)
    test_obs, _, test_random = toy_data(1000, 2)
    held = trainer.heldout(test_obs, test_random)  # vs the trainer's held-out tenth of the demonstrations
    assert held["heldout_accuracy"] > 0.8, held  # 0.849 measured
    assert held["heldout_logit_gap"] > 1.0, held
    assert held["heldout_expert_reward"] > np.log(2) > held["heldout_policy_reward"]


def test_states_only_discriminator_cannot_see_actions():
    obs, expert_act, random_act = toy_data(500, 0)
    trainer = GailTrainer(obs, expert_act, GailConfig(batch_size=64), seed=0)
    for _ in range(20):
        trainer.update(obs, random_act, rounds=1)
    np.testing.assert_array_equal(trainer.reward(obs, expert_act), trainer.reward(obs, random_act))


def test_gail_config_rejects_unknown_keys_and_values():
    with pytest.raises(ConfigError, match=r"unknown gail key\(s\) \['gradient_pen'\]; allowed"):
        GailConfig.from_dict({"gradient_pen": 10.0})
    with pytest.raises(ConfigError, match="gail.penalty must be one of"):
        GailConfig(penalty="zero")
    with pytest.raises(ConfigError, match="gail.reward must be one of"):
        GailConfig(reward="exp")


def test_centred_reward_is_the_logit_signed_by_the_discriminator_and_softplus_is_always_positive():
    rng = np.random.default_rng(0)
    expert = rng.normal(1.0, 1.0, size=(2000, 3)).astype(np.float32)  # states only, shifted apart
    policy = rng.normal(-1.0, 1.0, size=(2000, 3)).astype(np.float32)
    zeros = np.zeros((2000, 1), np.float32)
    trainer = GailTrainer(expert, zeros, GailConfig(batch_size=64, learning_rate=1e-3, reward="logit"), seed=0)
    for _ in range(60):
        trainer.update(policy, zeros, rounds=1)
    states = np.concatenate([expert, policy])
    d = trainer.discriminator.logits(states, np.zeros((4000, 1)))
    logit, soft = trainer.reward(states, np.zeros((4000, 1))), gail_reward(d, "softplus")
    np.testing.assert_allclose(logit, d, rtol=1e-6)
    np.testing.assert_allclose(soft - logit, np.logaddexp(0.0, -d), rtol=1e-4, atol=1e-5)  # softplus(D) - D
    assert soft.min() > 0.0  # softplus pays every step: partly a constant offset
    assert logit[:2000].mean() > 1.0 and logit[2000:].mean() < -1.0  # centred: signed by the discriminator
    held = trainer.heldout(policy[:500], zeros[:500])
    assert held["heldout_expert_reward"] > 0.0 > held["heldout_policy_reward"], held


@pytest.mark.parametrize("strength", [0.0, 0.5])
def test_gail_reward_reaches_the_learner_with_its_strength(strength):
    venv = DummyVecEnv([lambda: gym.make("Pendulum-v1")] * 2)
    obs, act, _ = toy_data(500, 0)
    trainer = GailTrainer(
        np.zeros((500, 3), np.float32), act, GailConfig(strength=strength, batch_size=32, update_every=8)
    )
    wrapped = GailRewardWrapper(venv, trainer)
    wrapped.seed(0)
    prev = wrapped.reset()
    rng = np.random.default_rng(0)
    for _ in range(40):
        expected = trainer.reward(prev, np.zeros((2, 1), np.float32))  # states only: the action is not read
        prev, rewards, _, infos = wrapped.step(rng.uniform(-2, 2, size=(2, 1)).astype(np.float32))
        for k, (r, info) in enumerate(zip(rewards, infos, strict=True)):
            assert info["gail_reward"] >= 0.0 and info["gail_role"] in (TRAIN, HELDOUT)
            assert r == pytest.approx(info["extrinsic_reward"] + strength * info["gail_reward"], rel=1e-5)
            if trainer.updates == 0:  # before the first update, the reward is that of the untouched discriminator
                assert info["gail_reward"] == pytest.approx(float(expected[k]), rel=1e-5)
    assert trainer.updates > 0 and not np.isnan(trainer.last_loss)  # the discriminator trained in between
    assert wrapped.heldout_samples.filled == 8 and wrapped.train_samples.filled == 72  # every 10th sample held out


class _Parks(VecEnvWrapper):
    """Marks slot 1 parked: reward 0 and ``info["parked"]``, as the racing VecEnv's ``on_finish="park"``."""

    def reset(self):
        return self.venv.reset()

    def step_wait(self):
        obs, rewards, dones, infos = self.venv.step_wait()
        rewards[1] = 0.0
        infos[1]["parked"] = True
        return obs, rewards, dones, infos


def test_parked_slots_get_no_gail_reward_or_offset_and_never_reach_the_discriminator():
    venv: VecEnv = _Parks(DummyVecEnv([lambda: gym.make("Pendulum-v1")] * 2))
    _, act, _ = toy_data(500, 0)
    trainer = GailTrainer(np.ones((500, 3), np.float32), act, GailConfig(strength=1.0, batch_size=8, update_every=4))
    wrapped = ConstantRewardWrapper(GailRewardWrapper(venv, trainer), offset=0.3)
    wrapped.seed(0)
    wrapped.reset()
    for _ in range(30):
        _, rewards, _, infos = wrapped.step(np.zeros((2, 1), np.float32))
        assert infos[1]["gail_reward"] == 0.0 and infos[1]["gail_role"] == PARKED and rewards[1] == 0.0
        assert infos[0]["gail_reward"] > 0.0
        assert rewards[0] == pytest.approx(infos[0]["extrinsic_reward"] + infos[0]["gail_reward"] + 0.3, rel=1e-5)
    inner = wrapped.venv
    assert inner.train_samples.filled + inner.heldout_samples.filled == 30  # slot 0's samples only


def _sac_with_gail_buffer(trainer, n_envs=2):
    venv = GailRewardWrapper(_Parks(DummyVecEnv([lambda: gym.make("Pendulum-v1")] * n_envs)), trainer, relabel=True)
    return SAC(
        "MlpPolicy",
        venv,
        seed=0,
        device="cpu",
        learning_starts=50,
        batch_size=16,
        buffer_size=2000,
        replay_buffer_class=GailReplayBuffer,
        replay_buffer_kwargs={"gail": trainer},
    )


def test_sac_buffer_keeps_extrinsic_rewards_and_relabels_with_the_current_discriminator():
    obs, act, random_act = toy_data(500, 0)
    trainer = GailTrainer(obs, act, GailConfig(strength=0.5, batch_size=16, update_every=1, learning_rate=1e-3))
    model = _sac_with_gail_buffer(trainer)
    seen = []
    from stable_baselines3.common.callbacks import BaseCallback

    class Check(BaseCallback):
        def _on_step(self):
            seen.extend(zip(self.locals["rewards"], (i["extrinsic_reward"] for i in self.locals["infos"]), strict=True))
            return True

    model.learn(120, callback=Check())
    buf = model.replay_buffer
    assert trainer.updates == buf.samples_drawn > 0  # one discriminator update per sampled minibatch
    r, ext = (np.array(x) for x in zip(*seen, strict=True))
    np.testing.assert_array_equal(r, ext)  # the env step's reward is extrinsic only
    np.testing.assert_allclose(
        np.sort(buf.rewards[: buf.pos].ravel()), np.sort(ext), rtol=1e-6
    )  # and so is what is stored
    assert (buf.roles[: buf.pos, 1] == PARKED).all() and set(buf.roles[: buf.pos, 0]) == {TRAIN, HELDOUT}

    inds, envs = np.arange(buf.pos), np.zeros(buf.pos, dtype=int)
    before = buf.relabelled(inds, envs).rewards.numpy().ravel()
    raw = buf.observations[inds, 0]
    np.testing.assert_allclose(
        before, buf.rewards[inds, 0] + 0.5 * trainer.reward(raw, buf.actions[inds, 0]), rtol=1e-5, atol=1e-6
    )
    for _ in range(20):
        trainer.update(obs[:100], random_act[:100], rounds=1)
    after = buf.relabelled(inds, envs)
    np.testing.assert_array_equal(after.observations.numpy(), raw)  # the same stored transitions (no VecNormalize here)
    assert np.abs(after.rewards.numpy().ravel() - before).max() > 1e-3  # ... relabelled by the changed discriminator
    np.testing.assert_allclose(
        after.rewards.numpy().ravel(),
        buf.rewards[inds, 0] + 0.5 * trainer.reward(raw, buf.actions[inds, 0]),
        rtol=1e-5,
        atol=1e-6,
    )
    parked = buf.relabelled(inds, np.ones(buf.pos, dtype=int)).rewards.numpy().ravel()
    np.testing.assert_array_equal(parked, buf.rewards[inds, 1])  # parked slot: no GAIL reward


def demos(n=2000, seed=0):
    rng = np.random.default_rng(seed)
    obs = rng.normal(size=(n, 3)).astype(np.float32)
    return obs, expert_policy(obs).astype(np.float32)


@pytest.mark.parametrize("algo", [PPO, SAC])
def test_bc_lowers_the_imitation_loss(algo):
    venv = VecNormalize(DummyVecEnv([lambda: gym.make("Pendulum-v1")]), norm_reward=False)
    model = algo("MlpPolicy", venv, seed=0, device="cpu")
    obs, act = demos()
    callback = BehaviourCloningCallback(
        obs, act, strength=1.0, until_timesteps=10**9, learning_rate=3e-4, gradient_steps=60, batch_size=128
    )
    callback.init_callback(model)
    normalizer = venv

    def loss():
        with torch.no_grad():
            return float(imitation_loss(model, torch.as_tensor(normalizer.normalize_obs(obs)), torch.as_tensor(act)))

    before = loss()
    callback.bc_round()
    after = loss()
    assert after < before - 0.05, (before, after)


def _bc_update(algo, strength):
    """The parameter change of one BC round from the same seeded start."""
    venv = DummyVecEnv([lambda: gym.make("Pendulum-v1")])
    model = algo("MlpPolicy", venv, seed=0, device="cpu")
    obs, act = demos()
    callback = BehaviourCloningCallback(
        obs, act, strength=strength, until_timesteps=1000, learning_rate=3e-4, gradient_steps=5, batch_size=64
    )
    callback.init_callback(model)
    start = [p.detach().clone() for p in model.policy.parameters()]
    callback.bc_round()
    return torch.cat([(p.detach() - s).ravel() for p, s in zip(model.policy.parameters(), start, strict=True)])


@pytest.mark.parametrize("algo", [PPO, SAC])
def test_bc_strength_scales_the_update(algo):
    weak, strong = _bc_update(algo, 0.1), _bc_update(algo, 0.5)
    assert weak.norm() > 0
    ratio = float(strong.norm() / weak.norm())
    assert 3.5 < ratio < 6.5, ratio  # Adam's steps scale with the learning rate: about 5x


def test_bc_learning_rate_decays_linearly_to_zero_and_bc_stops():
    venv = DummyVecEnv([lambda: gym.make("Pendulum-v1")])
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=64, n_epochs=1, seed=0, device="cpu")
    obs, act = demos(256)
    callback = BehaviourCloningCallback(
        obs, act, strength=0.5, until_timesteps=128, learning_rate=2e-4, every=32, gradient_steps=1, batch_size=32
    )
    model.learn(256, callback=callback)
    assert len(callback.losses) == 4  # rounds at 32, 64, 96, 128; none after
    np.testing.assert_allclose(callback.learning_rates, [1e-4 * (1 - t / 128) for t in (32, 64, 96, 128)], rtol=1e-9)
    with pytest.raises(ConfigError, match="until_timesteps must be >= 1"):
        BehaviourCloningCallback(obs, act, strength=0.5, until_timesteps=0)
