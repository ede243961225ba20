"""Committed protocol rows replay bit for bit on one machine (docs/results/racing-reproducibility.md)."""

from pathlib import Path

import numpy as np
import pytest

import racing
from benchmarks.errors import ConfigError
from racing.heuristic import HeuristicDriver
from racing.reproducibility import (
    NudgedFirstAction,
    committed_row,
    differences,
    make_agent,
    nudger,
    replay,
)

MODELS = Path(__file__).resolve().parents[2] / "docs" / "results" / "racing" / "models"


def test_heuristic_replays_its_committed_row_exactly():
    row = committed_row("heuristic", 0, 0)
    assert row["steps"] == 2740 and row["race_time_s"] == 134.28580455697048
    assert differences(replay(HeuristicDriver(), row), row) == {}


@pytest.mark.slow
def test_published_sac_model_replays_its_committed_row_exactly():
    import torch

    threads = torch.get_num_threads()
    try:
        agent = make_agent("sac", "oval", MODELS / "sac_s0", seed=0)  # as `drivebench eval --model` builds it
        row = committed_row("sac", 0, 0)
        assert differences(replay(agent, row), row) == {}
    finally:
        torch.set_num_threads(threads)


def test_differences_name_the_columns_that_moved():
    old = {"steps": 10.0, "race_time_s": float("nan"), "laps": 5.0}
    assert differences({"steps": 10, "race_time_s": float("nan"), "laps": 5.0}, old) == {}
    assert differences({"steps": 11, "race_time_s": float("nan"), "laps": 5.0}, old) == {"steps": (11.0, 10.0)}
    with pytest.raises(ConfigError, match="no row"):
        committed_row("heuristic", 0, 999)


def test_nudges_move_by_exactly_the_asked_ulps():
    env = racing.parallel_env(num_agents=2)
    env.reset(seed=0)
    x = env.world.bodies[0].position.x
    nudger(3)(env)
    assert env.world.bodies[0].position.x == np.nextafter(np.nextafter(np.nextafter(x, np.inf), np.inf), np.inf)

    class Fixed:
        def predict(self, obs, deterministic=True):
            return np.full((2, 2), 0.5, dtype=np.float32), None

    nudged = NudgedFirstAction(Fixed(), -1)
    first, _ = nudged.predict(None)
    assert first[0, 0] == np.nextafter(np.float32(0.5), np.float32(-1)) and first[1, 0] == 0.5
    assert (nudged.predict(None)[0] == 0.5).all()  # only the first step
