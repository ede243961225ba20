"""H-ReIL's Halting Car, Wrong Direction, Unprotected Turn and Merge: geometry, hidden behaviour, oracle, errors."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from highway_env import utils

import nearaccident.family as family
import nearaccident.family.agents  # noqa: F401  (registers the family agents)
from benchmarks.errors import ConfigError
from benchmarks.evaluation import evaluate
from nearaccident.family import behaviours
from nearaccident.family.config import env_config
from nearaccident.family.experts import ModeExpert, Scene, SwitchRule
from nearaccident.family.occlusion import box_corners
from nearaccident.family.oracle import FamilyOracle, _boxes
from nearaccident.family.routes import Route, boxes_overlap, geometry, network, pocket_network

HALTING, WRONG, TURN, MERGE = (
    f"nearaccident/{n}-v0" for n in ("HaltingCar", "WrongDirection", "UnprotectedTurn", "Merge")
)
NEW = (HALTING, WRONG, TURN, MERGE)
# Two behaviours of each scenario that look alike until the ado shows its type. (UnprotectedTurn hides the
# car itself, behind the truck: test_truck_hides_the_timed_car.)
TWINS = {HALTING: ("run", "halt"), WRONG: ("swerve_early", "swerve_late"), MERGE: ("run", "yield")}


def test_the_new_scenarios_register_from_their_files() -> None:
    for env_id in NEW:
        assert env_id in family.FAMILY_ENV_IDS
        assert gym.spec(env_id).kwargs["scenario"].endswith(".yaml")


@pytest.mark.parametrize("env_id", NEW)
def test_a_copy_of_the_file_alone_registers_a_working_env(env_id: str, tmp_path) -> None:
    text = open(gym.spec(env_id).kwargs["scenario"]).read()
    copy_id = env_id.replace("-v0", "Copy-v0")
    (tmp_path / "copy.yaml").write_text(text.replace(f"id: {env_id}", f"id: {copy_id}"))
    assert family.register_scenarios(tmp_path) == (copy_id,)
    try:
        env = gym.make(copy_id)
        obs, _ = env.reset(seed=1)
        obs2, *_ = env.step(np.array([0.5], dtype=np.float32))
        assert obs.shape == obs2.shape == (35,)
        assert env.unwrapped.config == {**gym.make(env_id).unwrapped.config}
    finally:  # the copy is this test's: later tests (e.g. every registered env has a docs page) must not see it
        del gym.registry[copy_id]


@pytest.mark.parametrize("env_id", NEW)
def test_hidden_type_is_drawn_from_the_envs_np_random(env_id: str) -> None:
    env = gym.make(env_id).unwrapped
    names = list(env.config["ado_behaviours"])
    probs = np.array([env.config["ado_behaviours"][n] for n in names])
    seen = set()
    for seed in range(12):
        np.random.seed(seed + 100)  # a global RNG must not matter
        env.reset(seed=seed)
        rng, _ = gym.utils.seeding.np_random(seed)
        assert env.ado_params.behaviour == names[int(rng.choice(len(names), p=probs / probs.sum()))]
        seen.add(env.ado_params.behaviour)
    assert seen == set(names)


@pytest.mark.parametrize("env_id", list(TWINS))
def test_hidden_type_does_not_show_in_the_observation_until_the_ado_acts(env_id: str) -> None:
    """Same seed, the two behaviours forced: the observations agree exactly until the ado shows its type."""
    a, b = TWINS[env_id]

    def rollout(behaviour: str) -> tuple[list[np.ndarray], str]:
        env = gym.make(env_id, config={"ado_behaviours": {behaviour: 1.0}}).unwrapped
        obs, _ = env.reset(seed=5)
        out = [obs]
        for _ in range(40):
            obs, _, terminated, truncated, _ = env.step(np.array([0.0], dtype=np.float32))
            out.append(obs)
            if terminated or truncated:
                break
        return out, env.hidden_state()["ado"].behaviour

    (obs_a, hid_a), (obs_b, hid_b) = rollout(a), rollout(b)
    assert (hid_a, hid_b) == (a, b)
    same = 0
    while same < min(len(obs_a), len(obs_b)) and np.array_equal(obs_a[same], obs_b[same]):
        same += 1
    assert same >= 5, f"{env_id}: {a} and {b} differ from step {same}"
    assert same < min(len(obs_a), len(obs_b)), f"{env_id}: {a} and {b} never differ in 40 steps"


@pytest.mark.parametrize("env_id", NEW)
def test_oracle_never_collides(env_id: str) -> None:
    records = evaluate(env_id, FamilyOracle(env_id), 25, 11)
    assert [r["outcome"] for r in records].count("collision") == 0
    assert all(r["outcome"] == "success" for r in records)


@pytest.mark.parametrize("env_id", NEW)
def test_targets_on_a_small_sample(env_id: str) -> None:
    """The scenario's design targets on 30 seeded episodes (the 5 x 200 measurement is the standard suite's)."""
    n = 30

    def run(agent: object) -> tuple[float, float, float]:
        recs = evaluate(env_id, agent, n, 7)
        col = np.mean([r["collision"] for r in recs])
        return col, np.mean([r["time_s"] for r in recs]), np.mean([r["score"] for r in recs])

    timid, aggressive, rule = (
        run(a) for a in (ModeExpert("timid", env_id), ModeExpert("aggressive", env_id), SwitchRule(env_id))
    )
    assert timid[0] <= 0.01
    assert aggressive[0] >= 0.1 and aggressive[1] <= 0.8 * timid[1]
    assert rule[0] == 0.0 and rule[2] > timid[2] + 0.3 and rule[2] > aggressive[2]


@pytest.mark.parametrize(
    ("env_id", "key", "value"),
    [
        (TURN, "ego_turn", "u-turn"),
        (HALTING, "ado_halt_at", [2.0, -10.0]),
        (HALTING, "ado_halt_decel", 0.0),
        (HALTING, "ado_halt_wait_s", "long"),
        (WRONG, "ado_lane_offset", 2.0),
        (WRONG, "ado_swerve_length", -1.0),
        (WRONG, "ado_swerve_late_at", [9.0]),
        (MERGE, "ado_approach", "east"),  # its lane never meets a right-turning ego's route
        (HALTING, "ado_behaviours", {"halt": 0.5, "swerve": 0.5}),
        (TURN, "ado_turn_pocket", "yes"),
        (TURN, "ego_stop_buffer", -1.0),
        (HALTING, "ado_turn_pocket", True),  # a lead car shares the ego's approach: no pocket to drive beside
    ],
)
def test_bad_config_value_is_a_typed_error_naming_the_key(env_id: str, key: str, value: object) -> None:
    with pytest.raises(ConfigError, match=key):
        gym.make(env_id, config={key: value})


@pytest.mark.parametrize("env_id", NEW)
def test_unknown_config_key_names_it(env_id: str) -> None:
    with pytest.raises(ConfigError, match="ado_halt_wait") as err:
        gym.make(env_id, config={"ado_halt_wait": [1.0, 2.0]})
    assert "ado_halt_wait_s" in str(err.value)  # the allowed keys are listed


# ------------------------------------------------------------------ geometry
def test_route_follows_highway_envs_lanes() -> None:
    net = network()
    for turn in ("straight", "left", "right"):
        route = Route.from_approach("south", turn)
        for s in np.linspace(1.0, route.length - 1.0, 37):
            lane = net.get_lane(route.lane_at(s))
            xy, _ = route.pose(s)
            _, lateral = lane.local_coordinates(xy)
            assert abs(lateral) < 1e-3
    left = Route.from_approach("south", "left")
    assert np.allclose(left.pose(left.length)[0], [-111.0, -2.0])  # out west, in the west-bound lane


def test_boxes_overlap_agrees_with_highway_env() -> None:
    rng = np.random.default_rng(0)
    xy = rng.uniform(-6, 6, size=(300, 2))
    heading = rng.uniform(-np.pi, np.pi, size=300)
    a = _boxes(xy, heading, 5.0, 2.0)
    b = _boxes(np.zeros((1, 2)), np.array([0.4]), 5.0, 2.0)
    ours = boxes_overlap(a, b)[:, 0]
    theirs = [
        utils.are_polygons_intersecting(np.vstack([q, q[:1]]), np.vstack([b[0], b[0][:1]]), np.zeros(2), np.zeros(2))[0]
        for q in a
    ]
    assert ours.tolist() == theirs
    assert 20 < ours.sum() < 280


def test_conflict_zones() -> None:
    seed = geometry(env_config("nearaccident/HiddenIntent-v0"))
    assert seed.kind == "crossing" and seed.ego_zone == (-4.0, 4.0) and seed.ado_zone == (-4.0, 4.0)
    turn = geometry(env_config(TURN))
    # the left turn meets the oncoming through lane (x = -6, beside the pocket) 1 m north of the intersection centre
    assert turn.kind == "crossing" and turn.pocket and np.allclose(turn.reference, [-6.0, -0.99], atol=0.05)
    stock = geometry(env_config(TURN, {"ado_turn_pocket": False}))
    # without the pocket it meets highway-env's own oncoming lane (x = -2) 1.6 m south of the centre
    assert not stock.pocket and np.allclose(stock.reference, [-2.0, 1.62], atol=0.05)
    assert turn.ego_zone[0] < 0 < turn.ego_zone[1] and turn.ado_zone[0] < 0 < turn.ado_zone[1]
    merge = geometry(env_config(MERGE))
    # after the merge both share the lane: the ado's zone reaches the ego's success point and a car length beyond
    assert merge.ado_zone[1] >= env_config(MERGE)["success_distance"] + 5.0
    assert geometry(env_config(HALTING)).kind == "lead" and geometry(env_config(WRONG)).kind == "head_on"


def test_truck_shadow_by_hand_geometry() -> None:
    """The truck hides the oncoming through lane beyond a line past its front outer corner (hand-computed)."""
    scene = Scene(env_config(TURN))
    # By hand: ego eye (2, 25.75) (30 m along its route before the conflict point (-6, -0.985)); the truck's
    # front outer corner (-2.6, -4). The line through both reaches the car's inner corners (x = -5) at
    # y = 25.75 - 29.75 * 7 / 4.6 = -19.52 and its outer corners (x = -7) at 25.75 - 29.75 * 9 / 4.6 = -32.46;
    # beyond, the line to a corner crosses the truck's front edge. The car (heading +y, front corners 2.5 m
    # ahead of its centre) is hidden iff its front outer corner is: centre y < -34.96, a < -33.98. The
    # phantom candidates are whole metres from the zone's start less 1 m: -5.4, -6.4, ...: the first is -34.4.
    assert scene.ado_zone[0] == pytest.approx(-4.4)
    assert scene.phantom(30.0) == pytest.approx(-34.4)
    # Creeping on into the turn opens the view: nosed up to the lane (ego_stop_buffer before the zone), the
    # shadow starts past 40 m; where the ego passes the truck on its arc, it starts 18-20 m up the lane.
    assert scene.phantom(12.0) > -21.0
    assert scene.phantom(4.4 + scene.stop_buffer) < -40.0


def test_truck_stands_clear_of_both_paths() -> None:
    """The truck is an occluder only: neither the ego's route nor the oncoming car's lane ever meets it."""
    cfg = env_config(TURN)
    geo = geometry(cfg)
    truck = np.asarray(cfg["occluders"], dtype=np.float64)
    s = np.arange(0.0, geo.route.length, 0.1)
    xy, heading = geo.route.pose(s)
    ego = np.array([box_corners(p, h, 5.0 + 2.0, 2.0 + 2.0) for p, h in zip(xy, heading, strict=True)])
    assert not boxes_overlap(ego, truck).any()  # with 1 m to spare on every side
    a = np.arange(-100.0, 30.0, 0.25)
    ado = np.array([box_corners(p, geo.line.path.heading, 7.0, 4.0) for p in geo.line.position(a)])
    assert not boxes_overlap(ado, truck).any()


def test_turn_pocket_adds_highway_env_lanes_the_car_drives() -> None:
    net = pocket_network("north")
    lanes = [net.get_lane(index) for index in geometry(env_config(TURN)).ado_lanes]
    assert [index[0] for index in geometry(env_config(TURN)).ado_lanes] == ["o2p", "ir2p", "il0p"]
    assert all(lane.position(5.0, 0.0)[0] == pytest.approx(-6.0) for lane in lanes)  # one lane width outward
    assert ("o2p", "ir2p") not in [(a, b) for a in network().graph for b in network().graph[a]]  # stock untouched
    env = gym.make(TURN, config={"ado_behaviours": {"run": 1.0}}).unwrapped
    env.reset(seed=0)
    assert env.road.network is net
    for _ in range(30):
        env.step(np.array([-1.0], dtype=np.float32))  # the ego stops short; the car drives through
        assert abs(net.get_lane(env.ado.lane_index).local_coordinates(env.ado.position)[1]) < 1e-9
    assert env.ado.lane_index[0] in ("ir2p", "il0p")


def test_truck_hides_the_timed_car() -> None:
    """A car timed to meet a fast ego is behind the truck for much of its approach, and so fools aggressive.

    Without the truck, aggressive sees the same cars in time and never collides.
    """
    run = {"ado_behaviours": {"run": 1.0}}
    hidden = approaching = 0

    def count(env: gym.Env) -> None:
        nonlocal hidden, approaching
        u = env.unwrapped
        if u.ado.along < u.geometry.ado_zone[0]:
            approaching += 1
            hidden += not u.ado_visible()

    def collisions(config: dict, on_step: object = None) -> float:
        agent = ModeExpert("aggressive", config=env_config(TURN, config))
        records = evaluate(TURN, agent, 20, 3, env_kwargs={"config": config}, on_step=on_step)
        return sum(r["collision"] for r in records)

    assert collisions(run, count) >= 3
    assert hidden / approaching > 0.3
    assert collisions({**run, "occluders": []}) == 0


# --------------------------------------------------------------- behaviours
def test_turning_ego_stays_on_its_lane_and_collides_by_polygon() -> None:
    env = gym.make(TURN, config={"ado_behaviours": {"absent": 1.0}}).unwrapped
    env.reset(seed=0)
    net = network()
    done = False
    while not done:
        _, _, terminated, truncated, info = env.step(np.array([0.3], dtype=np.float32))
        done = terminated or truncated
        lane = net.get_lane(env.geometry.route.lane_at(env.vehicle.s))
        assert abs(lane.local_coordinates(env.vehicle.position)[1]) < 1e-3
    assert info["outcome"] == "success" and env.vehicle.heading == pytest.approx(-np.pi, abs=0.2)


def test_halting_lead_follows_its_model_then_drives_on() -> None:
    env = gym.make(HALTING, config={"ado_behaviours": {"halt": 1.0}}).unwrapped
    env.reset(seed=3)
    hidden = env.hidden_state()
    p = hidden["ado"]
    h = 1 / env.config["simulation_frequency"]
    predicted = behaviours.simulate(p, *hidden["ado_state"], h, 4 * 80, hidden["ado_clock"])
    speeds = []
    for t in range(80):
        env.step(np.array([-1.0], dtype=np.float32))  # the ego stops: nothing interferes with the lead
        a, v = env.hidden_state()["ado_state"]
        assert abs(a - predicted[4 * t + 3, 0]) < 1e-6 and abs(v - predicted[4 * t + 3, 1]) < 1e-6
        speeds.append(v)
    assert min(speeds) == 0.0 and speeds[-1] > 0.0  # it halted, then drove on
    stopped = np.flatnonzero(np.array(speeds) == 0.0)
    assert (stopped[-1] - stopped[0] + 1) * env.dt == pytest.approx(p.resume_t - behaviours.stop_time(p, h), abs=0.15)


def test_wrong_way_ado_swerves_back_into_its_own_lane() -> None:
    env = gym.make(WRONG, config={"ado_behaviours": {"swerve_early": 1.0}}).unwrapped
    env.reset(seed=0)
    x0 = env.ado.position[0]
    for _ in range(40):
        env.step(np.array([-1.0], dtype=np.float32))
    assert x0 == pytest.approx(2.0) and env.ado.position[0] == pytest.approx(-2.0)  # ego's lane, then its own
