"""Scripted agents and data generation plan with the config of the env they act in, not the seed defaults.

Before they did, on these configs (60 episodes, ``benchmarks.evaluate`` seed 7, the
agents built by the registry): the oracle collided in 2 (``FASTER_ADO``), 2
(``SLOW_CAR``) and 11 (``SHIFTED``) episodes, ``expert-normal`` in 2 and 33,
``expert-aggressive`` in 27 and the per-step random switch (``expert-switch-1``) in 13 (``SHIFTED``); and with
``throttle_accel=3.0`` alone the oracle collided in 4 of 200 (seed 5).
"""

import numpy as np
import pytest

from benchmarks import agents
from benchmarks.evaluation import evaluate
from nearaccident import data
from nearaccident.env import SCENARIO_DEFAULTS, scenario_config
from nearaccident.experts import CONFLICT_HALF_WIDTH, ScenarioConstants
from nearaccident.oracle import Oracle
from nearaccident.scenario import conflict_half_width

ENV = "nearaccident/Intersection-v0"
SCRIPTED = ("oracle", "expert-timid", "expert-normal", "expert-aggressive", "expert-switch", "expert-switch-1")
CONFIGS = {
    # weaker car, faster start, faster ados that may start closer or further
    "FASTER_ADO": {
        "throttle_accel": 3.0,
        "ego_start_speed": 12.0,
        "ado_speed_range": (5.0, 10.0),
        "ado_pos_range": (58.0, 110.0),
    },
    "SLOW_CAR": {"throttle_accel": 2.0, "ego_start_speed": 8.0},
    "SHIFTED": {"crossing_pos": 40.0, "success_pos": 50.0, "ado_pos_range": (50.0, 90.0)},
}


@pytest.mark.parametrize("name", SCRIPTED)
@pytest.mark.parametrize("config", CONFIGS, ids=list(CONFIGS))
def test_scripted_agents_never_collide_under_changed_dynamics_and_ranges(name, config):
    records = evaluate(ENV, agents.make(name, ENV, seed=0), 100, seed=7, env_kwargs={"config": CONFIGS[config]})
    collisions = [r["episode"] for r in records if r["outcome"] == "collision"]
    assert collisions == [], (name, config, collisions)


def test_the_env_binds_its_actual_config_into_the_agent():
    oracle = agents.make("oracle", ENV)
    assert oracle.cfg.throttle_accel == SCENARIO_DEFAULTS["throttle_accel"]  # built for the ID: the registered config
    evaluate(ENV, oracle, 1, seed=0, env_kwargs={"config": {"throttle_accel": 3.0, "simulation_frequency": 20}})
    assert oracle.cfg.throttle_accel == 3.0 and oracle.cfg.substeps == 2
    expert = agents.make("expert-normal", ENV)
    evaluate(
        ENV,
        expert,
        1,
        seed=0,
        env_kwargs={"config": {"crossing_pos": 40.0, "success_pos": 50.0, "ado_pos_range": (50.0, 90.0)}},
    )
    assert expert.constants.crossing_pos == 40.0


def test_conflict_zone_follows_speeds_and_substeps():
    assert CONFLICT_HALF_WIDTH == conflict_half_width(SCENARIO_DEFAULTS) == 4.0  # 3.5 m + 20 m/s / 40 Hz
    assert ScenarioConstants.from_config({"simulation_frequency": 20}).conflict_half_width == pytest.approx(4.5)
    assert ScenarioConstants.from_config({"ado_speed_range": (4.0, 30.0)}).conflict_half_width == pytest.approx(
        3.5 + 30 / 40
    )


def test_scenario_config_of_an_env_id():
    assert scenario_config(ENV) == SCENARIO_DEFAULTS
    assert scenario_config(ENV, {"throttle_accel": 2.0})["throttle_accel"] == 2.0
    from benchmarks.errors import UnknownEnvError

    with pytest.raises(UnknownEnvError, match="Nope-v0"):
        scenario_config("nearaccident/Nope-v0")
    assert Oracle(scenario_config(ENV, {"max_steps": 50})).cfg.max_steps == 50


def test_synthetic_states_cover_the_env_config_box():
    config = {
        "crossing_pos": 40.0,
        "success_pos": 50.0,
        "ado_pos_range": (50.0, 90.0),
        "ego_speed_range": (0.0, 15.0),
        "ado_speed_range": (2.0, 5.0),
    }
    ds = data.collect(ENV, 0, data.DataConfig(episodes=3, synthetic_states=2000), env_config=config)
    synthetic = ds.arrays["obs"][ds.arrays["episode"] < 0].astype(np.float64) * [100, 20, 100, 20]
    assert synthetic[:, 0].min() >= 0.0 and synthetic[:, 0].max() <= 50.0
    assert synthetic[:, 1].max() <= 15.0 + 1e-4
    assert synthetic[:, 2].min() >= 10.0 - 1e-4 and synthetic[:, 2].max() <= 90.0 + 1e-4
    assert synthetic[:, 3].min() >= 2.0 - 1e-4 and synthetic[:, 3].max() <= 5.0 + 1e-4
    assert synthetic[:, 2].max() > 85.0 and synthetic[:, 3].max() > 4.9  # the whole box, not the seed's
    assert ds.meta["env_config"]["crossing_pos"] == 40.0
