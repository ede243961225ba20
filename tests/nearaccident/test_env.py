"""Behaviour of nearaccident/Intersection-v0 against the seed report's parameters."""

import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import nearaccident  # noqa: F401
from benchmarks.errors import ConfigError, InvalidActionError
from nearaccident.env import NearAccidentEnv

ENV_ID = "nearaccident/Intersection-v0"


def rollout(env, seed, policy, max_steps=300):
    obs, info = env.reset(seed=seed)
    trace = [obs.copy()]
    for _ in range(max_steps):
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        trace.append(np.concatenate([obs, [reward, terminated, truncated]]))
        if terminated or truncated:
            break
    return np.array(trace[1:]), info


def throttle(value):
    return lambda obs: np.array([value], dtype=np.float32)


def test_registration_is_idempotent():
    import importlib

    importlib.reload(nearaccident)
    assert ENV_ID in gym.registry


def test_reference_checkers_pass():
    gym_check_env(gym.make(ENV_ID).unwrapped, skip_render_check=True)
    sb3_check_env(NearAccidentEnv(), warn=True)


def test_spaces():
    env = gym.make(ENV_ID)
    assert env.action_space == gym.spaces.Box(-1, 1, (1,), np.float32)
    assert env.observation_space.shape == (4,) and env.observation_space.dtype == np.float32


def test_same_seed_same_rollout_and_different_seeds_differ():
    env = gym.make(ENV_ID)

    def rng_policy(seed):
        rng = np.random.default_rng(seed)
        return lambda obs: rng.uniform(-1, 1, 1).astype(np.float32)

    a, _ = rollout(env, 7, rng_policy(1))
    b, _ = rollout(env, 7, rng_policy(1))
    np.testing.assert_array_equal(a, b)
    draws = {tuple(env.reset(seed=s)[0][2:]) for s in range(20)}
    assert len(draws) == 20


def test_initial_state_matches_seed():
    env = gym.make(ENV_ID)
    obs, info = env.reset(seed=3)
    assert obs[0] == 0.0 and obs[1] == pytest.approx(0.5)
    assert info["ego_pos"] == pytest.approx(0.0)
    assert info["ttc_ego"] == pytest.approx(5.0)  # 50 m at 10 m/s
    assert info["outcome"] is None


def test_ado_draws_stay_in_range():
    env = gym.make(ENV_ID)
    for seed in range(300):
        _, info = env.reset(seed=seed)
        assert 60.0 <= info["ado_pos"] <= 100.0
        assert 4.0 <= info["ado_speed"] <= 8.0


def test_coasting_moves_ten_metres_in_ten_steps():
    env = gym.make(ENV_ID, config={"ado_pos_range": [100.0, 100.0], "ado_speed_range": [4.0, 4.0]})
    env.reset(seed=0)
    for _ in range(10):
        _, _, _, _, info = env.step(np.array([0.0]))
    assert info["ego_pos"] == pytest.approx(10.0, abs=1e-9)
    assert info["ego_speed"] == pytest.approx(10.0)


def test_full_throttle_reaches_15_after_10_steps_and_never_exceeds_20():
    env = gym.make(ENV_ID, config={"ado_pos_range": [100.0, 100.0], "ado_speed_range": [8.0, 8.0]})
    env.reset(seed=0)
    speeds = []
    for _ in range(30):
        _, _, terminated, truncated, info = env.step(np.array([1.0]))
        speeds.append(info["ego_speed"])
        if terminated or truncated:
            break
    assert speeds[9] == pytest.approx(15.0)
    assert max(speeds) <= 20.0


def test_braking_never_reverses():
    env = gym.make(ENV_ID, config={"ado_pos_range": [100.0, 100.0]})
    env.reset(seed=0)
    positions = []
    for _ in range(40):
        _, _, _, _, info = env.step(np.array([-1.0]))
        positions.append(info["ego_pos"])
        assert info["ego_speed"] >= 0.0
    assert positions[-1] == pytest.approx(positions[-20])  # stopped, not reversing
    assert np.all(np.diff(positions) >= 0)


def test_out_of_range_throttle_is_clipped():
    env = gym.make(ENV_ID, config={"ado_pos_range": [100.0, 100.0]})
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([7.0]))
    assert info["ego_speed"] == pytest.approx(10.5)


def test_success_is_termination_with_seed_reward():
    env = gym.make(ENV_ID, config={"ado_pos_range": [100.0, 100.0], "ado_speed_range": [4.0, 4.0]})
    trace, info = rollout(env, 0, throttle(1.0))
    assert info["outcome"] == "success"
    terminated, truncated = trace[-1][-2], trace[-1][-1]
    assert terminated and not truncated
    t = len(trace)
    assert trace[-1][-3] == pytest.approx(50 + 0.2 * (200 - t))
    assert info["ego_pos"] > 60.0
    assert info["episode_metrics"]["time_s"] == pytest.approx(t * 0.1)


def test_collision_is_termination_with_minus_20():
    # Ado 10 m out at 4 m/s reaches the crossing in 2.5 s; the coasting ego needs 5 s, the
    # ado clears the 3.5 m overlap zone after 3.4 s... so set it to arrive together: 40 m at 8 m/s.
    env = gym.make(ENV_ID, config={"ado_pos_range": [90.0, 90.0], "ado_speed_range": [8.0, 8.0]})
    trace, info = rollout(env, 0, throttle(0.0))
    assert info["outcome"] == "collision"
    assert trace[-1][-2] and not trace[-1][-1]
    assert trace[-1][-3] == -20.0
    assert info["rewards"]["collision"] == -20.0
    assert abs(info["ego_pos"] - 50.0) < 5.0 and abs(info["ado_pos"] - 50.0) < 5.0


def test_collision_needs_real_overlap():
    # Stop 10 m before the crossing: the ado drives past without touching the ego.
    env = gym.make(ENV_ID, config={"ado_pos_range": [70.0, 70.0], "ado_speed_range": [8.0, 8.0]})
    env.reset(seed=0)
    for _ in range(60):
        _, _, terminated, _, info = env.step(np.array([-1.0]))
        assert not terminated
    assert info["ado_pos"] < 45.0


def test_timeout_is_truncation():
    env = gym.make(ENV_ID, config={"ado_pos_range": [100.0, 100.0]})
    trace, info = rollout(env, 0, throttle(-1.0))
    assert info["outcome"] == "timeout"
    assert len(trace) == 200
    assert trace[-1][-1] and not trace[-1][-2]


def test_reward_terms_sum_to_reward():
    env = gym.make(ENV_ID)
    env.reset(seed=5)
    _, reward, _, _, info = env.step(np.array([0.5]))
    assert sum(info["rewards"].values()) == pytest.approx(reward)
    ego_pos, ego_vel = info["ego_pos"], info["ego_speed"]
    assert reward == pytest.approx(0.1 * ego_pos / 60 + 0.05 * (ego_vel - 5))


@pytest.mark.parametrize(
    "bad", [np.array([np.nan]), np.array([np.inf]), np.array([0.1, 0.2]), np.array(0.3), "fast", [[0.1]]]
)
def test_bad_actions_raise_typed_error(bad):
    env = gym.make(ENV_ID).unwrapped
    env.reset(seed=0)
    with pytest.raises(InvalidActionError, match=r"shape \(1,\)|finite|numeric"):
        env.step(bad)


def test_unknown_config_key_is_named():
    with pytest.raises(ConfigError, match="ado_speeed"):
        gym.make(ENV_ID, config={"ado_speeed": 5})


@pytest.mark.parametrize(
    "config",
    [
        {"ado_pos_range": [100, 60]},
        {"max_steps": 0},
        {"ado_approach": "up"},
        {"ado_approach": "north"},
        {"collision_reward": float("nan")},
        {"simulation_frequency": 15},
    ],
)
def test_bad_config_values_raise(config):
    with pytest.raises((ConfigError, ValueError)):
        gym.make(ENV_ID, config=config)


def test_reset_options_reconfigure():
    env = gym.make(ENV_ID)
    _, info = env.reset(seed=0, options={"config": {"ado_speed_range": [5.0, 5.0]}})
    assert info["ado_speed"] == 5.0
    with pytest.raises(ConfigError, match="bogus"):
        env.reset(seed=0, options={"config": {"bogus": 1}})


def test_no_class_attribute_is_mutated():
    from highway_env.vehicle.behavior import IDMVehicle

    before = IDMVehicle.DISTANCE_WANTED
    env = gym.make(ENV_ID)
    env.reset(seed=0)
    assert IDMVehicle.DISTANCE_WANTED == before


def test_default_substeps_agree_with_a_fine_simulation():
    """The 40 Hz choice: outcomes match a 160 Hz simulation in >= 98 % of episodes."""
    default = gym.make(ENV_ID)
    fine = gym.make(ENV_ID, config={"simulation_frequency": 160})
    coarse = gym.make(ENV_ID, config={"simulation_frequency": 10})
    disagree = {"default": 0, "coarse": 0}
    n = 0
    for seed in range(40):
        for value in (0.0, 1.0, 0.4, -0.2, 0.7):
            _, ref = rollout(fine, seed, throttle(value))
            _, a = rollout(default, seed, throttle(value))
            _, b = rollout(coarse, seed, throttle(value))
            disagree["default"] += a["outcome"] != ref["outcome"]
            disagree["coarse"] += b["outcome"] != ref["outcome"]
            n += 1
    assert disagree["default"] <= 0.02 * n, disagree
    assert disagree["default"] <= disagree["coarse"], disagree


RENDER_SCRIPT = """
import numpy as np, gymnasium as gym, nearaccident
env = gym.make("nearaccident/Intersection-v0", render_mode="rgb_array")
env.reset(seed=0)
for _ in range(15):
    env.step(np.array([0.2]))
frame = env.render()
assert frame.shape == (600, 600, 3), frame.shape
green = ((frame[..., 0] == 50) & (frame[..., 1] == 200) & (frame[..., 2] == 0)).sum()
blue = ((frame[..., 0] == 100) & (frame[..., 1] == 200) & (frame[..., 2] == 255)).sum()
print(frame.std(), green, blue)
assert frame.std() > 5, "blank frame"
assert green > 50 and blue > 50, (green, blue)
"""


@pytest.mark.parametrize("driver", ["dummy", None])
def test_rgb_array_renders_real_frames_headless(driver):
    import os

    env = dict(os.environ)
    env.pop("SDL_VIDEODRIVER", None)
    if driver:
        env["SDL_VIDEODRIVER"] = driver
    result = subprocess.run([sys.executable, "-c", RENDER_SCRIPT], env=env, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
