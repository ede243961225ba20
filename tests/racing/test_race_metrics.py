"""The race figures every racing episode row carries (:func:`racing.metrics.race_metrics`)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from benchmarks import agents
from benchmarks.evaluation import evaluate
from racing import protocol
from racing.metrics import gaps


def test_gaps_are_circular_and_skip_cars_not_racing():
    dist = np.array([0.0, 2.0, 51.0, 10.0])
    assert gaps(dist, np.array([True, True, True, False]), 50.0).tolist() == pytest.approx([1.0, 1.0, 1.0])
    assert gaps(dist, np.array([True, True, False, True]), 50.0).tolist() == pytest.approx([2.0, 2.0, 8.0])
    assert gaps(dist, np.array([True, False, False, False]), 50.0).shape == (0,)


def test_a_self_play_episode_carries_the_protocol_race_of_the_same_seed():
    """The heuristic is row-independent, so the runner's self-play episode is the protocol's race, figure for figure."""
    (record,) = evaluate(
        "racing/Oval-v0",
        agents.make("heuristic", "racing/Oval-v0"),
        1,
        seed=3,
        env_kwargs={"opponents": "self", "laps": 1, "start_jitter": 0.5},
    )
    row = protocol.run_race(agents.make("heuristic", "racing/Oval-v0"), "oval", record["episode_seed"], laps=1)
    assert record["cars"] == 5 and record["cars_finished"] == row["cars_finished"] == 5
    assert record["all_finished"] == 1.0
    assert record["gap_m"] == pytest.approx(row["gap_m"], rel=1e-12) and 0 < record["gap_m"] < 563.0
    assert record["race_overtakes"] == row["overtakes"]
    assert record["race_overtakes"] == pytest.approx(record["overtakes"] * 5)
    assert record["border_per_lap"] == pytest.approx(row["border_collisions"] / row["laps"])
    assert record["car_per_lap"] == pytest.approx(row["car_collisions"] / row["laps"])
    assert record["race_time_s"] == pytest.approx(row["race_time_s"])


def test_a_race_without_a_lap_has_no_per_lap_figure_and_no_finisher():
    (record,) = evaluate(
        "racing/Oval-v0",
        agents.make("heuristic", "racing/Oval-v0"),
        1,
        seed=0,
        env_kwargs={"opponents": "self", "laps": 1, "max_steps": 40},
    )
    assert record["cars_finished"] == 0.0 and record["all_finished"] == 0.0
    assert math.isnan(record["border_per_lap"]) and math.isnan(record["car_per_lap"])
    assert record["dnf"] == 1.0 and math.isnan(record["gap_m"])  # 2 s: no car is past the start line yet
