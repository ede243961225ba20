"""A new track is one JSON file: drop it into a tracks directory and race it."""

import json

import gymnasium as gym
import numpy as np
import pytest

import racing
from benchmarks import agents
from racing.catalogue import TRACKS_DIR
from racing.heuristic import HeuristicDriver
from racing.protocol import run_race
from racing.track import centreline_from_recipe


@pytest.fixture(scope="module")
def wide(tmp_path_factory):
    """``wide.json``: a longer oval with 8 m half width, written as a user would."""
    directory = tmp_path_factory.mktemp("tracks")
    data = json.loads((TRACKS_DIR / "oval.json").read_text())
    data["name"] = "wide"
    data["description"] = "A test track: the oval with a 180 m back straight and 16 m of asphalt."
    data["recipe"] = [["S", 60, 20], ["A", 45, 180], ["S", 180, 20], ["A", 45, 180], ["S", 120, 20]]
    data["centreline"] = centreline_from_recipe(data["recipe"])
    data["half_width"] = 8.0
    data["inner_border"] = [[59.0, 202.372], [380.372, 523.743]]  # along both bends, 1 m beyond each end
    data["lap_time_ref"] = 34.0
    (directory / "wide.json").write_text(json.dumps(data))
    yield directory
    gym.registry.pop("racing/Wide-v0", None)  # other tests list the registered envs


def test_a_dropped_in_track_is_registered_and_raced_by_the_heuristic(wide):
    found = racing.register_tracks(wide)
    assert found == {"racing/Wide-v0": "wide"} and "racing/Wide-v0" in gym.registry
    heuristic = agents.make("heuristic", "racing/Wide-v0")
    assert heuristic.half_width == 8.0  # read from the file: observation 42 is offset / 8 m here
    env = gym.make("racing/Wide-v0", laps=1)
    obs, _ = env.reset(seed=0)
    assert env.unwrapped.race.track.length == pytest.approx(360 + 2 * np.pi * 45, rel=1e-3)
    row = run_race(heuristic, str(wide / "wide.json"), seed=1, laps=1)
    assert row["cars_finished"] == 5 and row["resets"] == 0 and row["border_collisions"] == 0
    assert 20 < row["race_time_s"] < 60


def test_the_heuristic_needs_the_tracks_width(wide):
    # Read with the oval's 7 m instead of 8 m, value 42 gives a wrong lateral offset: the
    # driver still goes round, but off its line; the width is not a constant of the driver.
    right = HeuristicDriver.for_track(str(wide / "wide.json"))
    assert right.half_width == 8.0 and HeuristicDriver().half_width == 7.0
    obs = np.zeros(44, dtype=np.float32)
    obs[[0, 34, 42]] = 1.0, 0.5, 0.1  # 20 m/s on a straight, 10 % of the half width left of the centreline
    assert right.predict(obs)[0][0] != HeuristicDriver().predict(obs)[0][0]
