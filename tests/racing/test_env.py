import math
import warnings

import gymnasium as gym
import numpy as np
import pytest
from pettingzoo.test import parallel_api_test, parallel_seed_test

import racing
from benchmarks.errors import ConfigError, InvalidActionError
from tests.racing.helpers import coast, launch, single_car


def test_pettingzoo_parallel_api():
    parallel_api_test(racing.parallel_env(laps=1, max_steps=300), num_cycles=300)


def test_pettingzoo_parallel_seed():
    parallel_seed_test(lambda: racing.parallel_env(laps=1, max_steps=200), num_cycles=200)


@pytest.mark.parametrize("env_id", ["racing/Oval-v0", "racing/Circuit-v0"])
def test_gymnasium_and_sb3_check_env(env_id):
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gym.make(env_id, max_steps=100).unwrapped  # outside: gym.make warns that a -v1 of the ID exists
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the checkers warn about real problems
        check_env(env, skip_render_check=False)
    sb3_check_env(gym.make(env_id, max_steps=100).unwrapped, warn=True)


def test_same_seed_same_race_whole_rollout():
    def rollout(seed):
        env = racing.parallel_env(max_steps=150)
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(3)
        trace = []
        while env.agents:
            obs, rew, *_ = env.step({a: rng.uniform(-1, 1, 2) for a in env.agents})
            trace.append(np.concatenate([obs[a] for a in sorted(obs)] + [[rew[a] for a in sorted(rew)]]))
        return np.array(trace)

    a, b, c = rollout(7), rollout(7), rollout(8)
    assert np.array_equal(a, b)
    assert not np.array_equal(a[:1], c[:1])  # another seed deals another grid


def test_observation_is_44_values_in_the_documented_ranges():
    env = racing.parallel_env()
    obs, _ = env.reset(seed=0)
    o = obs["car_0"]
    assert o.shape == (44,) and o.dtype == np.float32
    assert env.observation_space("car_0").contains(o)
    assert o[34] == pytest.approx(0.0, abs=1e-6)  # at rest
    assert o[38] == pytest.approx(1.0, abs=1e-6)  # heading along the start line
    assert o[39] < 0  # behind the line
    assert abs(o[41]) < 1e-6  # aligned with the centreline
    assert env.observation_space("car_0") is env.observation_space("car_0")


def test_unknown_config_key_names_it_and_lists_allowed():
    with pytest.raises(ConfigError, match="lapz") as err:
        racing.parallel_env(lapz=3)
    assert "laps" in str(err.value) and "max_steps" in str(err.value)
    with pytest.raises(ConfigError, match="car_crash"):
        racing.parallel_env(rewards={"car_crash": -1.0})
    with pytest.raises(ConfigError, match="tyre"):
        racing.parallel_env(car={"tyre": 1.0})
    with pytest.raises(ConfigError, match="opponents"):
        gym.make("racing/Oval-v0", opponents=42)
    with pytest.raises(ConfigError, match="laps"):
        racing.parallel_env(laps=0)


@pytest.mark.parametrize("value", [math.inf, -math.inf, math.nan, "1", True])
def test_reward_config_rejects_non_finite_and_non_numbers(value):
    from racing.rewards import RewardConfig

    with pytest.raises(ConfigError, match="lap.*finite number"):
        RewardConfig.from_dict({"lap": value})
    with pytest.raises(ConfigError, match="car_collision"):
        racing.parallel_env(rewards={"car_collision": value})
    assert RewardConfig.from_dict({"lap": 1e300}).lap == 1e300  # large but finite is allowed


@pytest.mark.parametrize(
    ("actions", "match"),
    [
        ({"car_0": [float("nan"), 0.0]}, "car_0.*finite"),
        ({"car_0": [0.0, float("inf")]}, "car_0.*finite"),
        ({"car_0": [0.0, 0.0, 1.0]}, "car_0.*shape"),
        ({"car_0": [0.0, 0.0], "car_9": [0.0, 0.0]}, "car_9"),
        ({"car_0": "fast"}, "car_0.*fast"),
    ],
)
def test_bad_actions_raise_typed_errors_naming_agent_and_value(actions, match):
    env = single_car()
    with pytest.raises(InvalidActionError, match=match):
        env.step(actions)


def test_gym_view_rejects_bad_actions_too():
    env = gym.make("racing/Oval-v0")
    env.reset(seed=0)
    with pytest.raises(InvalidActionError, match="car_0"):
        env.step(np.array([np.nan, 0.0], dtype=np.float32))


def _cp_state(env):
    return int(env.passed[0]), int(env.laps[0])


def test_checkpoint_reverse_exploit_is_closed():
    env = single_car()
    cp1 = env.track.checkpoints[1].s
    launch(env, 0, -3.0, speed=12.0)  # cross the start line: the race starts
    coast(env, 8)
    assert env.started[0]
    honest = None
    total = 0.0
    for _ in range(4):  # nose into checkpoint 1, then back out the way we came
        launch(env, 0, cp1 - 4.0, speed=8.0)
        terms, _ = coast(env, 4)
        total += terms.get("checkpoint", 0.0)
        assert env.passed[0] == 1
        honest = honest or terms["checkpoint"]
        terms, _ = coast(env, 60, action=(0.0, -1.0))  # brake, then reverse out (3 s)
        total += terms.get("checkpoint", 0.0)
        assert env.passed[0] == 0  # un-passed: the entry was taken back
    assert honest > 0.0
    assert total == pytest.approx(0.0, abs=1e-9)  # four dips earned nothing
    # Reversing right through a checkpoint costs.
    launch(env, 0, cp1 + 3.0, speed=0.0)
    terms, _ = coast(env, 30, action=(0.0, -1.0))
    assert terms["checkpoint"] < 0.0


def test_lap_counts_only_with_checkpoints_in_order():
    env = single_car()
    cps = env.track.checkpoints
    launch(env, 0, -4.0)
    coast(env, 3)
    assert env.started[0] and env.laps[0] == 0
    # Skip every checkpoint: back to the line and across it.
    launch(env, 0, 10.0)
    coast(env, 1)
    launch(env, 0, -4.0)
    terms, _ = coast(env, 3)
    assert env.laps[0] == 0 and terms["lap"] == 0.0
    # Out of order: the last one first, then the rest.
    for k in [len(cps) - 1, *range(1, len(cps) - 1)]:
        launch(env, 0, cps[k].s - 4.0)
        coast(env, 3)
    launch(env, 0, -4.0)
    coast(env, 3)
    assert env.laps[0] == 0
    # In order: one lap, with a positive lap reward.
    for k in range(1, len(cps)):
        launch(env, 0, cps[k].s - 4.0)
        coast(env, 3)
    assert env.passed[0] == len(cps) - 1
    launch(env, 0, -4.0)
    terms, info = coast(env, 3)
    assert env.laps[0] == 1 and terms["lap"] > 0.0
    assert info["laps"] == 1 and len(info["lap_times"]) == 1


def test_lap_time_is_interpolated_at_the_line():
    env = single_car()
    launch(env, 0, -4.0, speed=20.0)
    coast(env, 3)
    t0 = float(env.lap_start[0])
    # front at the zone's entry face when the centre is 2.25 + 0.5 m before the line, at 20 m/s
    assert t0 == pytest.approx((4.0 - 2.75) / 20.0, abs=0.02)


def test_finished_car_is_parked_and_terminated():
    env = racing.parallel_env(num_agents=2, laps=1)
    env.reset(seed=0)
    cps = env.track.checkpoints
    launch(env, 0, -4.0)
    coast(env, 3)
    for k in range(1, len(cps)):
        launch(env, 0, cps[k].s - 4.0)
        coast(env, 3)
    launch(env, 0, -4.0)
    finished = False
    for _ in range(3):
        _, _, terms, truncs, infos = env.step({a: np.zeros(2) for a in env.agents})
        if terms.get("car_0"):
            finished = True
            assert infos["car_0"]["race_time"] > 0
            break
    assert finished and "car_0" not in env.agents and env.agents == ["car_1"]
    assert not env.world.active[0]


def test_spin_out_resets_to_the_pit_with_a_penalty():
    env = single_car()
    launch(env, 0, 20.0)
    total = {}
    for _ in range(12):  # 0.6 s spinning at 12 rad/s
        env.world.bodies[0].angular_velocity = 12.0
        terms, info = coast(env, 1)
        for k, v in terms.items():
            total[k] = total.get(k, 0.0) + v
    assert info["resets"] == 1
    assert total["reset"] == pytest.approx(-5.0)
    x, y = env.world.bodies[0].position
    assert math.hypot(x - env.track.pit_slots[0][0], y - env.track.pit_slots[0][1]) < 3.0
    assert not env.started[0]  # the lap restarts from the pit


def test_stuck_against_a_wall_resets_to_the_pit():
    env = single_car()
    launch(env, 0, 10.0, lateral=-6.0, speed=2.0, turn=-math.pi / 2)
    _, info = coast(env, 80, action=(0.0, 0.05))  # barely pushing into the outer wall
    assert info["resets"] >= 1


@pytest.mark.parametrize(
    ("key", "lateral", "turn", "s"),
    [
        ("border_collisions", -4.0, -math.pi / 2, 10.0),
        ("inner_border_collisions", 6.0, math.pi / 2, 110.0),
    ],
)
def test_env_counts_collisions_and_penalises_them(key, lateral, turn, s):
    env = single_car()
    launch(env, 0, s, lateral=lateral, speed=10.0, turn=turn)
    terms, info = coast(env, 20, action=(0.0, 0.3))
    assert info[key] >= 1
    assert terms["collision"] < 0.0 and terms["contact"] < 0.0


def test_building_and_car_collisions_are_counted_in_info():
    env = racing.parallel_env(num_agents=2)
    env.reset(seed=0)
    env.world.place(0, np.array([-90.0, 45.0, 0.0]))
    env.world.bodies[0].velocity = (10.0, 0.0)
    env.world.place(1, np.array([-20.0, 20.0, math.pi]))
    env.world.place(1, np.array([-20.0, 20.0, math.pi]))
    _, info0 = coast(env, 20, action=(0.0, 0.3))
    assert info0["building_collisions"] >= 1 and info0["car_collisions"] == 0
    env.world.place(0, np.array([-30.0, 20.0, 0.0]))
    env.world.bodies[0].velocity = (6.0, 0.0)
    _, info0 = coast(env, 20, action=(0.0, 0.3))
    assert info0["car_collisions"] >= 1


def test_infield_penalty_is_paid_back_on_leaving():
    env = single_car()
    launch(env, 0, 60.0, lateral=5.0, speed=6.0, turn=math.pi / 3)  # into the infield on the first bend
    terms_in, info = coast(env, 8)
    assert info["infield_time"] > 0.0
    assert terms_in["infield"] < -0.9
    launch(env, 0, 20.0, speed=6.0)  # back onto the asphalt
    terms_out, _ = coast(env, 2)
    assert terms_out["infield"] == pytest.approx(1.0, abs=1e-9)


def test_checkpoint_reward_is_the_hand_computed_one_and_scales_with_its_weight():
    # One car, its race started, coasting through checkpoint 1 at 10 m/s: the only term
    # is checkpoint x v_along / speed_ref = 1 x 10 / 20 = 0.5 (drag and rolling
    # resistance take about 0.3 m/s^2 off the speed on the way, 1 %).
    def through_checkpoint(**rewards):
        env = single_car(rewards=rewards)
        assert env.track.speed_ref == 20.0 and env.reward_config.checkpoint == rewards.get("checkpoint", 1.0)
        launch(env, 0, -3.0, speed=12.0)
        coast(env, 8)
        assert env.started[0] and env.passed[0] == 0
        launch(env, 0, env.track.checkpoints[1].s - 3.0, speed=10.0)
        total = 0.0
        for _ in range(6):
            _, rew, _, _, infos = env.step({"car_0": np.zeros(2)})
            total += rew["car_0"]
        assert env.passed[0] == 1
        return total

    plain = through_checkpoint()
    assert plain == pytest.approx(10.0 / 20.0, rel=0.02)
    assert through_checkpoint(checkpoint=3.0) == pytest.approx(3 * plain, rel=1e-9)
    assert through_checkpoint(checkpoint=0.0) == 0.0


def test_wall_contact_costs_its_begin_then_contact_per_s_times_dt_each_step():
    # Nosed into the outer wall and barely pushing: the first contact costs
    # border_collision (-1) plus part of a step of contact; every step in steady
    # contact costs contact_per_s x dt = -0.5 x 0.05 s = -0.025, nothing else.
    env = single_car()
    launch(env, 0, 10.0, lateral=-6.0, speed=2.0, turn=-math.pi / 2)
    rewards, begins = [], []
    for _ in range(30):
        _, rew, _, _, infos = env.step({"car_0": np.array([0.0, 0.05])})
        rewards.append(rew["car_0"])
        begins.append(infos["car_0"]["border_collisions"])
    first = begins.index(1)
    assert -1.025 - 1e-9 <= rewards[first] <= -1.0
    steady = [r for k, r in enumerate(rewards) if k > first + 2 and begins[k] == begins[k - 1] == 1]
    assert len(steady) >= 20
    assert steady == pytest.approx([-0.025] * len(steady), abs=1e-9)


def test_truncation_at_max_steps():
    env = racing.parallel_env(max_steps=5)
    env.reset(seed=0)
    for _ in range(4):
        _, _, terms, truncs, _ = env.step({a: np.zeros(2) for a in env.agents})
        assert not any(truncs.values())
    _, _, terms, truncs, _ = env.step({a: np.zeros(2) for a in env.agents})
    assert all(truncs.values()) and not any(terms.values()) and env.agents == []


def test_overtakes_count_position_gains_once():
    env = racing.parallel_env(num_agents=2)
    env.reset(seed=0)
    launch(env, 0, 30.0, lateral=-3.0, speed=5.0)
    launch(env, 1, 20.0, lateral=3.0, speed=15.0)
    env.started[:] = True
    env.passed[:] = 1
    _, info = coast(env, 1, action=(0.0, 0.0))
    assert env.race_state.ranks.tolist() == [1, 2]
    infos = None
    for _ in range(30):
        _, _, _, _, infos = env.step({a: np.array([0.0, 0.2 if a == "car_1" else 0.0]) for a in env.agents})
    assert infos["car_1"]["overtakes"] == 1 and infos["car_0"]["overtakes"] == 0
    assert infos["car_1"]["position"] == 1 and infos["car_0"]["position"] == 2


def test_backing_out_of_the_line_undoes_the_lap():
    env = single_car()
    cps = env.track.checkpoints
    launch(env, 0, -4.0)
    coast(env, 3)
    for k in range(1, len(cps)):
        launch(env, 0, cps[k].s - 4.0)
        coast(env, 3)
    launch(env, 0, -4.0, speed=8.0)
    first, _ = coast(env, 4)
    assert env.laps[0] == 1 and first["lap"] > 0.0
    back, _ = coast(env, 60, action=(0.0, -1.0))  # brake and reverse out behind the line
    assert env.laps[0] == 0 and env.lap_times[0] == []
    assert back["lap"] == pytest.approx(-first["lap"])
    launch(env, 0, -4.0, speed=8.0)
    again, info = coast(env, 4)
    assert env.laps[0] == 1 and info["laps"] == 1
    assert 0.0 < again["lap"] <= first["lap"]  # the same lap, later: never more (here both hit the 2x cap)


def test_start_jitter_moves_each_car_within_bounds_and_varies_with_the_seed():
    exact = racing.parallel_env(num_agents=5)
    exact.reset(seed=3)
    slots = exact.track.grid_slots[exact.grid_order][:, :2]
    assert np.allclose(exact.world.state()[:, :2], slots)  # default 0: the exact slots
    env = racing.parallel_env(num_agents=5, start_jitter=0.8)
    env.reset(seed=3)
    moved = env.world.state()[:, :2] - env.track.grid_slots[env.grid_order][:, :2]
    assert 0 < np.abs(moved).max() <= 0.8 + 1e-9
    first = env.world.state()[:, :2].copy()
    env.reset(seed=4)
    env.reset(seed=3)
    assert np.allclose(env.world.state()[:, :2], first)  # seeded
    with pytest.raises(ConfigError, match="start_jitter"):
        racing.parallel_env(start_jitter=2.0)


def test_jitter_makes_identical_deterministic_drivers_race_differently():
    from racing.heuristic import HeuristicDriver
    from racing.protocol import run_race

    a, b = (run_race(HeuristicDriver(), "oval", s, laps=1, start_jitter=0.5)["race_time_s"] for s in (1, 2))
    assert np.isfinite(a) and np.isfinite(b) and a != b


def test_reset_options_fix_grid_and_pit_order_and_reject_bad_ones():
    env = racing.parallel_env(num_agents=3)
    env.reset(seed=0, options={"grid_order": [4, 0, 2], "pit_order": [2, 1, 0]})
    assert list(env.grid_order) == [4, 0, 2]
    assert np.allclose(env.world.state()[0, :2], env.track.grid_slots[4][:2])
    env._reset_to_pit(0)
    assert np.allclose(env.world.state()[0, :2], env.track.pit_slots[2][:2])  # car 0 -> pit slot 2
    env.reset(seed=0, options={"pit_order": "random"})
    assert sorted(env.pit_order) == sorted(set(env.pit_order.tolist())) and len(env.pit_order) == 3
    for bad in ({"pit_order": [0, 0, 1]}, {"grid_order": [0, 1]}, {"grid_order": [0, 1, 9]}, {"pit_order": "sorted"}):
        with pytest.raises(ConfigError, match="order"):
            env.reset(seed=0, options=bad)
    env.reset(seed=0, options={"options": 1})  # other keys are ignored (the PettingZoo API test sends one)


def test_race_distance_is_public_and_grows_as_cars_drive():
    env = single_car()
    launch(env, 0, 20.0)
    before = env.race_distance
    coast(env, 10)
    assert env.race_distance[0] > before[0] + 5.0
    env.race_distance[0] = -1e9  # a copy
    assert env.race_distance[0] > -1e9


class _CountingDriver:
    """The heuristic behind an SB3-shaped predict that is not the HeuristicDriver class: counts calls and rows."""

    def __init__(self):
        from racing.heuristic import HeuristicDriver

        self.driver, self.calls, self.rows = HeuristicDriver(), 0, 0

    def predict(self, obs, deterministic=True):
        self.calls += 1
        self.rows += len(np.atleast_2d(obs))
        return self.driver.predict(obs, deterministic=deterministic)


def _self_play_race(batch_opponents, env_id="racing/Oval-v0"):
    env = gym.make(env_id, opponents="self", laps=1, start_jitter=0.5, batch_opponents=batch_opponents)
    agent = _CountingDriver()
    env.unwrapped.bind_agent(agent)
    obs, _ = env.reset(seed=3)
    steps, done = 0, False
    while not done:
        obs, _, terminated, truncated, info = env.step(agent.driver.predict(obs)[0])
        steps, done = steps + 1, terminated or truncated
    return agent, steps, info["episode_metrics"], env.unwrapped.race.steps


def test_batched_opponents_ask_one_predict_per_step_and_race_the_same_with_a_row_independent_driver():
    per_car, steps, metrics, race_steps = _self_play_race(False)
    batched, steps_b, metrics_b, race_steps_b = _self_play_race(True)
    assert (steps, race_steps, metrics) == (steps_b, race_steps_b, metrics_b)  # the heuristic is row-independent
    assert batched.rows == per_car.rows
    assert batched.calls <= race_steps < 3 * race_steps < per_car.calls == per_car.rows  # at most one call a step
    with pytest.raises(ConfigError, match="batch_opponents"):
        gym.make("racing/Oval-v0", batch_opponents="yes")


def test_batched_opponents_by_default_with_observation_v1_only():
    v1 = gym.make("racing/Oval-v0", opponents="self", observation="v1").unwrapped
    assert v1.batch_opponents and not gym.make("racing/Oval-v0", opponents="self").unwrapped.batch_opponents


def test_an_agent_of_one_observation_falls_back_to_per_car_calls_unless_batching_was_asked():
    from benchmarks import agents

    for batch, ok in ((None, True), (True, False)):
        env = gym.make("racing/Oval-v0", opponents="self", observation="v1", max_steps=5, batch_opponents=batch)
        env.unwrapped.bind_agent(agents.make("random", "racing/Oval-v0", seed=0, action_space=env.action_space))
        env.reset(seed=0)
        if ok:
            env.step(env.action_space.sample())
            assert not env.unwrapped.batch_opponents
        else:
            with pytest.raises(ConfigError, match="batch_opponents=False"):
                env.step(env.action_space.sample())
