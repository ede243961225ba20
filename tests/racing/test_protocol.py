"""The paper's evaluation protocol counts races, laps and collisions right on scripted drivers."""

import numpy as np
import pytest

from racing import protocol
from racing.heuristic import HeuristicDriver


class Constant:
    """Every car applies the same fixed [steer, throttle]."""

    def __init__(self, steer: float, throttle: float) -> None:
        self.action = np.array([steer, throttle], dtype=np.float32)

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        return np.tile(self.action, (len(obs), 1)), state


def test_heuristic_finishes_every_lap_of_every_race():
    rows = protocol.evaluate(HeuristicDriver(), "oval", races=2, laps=1, seed=3)
    assert [r["race"] for r in rows] == [0, 1]
    assert rows[0]["race_seed"] != rows[1]["race_seed"]
    for r in rows:
        assert r["cars_finished"] == 5 and r["dnf"] == 0 and r["laps"] == 1.0
        # One lap: the race time is the lap plus the run from the grid to the line.
        assert 0.0 < r["race_time_s"] - r["lap_time_s"] < 10.0
        assert 15.0 < r["lap_time_s"] < 60.0
        assert np.isfinite(r["gap_m"]) and 0.0 < r["gap_m"] < 563.0
    s = protocol.summarize(rows)
    assert s["races"] == 2 and s["races_not_finished"] == 0
    assert s["border_collisions_per_lap"] == pytest.approx(np.mean([r["border_collisions"] for r in rows]))


def test_parked_cars_finish_nothing_and_touch_nothing():
    rows = protocol.evaluate(Constant(0.0, 0.0), "oval", races=1, laps=1, max_steps=60)
    r = rows[0]
    assert r["steps"] == 60 and r["cars_finished"] == 0 and r["dnf"] == 5 and r["laps"] == 0
    assert np.isnan(r["race_time_s"]) and np.isnan(r["lap_time_s"])
    assert r["border_collisions"] == 0 and r["car_collisions"] == 0 and r["overtakes"] == 0
    assert protocol.summarize(rows)["races_not_finished"] == 1


def test_full_throttle_straight_hits_the_border():
    # The grid is on a straight that ends in a bend: flat out without steering, every car reaches the wall.
    r = protocol.evaluate(Constant(0.0, 1.0), "oval", races=1, laps=1, max_steps=400)[0]
    assert r["cars_finished"] == 0
    assert r["border_collisions"] + r["building_collisions"] >= 1.0


def test_protocol_is_deterministic_and_seeded():
    a = protocol.evaluate(HeuristicDriver(), "oval", races=1, laps=1, seed=5)
    b = protocol.evaluate(HeuristicDriver(), "oval", races=1, laps=1, seed=5)
    c = protocol.evaluate(HeuristicDriver(), "oval", races=1, laps=1, seed=6)
    assert a == b
    assert a[0]["race_seed"] != c[0]["race_seed"]


def test_along_track_gap_is_circular():
    length = 100.0
    dist = np.array([1.0, 99.0, 50.0, 250.0])  # car 3 is two laps on, 50 m round: next to car 2
    gaps = protocol._along_track_gap(dist, np.array([True, True, True, False]), length)
    assert gaps == pytest.approx([2.0, 2.0, 49.0])
    assert protocol._along_track_gap(dist, np.array([True, False, False, False]), length) == []
