"""Observation v1: track-agnostic (the road's curvature ahead instead of the pose in the start line's frame)."""

import json
import math
import warnings

import gymnasium as gym
import numpy as np
import pytest

import racing
from benchmarks.errors import ConfigError
from racing.catalogue import ENV_IDS, TRACKS, TRACKS_DIR, V1_ENV_IDS
from racing.heuristic import HeuristicDriver
from racing.observation import CURVATURE_WINDOW, ROAD_AHEAD, V1_VECTOR_BOUND, observation_space, road_ahead
from racing.track import build_track, load_track, turtle_centreline
from racing.trackgen import track_data

ROAD = slice(37, 41)
OTHERS = np.r_[0:37, 41:44]


def _rollout(steps=120, **kwargs):
    """Observations of a heuristic race, shape (steps, cars, 44)."""
    env = racing.parallel_env(**kwargs)
    obs, _ = env.reset(seed=0)
    driver = HeuristicDriver.for_track(env.track)
    out = []
    for _ in range(steps):
        live = list(env.agents)
        out.append(np.stack([obs[a] for a in live]))
        actions, _ = driver.predict(out[-1])
        obs, *_ = env.step(dict(zip(live, actions, strict=True)))
    return np.array(out)


def test_v1_ids_exist_and_v0_ids_are_unchanged():
    assert V1_ENV_IDS == {racing.env_id(t, "v1"): t for t in TRACKS}
    assert set(V1_ENV_IDS) >= {"racing/Oval-v1", "racing/Circuit-v1"}
    for env_id, track in ENV_IDS.items():
        assert gym.spec(env_id).kwargs == {"track": track}  # v0: no observation key, the default
        assert gym.spec(env_id.replace("-v0", "-v1")).kwargs == {"track": track, "observation": "v1"}
    assert racing.parallel_env().config.observation == "v0"


@pytest.mark.parametrize("track", ["oval", "circuit"])
def test_v1_differs_from_v0_only_in_values_37_to_40(track):
    v0 = _rollout(track=track)
    v1 = _rollout(track=track, observation="v1")
    assert np.array_equal(v0[..., OTHERS], v1[..., OTHERS])  # the same race: the heuristic reads neither
    assert not np.allclose(v0[..., ROAD], v1[..., ROAD])


def test_curvature_ahead_is_hand_computable_on_the_oval():
    t = load_track("oval")  # bends of radius 45 m over s in [40, 181.4], straight in [181.4, 321.4]
    bend = 20.0 / 45.0  # CURVATURE_WINDOW / radius
    assert CURVATURE_WINDOW == 20.0
    values = road_ahead(t, np.array([60.0, 200.0, 110.0]))
    assert values.shape == (3, len(ROAD_AHEAD))
    assert np.allclose(values[0], bend, rtol=0.01)  # all four windows inside the first bend
    assert np.allclose(values[1], 0.0, atol=1e-9)  # all four on the back straight
    # 110 m: 10, 25 and 45 m ahead are in the bend; [170, 190] m straddles its end at 181.4 m: about half.
    assert np.allclose(values[2, :3], bend, rtol=0.01) and 0.2 * bend < values[2, 3] < 0.8 * bend
    c = load_track("circuit")  # its chicane: 30 m radius right over s in [361.7, 377.4], then left to 408.8
    right, left = road_ahead(c, np.array([340.0]))[0, 1:3]  # 365 and 385 m
    assert -20.0 / 30.0 - 0.01 < right < -0.2 and 0.2 < left < 20.0 / 30.0 + 0.01  # windows partly straight


def test_curvature_is_continuous_as_the_car_moves():
    t = load_track("circuit")
    s = np.linspace(0.0, t.length, 20_000)
    v = road_ahead(t, s)
    assert np.max(np.abs(np.diff(v, axis=0))) < 0.01  # no steps at the vertices (0.05 m apart here)
    assert np.allclose(road_ahead(t, s + t.length), v, atol=1e-9)  # periodic over laps


def _transformed(data, angle, shift):
    """The track data rotated by ``angle`` and shifted by ``shift``."""
    c, s = math.cos(angle), math.sin(angle)
    rot = np.array([[c, -s], [s, c]])
    pts = turtle_centreline(data["recipe"]) @ rot.T + shift
    out = dict(data, centreline=pts.tolist())
    out["buildings"] = [
        dict(
            b, centre=(rot @ np.asarray(b["centre"]) + shift).tolist(), angle=b.get("angle", 0.0) + math.degrees(angle)
        )
        for b in data["buildings"]
    ]
    return out


def test_v1_is_invariant_to_a_rigid_transform_of_the_track():
    data = dict(track_data(7), centreline=turtle_centreline(track_data(7)["recipe"]).tolist())
    a = build_track(data)
    b = build_track(_transformed(data, 2.1, np.array([350.0, -120.0])))
    obs_a = _rollout(steps=60, track=a, observation="v1")
    obs_b = _rollout(steps=60, track=b, observation="v1")
    assert np.allclose(obs_a, obs_b, atol=1e-4)


def test_v1_does_not_depend_on_where_the_start_line_is():
    # The oval with its start line 20 m further round: the same road, so a car on the back straight
    # observes the same v1 values; v0's pose in the start line's frame changes.
    t0 = load_track("oval")
    data = json.loads((TRACKS_DIR / "oval.json").read_text())
    data["recipe"] = [["S", 20, 20], ["A", 45, 180], ["S", 140, 20], ["A", 45, 180], ["S", 100, 20], ["S", 20, 20]]
    data["centreline"] = turtle_centreline(data["recipe"]).tolist()  # starts at (0, 0): the oval's (20, 0)
    data["inner_border"] = [[lo - 20, hi - 20] for lo, hi in data["inner_border"]]
    data["buildings"] = [dict(b, centre=[b["centre"][0] - 20, b["centre"][1]]) for b in data["buildings"]]
    t1 = build_track(data)
    assert t1.length == pytest.approx(t0.length)
    pose0, pose1 = t0.pose_at(250.0, 2.0), t1.pose_at(230.0, 2.0)
    assert np.allclose(pose0, pose1 + [20.0, 0.0, 0.0], atol=1e-6)  # the same place on the road
    seen = {}
    for version in ("v0", "v1"):
        rows = []
        for track, pose in ((t0, pose0), (t1, pose1)):
            env = racing.parallel_env(track=track, num_agents=1, observation=version)
            env.reset(seed=0)
            env.world.place(0, pose)
            env._proj = env.track.project(env.world.state()[:, :2])
            rows.append(env._observe(env.world.state())[0])
        seen[version] = rows
    assert np.allclose(seen["v1"][0], seen["v1"][1], atol=1e-5)
    assert not np.allclose(seen["v0"][0][ROAD], seen["v0"][1][ROAD], atol=1e-3)


def test_v1_space_and_bad_version():
    space = observation_space("v1")
    assert space.shape == (44,) and np.array_equal(space.high[34:], V1_VECTOR_BOUND)
    assert np.array_equal(observation_space("v0").high, racing.parallel_env().observation_space("car_0").high)
    with pytest.raises(ConfigError, match="observation must be one of"):
        racing.parallel_env(observation="v2")


@pytest.mark.parametrize("env_id", ["racing/Oval-v1", "racing/Circuit-v1", "racing/Procedural-v1"])
def test_reference_checkers_on_v1_ids(env_id):
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gym.make(env_id, max_steps=100).unwrapped
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the checkers warn about real problems
        check_env(env, skip_render_check=False)
    sb3_check_env(gym.make(env_id, max_steps=100).unwrapped, warn=True)


def test_pettingzoo_api_on_v1():
    from pettingzoo.test import parallel_api_test

    parallel_api_test(racing.parallel_env(track="circuit", observation="v1", max_steps=60), num_cycles=60)
