"""The thin adapters over the race: RacingEnv.set_track, the gym view's env IDs and opponents, the VecEnv on procedural tracks."""

from __future__ import annotations

from dataclasses import replace

import gymnasium as gym
import numpy as np
import pytest

import racing
from benchmarks.errors import ConfigError, InvalidActionError
from racing.env import RacingEnv
from racing.gym_env import RacingGymEnv
from racing.heuristic import HeuristicDriver
from racing.trackgen import HELDOUT_TRACK_SEEDS, TRAIN_TRACK_SEEDS
from racing.trackgen_env import ProceduralGymEnv


def _rollout(env: RacingEnv, seed: int, steps: int = 15) -> list[np.ndarray]:
    obs, _ = env.reset(seed=seed)
    driver = HeuristicDriver.for_track(env.track)
    out = [np.stack([obs[a] for a in env.agents])]
    for _ in range(steps):
        actions, _ = driver.predict(np.stack([obs[a] for a in env.agents]), deterministic=True)
        obs, *_ = env.step(dict(zip(env.agents, actions, strict=True)))
        out.append(np.stack([obs[a] for a in env.agents]))
    return out


@pytest.mark.parametrize("track", ["circuit", lambda: racing.generate_track(4)])
def test_set_track_races_as_a_fresh_env_on_that_track(track):
    track = track() if callable(track) else track
    env = racing.parallel_env(track="oval", observation="v1")
    space = env.observation_space("car_0")
    env.reset(seed=1)
    env.set_track(track)
    assert env.observation_space("car_0") is space and env.agents == []
    with pytest.raises(RuntimeError, match="reset"):  # the oval's race ended
        env.step({})
    fresh = racing.parallel_env(track=track, observation="v1")
    assert env.track.name == fresh.track.name and env.config == fresh.config
    for ours, theirs in zip(_rollout(env, 5), _rollout(fresh, 5), strict=True):
        np.testing.assert_array_equal(ours, theirs)


def test_set_track_refuses_a_bad_track_and_keeps_the_old_one():
    env = racing.parallel_env(track="oval")
    with pytest.raises(ConfigError, match="unknown track 'nowhere'"):
        env.set_track("nowhere")
    with pytest.raises(ConfigError, match="grid/pit slots"):
        env.set_track(replace(racing.generate_track(0), grid_slots=racing.generate_track(0).grid_slots[:3]))
    assert env.track.name == "oval"
    env.reset(seed=0)


def test_gym_view_env_id_follows_the_track_and_the_observation():
    assert gym.make("racing/Oval-v0").unwrapped.env_id == "racing/Oval-v0"
    assert gym.make("racing/Circuit-v1").unwrapped.env_id == "racing/Circuit-v1"
    assert RacingGymEnv(track=racing.generate_track(2), observation="v1").env_id == racing.PROCEDURAL_ENV_ID
    env = gym.make("racing/Procedural-v1", track_seeds="heldout")
    assert env.unwrapped.env_id == racing.PROCEDURAL_ENV_ID


def test_procedural_gym_env_takes_the_views_opponents():
    env = ProceduralGymEnv(opponents="heuristic", track_seeds="heldout")
    assert isinstance(env._opponent, HeuristicDriver) and env.batch_opponents  # v1: batched
    obs, info = env.reset(seed=3)
    assert info["track_seed"] in HELDOUT_TRACK_SEEDS and env.race.config.observation == "v1"
    for _ in range(5):
        obs, *_ = env.step(env.action_space.sample())
    assert obs.shape == (44,)
    with pytest.raises(ConfigError, match="opponents must be"):
        ProceduralGymEnv(opponents=3)
    with pytest.raises(RuntimeError, match="bind_agent"):
        ProceduralGymEnv(opponents="self").reset(seed=0)


def test_vec_env_over_procedural_races_draws_different_tracks_and_steps():
    venv = racing.vec_env(num_races=3, track_seeds="train", max_steps=20)
    venv.seed(11)
    obs = venv.reset()
    seeds = {info["track_seed"] for info in venv.reset_infos}
    assert len(seeds) > 1 and seeds <= set(TRAIN_TRACK_SEEDS)
    assert {race.track.name for race in venv.races} == {f"gen-{s}" for s in seeds}
    assert obs.shape == (15, 44)
    before = [race.track_seed for race in venv.races]
    dones_seen = 0
    for _ in range(25):  # past max_steps: every race resets onto a new track
        obs, rewards, dones, infos = venv.step(np.zeros((15, 2), dtype=np.float32))
        dones_seen += int(dones.sum())
        assert np.isfinite(obs).all() and np.isfinite(rewards).all()
    assert dones_seen == 15
    after = [race.track_seed for race in venv.races]
    assert after != before  # each race ended at max_steps and drew another track
    assert [race.track.name for race in venv.races] == [f"gen-{s}" for s in after]
    fixed = racing.vec_env(num_races=2, track_seeds="heldout", track_seed=HELDOUT_TRACK_SEEDS[3])
    fixed.reset()
    assert {race.track.name for race in fixed.races} == {f"gen-{HELDOUT_TRACK_SEEDS[3]}"}
    with pytest.raises(ConfigError, match="not in this env's"):
        racing.vec_env(num_races=1, track_seed=HELDOUT_TRACK_SEEDS[0])  # a training env refuses a held-out track


def test_array_actions_step_as_their_lists_do():
    """The inline fast path for float arrays clips exactly as check_action does for any other action type."""
    rng = np.random.default_rng(2)
    fast, slow = racing.parallel_env(track="oval"), racing.parallel_env(track="oval")
    fast.reset(seed=4)
    slow.reset(seed=4)
    for k in range(20):
        values = rng.uniform(-1.5, 1.5, (5, 2)).astype(np.float32 if k % 2 else np.float64)
        a = fast.step({agent: values[i] for i, agent in enumerate(fast.agents)})
        b = slow.step({agent: values[i].tolist() for i, agent in enumerate(slow.agents)})
        for agent in fast.agents:
            np.testing.assert_array_equal(a[0][agent], b[0][agent])
            assert a[1][agent] == b[1][agent] and a[4][agent] == b[4][agent]
    with pytest.raises(InvalidActionError, match="car_1.*finite"):
        fast.step({a: np.array([np.nan, 0.0], dtype=np.float32) if a == "car_1" else np.zeros(2) for a in fast.agents})
