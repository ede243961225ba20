"""The near-accident family: checkers, seeding, typed errors, occlusion geometry, targets on a small sample."""

from __future__ import annotations

import os

import gymnasium as gym
import numpy as np
import pytest

import nearaccident.family as family
import nearaccident.family.agents  # noqa: F401  (registers the family agents before the seed's)
from benchmarks.errors import ConfigError, InvalidActionError
from benchmarks.evaluation import evaluate
from nearaccident.family import behaviours
from nearaccident.family.config import load_scenario
from nearaccident.family.experts import ModeExpert, Scene, SwitchRule
from nearaccident.family.occlusion import box_corners, box_visible, polygon_edges, segments_blocked
from nearaccident.family.oracle import FamilyOracle

HIDDEN, CROSS = "nearaccident/HiddenIntent-v0", "nearaccident/CrossTraffic-v0"
IDS = family.FAMILY_ENV_IDS


def test_every_scenario_file_registers() -> None:
    assert HIDDEN in IDS and CROSS in IDS
    for env_id in IDS:
        assert gym.spec(env_id).kwargs["scenario"].endswith(".yaml")


@pytest.mark.parametrize("env_id", IDS)
def test_reference_checkers(env_id: str) -> None:
    from gymnasium.utils.env_checker import check_env as gym_check
    from stable_baselines3.common.env_checker import check_env as sb3_check

    env = gym.make(env_id)
    gym_check(env.unwrapped, skip_render_check=True)
    sb3_check(gym.make(env_id).unwrapped, warn=True)


@pytest.mark.parametrize("env_id", IDS)
def test_same_seed_same_rollout(env_id: str) -> None:
    def rollout(seed: int) -> np.ndarray:
        env = gym.make(env_id)
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        out = [obs]
        done = False
        while not done:
            obs, reward, terminated, truncated, _ = env.step(rng.uniform(-1, 1, size=1).astype(np.float32))
            out.append(np.append(obs, reward))
            done = terminated or truncated
        return np.concatenate(out)

    a, b, other = rollout(3), rollout(3), rollout(4)
    assert np.array_equal(a, b)
    assert a.shape != other.shape or not np.array_equal(a, other)


@pytest.mark.parametrize("action", [np.array([np.nan]), np.array([0.1, 0.2]), "fast", np.array([[1.0]])])
def test_bad_action_is_a_typed_error(action: object) -> None:
    env = gym.make(HIDDEN).unwrapped
    env.reset(seed=0)
    with pytest.raises(InvalidActionError):
        env.step(action)


def test_unknown_config_key_names_it_and_lists_allowed() -> None:
    with pytest.raises(ConfigError, match="ado_behavior") as err:
        gym.make(HIDDEN, config={"ado_behavior": {"run": 1.0}})
    assert "ado_behaviours" in str(err.value)


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("ado_behaviours", {"run": 0.5, "swerve": 0.5}),
        ("ado_behaviours", {"run": 0.7}),
        ("occluders", [[[0, 0], [1, 1]]]),
        ("ado_approach", "north"),
        ("history", 0),
        ("noise_speed_mps", -1.0),
    ],
)
def test_bad_config_value_is_a_typed_error(key: str, value: object) -> None:
    with pytest.raises(ConfigError, match=key):
        gym.make(HIDDEN, config={key: value})


def test_a_scenario_registers_from_its_file_alone(tmp_path) -> None:
    (tmp_path / "lonely.yaml").write_text(
        "id: nearaccident/TestLonely-v0\nconfig:\n  ado_behaviours: {absent: 1.0}\n  max_steps: 30\n"
    )
    assert family.register_scenarios(tmp_path) == ("nearaccident/TestLonely-v0",)
    env = gym.make("nearaccident/TestLonely-v0")
    obs, info = env.reset(seed=0)
    assert info["ado_behaviour"] == "absent" and obs[2] == 0.0
    (tmp_path / "bad.yaml").write_text("id: x/Y-v0\nconfg: {}\n")
    with pytest.raises(ConfigError, match="confg"):
        load_scenario(tmp_path / "bad.yaml")


# ----------------------------------------------------------- occlusion geometry
SQUARE = [[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]]


def test_segment_through_a_square_is_blocked_and_one_beside_it_is_not() -> None:
    edges = polygon_edges([SQUARE])
    eye = np.array([-1.0, 1.0])
    targets = np.array([[3.0, 1.0], [3.0, 3.0], [-1.0, 5.0], [1.0, 1.0]])
    # through the middle; above it (y = 1 + x/2 leaves x = 0..2 at y 1.5..2.5: crosses the top edge at x = 1);
    # straight up, beside it; ending inside it (crosses the left edge).
    assert segments_blocked(eye, targets, edges).tolist() == [True, True, False, True]
    # a ray sliding along the top face (y = 2) touches only its end vertices: not blocked
    assert not segments_blocked(np.array([-2.0, 2.0]), np.array([[4.0, 2.0]]), edges)[0]


def test_box_is_visible_if_any_corner_is() -> None:
    edges = polygon_edges([SQUARE])
    eye = np.array([-1.0, 1.0])
    hidden = box_corners(np.array([4.0, 1.0]), 0.0, 1.0, 0.5)  # directly behind the square
    # the line of sight must pass x = 0 above y = 2 (slope > 1): only the corner (3.5, 7.5) does
    peeking = box_corners(np.array([4.0, 7.0]), 0.0, 1.0, 1.0)
    assert not box_visible(eye, hidden, edges)
    assert box_visible(eye, peeking, edges)
    assert box_visible(eye, hidden, polygon_edges([]))


def test_one_box_visibility_agrees_exactly_with_the_vectorised_test() -> None:
    """box_visible (Python floats, the env's per-step test) equals segments_blocked (numpy) on random scenes."""
    rng = np.random.default_rng(3)
    agree = hidden = 0
    for _ in range(3000):
        eye = rng.uniform(-20, 20, 2)
        corners = box_corners(rng.uniform(-20, 20, 2), rng.uniform(-np.pi, np.pi), 5.0, 2.0)
        polys = [
            rng.uniform(-15, 15, 2) + rng.uniform(-6, 6, (rng.integers(3, 6), 2)) for _ in range(rng.integers(1, 3))
        ]
        edges = polygon_edges(polys)
        fast = box_visible(eye, corners, edges)
        agree += fast == (not segments_blocked(eye, corners, edges).all())
        hidden += not fast
    assert agree == 3000 and 200 < hidden < 2800
    # a vertex exactly on a sight line (denominator or parameter at the tolerance) is treated alike
    edges = polygon_edges([[[0.0, 1.0], [2.0, 1.0], [2.0, 3.0], [0.0, 3.0]]])
    square = box_corners(np.array([1.0, 6.0]), 0.0, 2.0, 2.0)
    assert box_visible(np.zeros(2), square, edges) == (not segments_blocked(np.zeros(2), square, edges).all())


def test_cross_traffic_building_hides_and_reveals_by_hand_geometry() -> None:
    # Building corner (-6, 16); ego on x = 2 at distance d before the crossing (2, 2); ado centre on y = 2
    # at distance a before it. The centre line of sight clears the corner iff d <= 14 a / (a - 8).
    edges = polygon_edges(gym.make(CROSS).unwrapped.config["occluders"])
    crossing = np.array([2.0, 2.0])

    def seen(d: float, a: float) -> bool:
        return box_visible(crossing + [0.0, d], box_corners(crossing - [a, 0.0], 0.0, 5.0, 2.0), edges)

    assert seen(8.0, 60.0)  # at the corner: 14 * 60 / 52 = 16.2 m of sight
    assert not seen(30.0, 20.0)  # 14 * 20 / 12 = 23.3 m < 30 m, and the near corners are hidden too
    assert seen(20.0, 20.0)
    assert not seen(45.0, 40.0)


def test_unseen_ado_reads_absent_and_render_marks_it(monkeypatch) -> None:
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    env = gym.make(CROSS, render_mode="rgb_array").unwrapped
    for seed in range(20):
        obs, info = env.reset(seed=seed)
        if info["ado_behaviour"] == "run":
            break
    assert not info["ado_visible"] and np.all(obs[2:7] == 0.0)
    frame = env.render()
    assert frame.shape == (600, 600, 3) and frame.std() > 10
    colours = {tuple(c) for c in frame.reshape(-1, 3)[::7]}
    assert (120, 110, 100) in colours  # the building
    assert np.any(np.all(frame == (230, 40, 40), axis=-1))  # the unseen-ado marker
    env.close()
    assert os.environ["SDL_VIDEODRIVER"] == "dummy"


def test_ado_behaviour_model_is_what_the_env_integrates() -> None:
    env = gym.make(HIDDEN).unwrapped
    for seed in range(10):
        _, info = env.reset(seed=seed)
        if info["ado_behaviour"] == "yield":
            break
    hidden = env.hidden_state()
    substeps = 4
    predicted = behaviours.simulate(hidden["ado"], *hidden["ado_state"], 1 / 40, 40 * substeps)
    for t in range(40):
        env.step(np.array([-1.0]))
        a, v = env.hidden_state()["ado_state"]
        assert (
            abs(a - predicted[(t + 1) * substeps - 1, 0]) < 1e-6
            and abs(v - predicted[(t + 1) * substeps - 1, 1]) < 1e-6
        )
    assert v == 0.0 and abs(a - hidden["ado"].stop_at) < 0.3  # stopped at its line


def test_registry_builds_the_family_agents() -> None:
    from benchmarks import agents

    assert isinstance(agents.make("switch-rule", CROSS), SwitchRule)
    assert "expert-switch" in agents.available(HIDDEN)
    # Shared names resolve to the family's agents on family IDs and to the seed's on Intersection-v0.
    import nearaccident.agents  # noqa: F401  (the seed's agents, registered for Intersection-v0 only)
    from nearaccident.oracle import Oracle

    assert isinstance(agents.make("oracle", CROSS), FamilyOracle)
    assert isinstance(agents.make("expert-timid", HIDDEN), ModeExpert)
    assert isinstance(agents.make("oracle", "nearaccident/Intersection-v0"), Oracle)
    family_specs = {(s.name, s.envs): s for s in agents.specs() if s.envs in IDS}
    assert isinstance(family_specs[("oracle", CROSS)].factory(env_id=CROSS), FamilyOracle)
    assert isinstance(family_specs[("expert-timid", HIDDEN)].factory(env_id=HIDDEN), ModeExpert)


def test_oracle_without_hidden_state_says_how() -> None:
    env = gym.make(HIDDEN)
    obs, _ = env.reset(seed=0)
    with pytest.raises(ConfigError, match="bind_hidden_state"):
        FamilyOracle(HIDDEN).predict(obs)


def test_phantom_sits_at_the_nearest_hidden_point() -> None:
    scene = Scene(gym.make(CROSS).unwrapped.config)
    assert scene.phantom(8.0) is None  # at the corner the whole road shows
    # Ego eye (2, 32), building corner (-6, 16): the ado's near bottom corner (4.5 - a, 1) shows iff
    # 31 * 8 / (2 - x) >= 16, i.e. a <= 18 m; candidates are whole metres, so the first hidden is 19 m.
    assert scene.phantom(30.0) == -19.0


# ------------------------------------------------------------ targets, small sample
@pytest.mark.parametrize("env_id", [HIDDEN, CROSS])
def test_targets_on_a_small_sample(env_id: str) -> None:
    """The scenario's design targets on 40 episodes; the 5 x 200 measurement is the standard suite's.

    On 40 episodes aggressive's score has a standard error of about 0.6 s (its collisions
    cost lambda each), comparable to CrossTraffic's gap to switch-rule, so "switch-rule
    beats aggressive" is checked as "not below it by more than two standard errors".
    """
    n, lam = 40, gym.make(env_id).unwrapped.config["collision_cost_s"]

    def run(agent: object) -> tuple[float, float, np.ndarray]:
        recs = evaluate(env_id, agent, n, 7)
        return (
            np.mean([r["collision"] for r in recs]),
            np.mean([r["time_s"] for r in recs]),
            np.array([r["score"] for r in recs]),
        )

    timid, aggressive = run(ModeExpert("timid", env_id)), run(ModeExpert("aggressive", env_id))
    rule, oracle = run(SwitchRule(env_id)), run(FamilyOracle(env_id))
    assert timid[0] <= 0.01
    assert aggressive[0] >= 0.15 and aggressive[1] <= 0.8 * timid[1]
    assert rule[0] == 0.0 and rule[2].mean() > timid[2].mean() + 0.3
    se = np.sqrt(aggressive[2].var(ddof=1) / n + rule[2].var(ddof=1) / n)
    assert rule[2].mean() > aggressive[2].mean() - 2 * se
    assert oracle[0] == 0.0 and oracle[2].mean() >= max(timid[2].mean(), aggressive[2].mean(), rule[2].mean())
    assert np.allclose(aggressive[2].mean(), -aggressive[1] - lam * aggressive[0])
