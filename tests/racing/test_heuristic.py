import gymnasium as gym
import numpy as np
import pytest

import racing
from benchmarks import agents
from benchmarks.evaluation import evaluate
from racing.heuristic import HeuristicDriver


@pytest.mark.slow
@pytest.mark.parametrize("track", ["oval", "circuit"])
def test_heuristic_finishes_a_five_lap_race_with_every_car(track):
    env = racing.parallel_env(track=track, laps=5)
    obs, _ = env.reset(seed=0)
    driver = HeuristicDriver()
    last = {}
    while env.agents:
        live = list(env.agents)
        actions, _ = driver.predict(np.stack([obs[a] for a in live]))
        obs, _, terms, truncs, infos = env.step(dict(zip(live, actions, strict=True)))
        last.update(infos)
        assert not any(truncs.values()), "a car ran out of time"
    for agent in env.possible_agents:
        assert last[agent]["laps"] == 5, agent
        assert len(last[agent]["lap_times"]) == 5
        assert np.isfinite(last[agent]["race_time"])
    assert sorted(env.finish_rank) == [1, 2, 3, 4, 5]


def test_heuristic_is_the_registered_opponent_default():
    agent = agents.make("heuristic", "racing/Circuit-v0")
    assert isinstance(agent, HeuristicDriver)
    env = gym.make("racing/Oval-v0")
    assert isinstance(env.unwrapped._opponent, HeuristicDriver)


def test_reward_is_learnable_heuristic_clearly_beats_random():
    kwargs = {"laps": 1, "max_steps": 700}
    heuristic = evaluate("racing/Oval-v0", agents.make("heuristic", "racing/Oval-v0"), 1, 0, env_kwargs=kwargs)
    space = gym.make("racing/Oval-v0").action_space
    rand = evaluate(
        "racing/Oval-v0", agents.make("random", "racing/Oval-v0", action_space=space), 2, 0, env_kwargs=kwargs
    )
    assert heuristic[0]["outcome"] == "finished"
    assert heuristic[0]["return"] > 25.0
    assert max(r["return"] for r in rand) < 5.0


def test_self_play_evaluation_reports_means_over_all_cars():
    records = evaluate(
        "racing/Oval-v0", agents.make("heuristic", "racing/Oval-v0"), 1, 0, env_kwargs={"opponents": "self", "laps": 1}
    )
    r = records[0]
    assert r["cars"] == 5.0 and r["dnf"] == 0.0 and r["laps"] == 1.0
    assert 20.0 < r["race_time_s"] < 60.0 and np.isfinite(r["lap_time_s"])
    for key in ("border_collisions", "car_collisions", "building_collisions", "overtakes", "position"):
        assert key in r
