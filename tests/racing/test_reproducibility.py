"""Committed protocol rows replay bit for bit on one machine (docs/results/racing-reproducibility.md)."""

from pathlib import Path

import numpy as np
import pytest

import racing
from benchmarks.errors import ConfigError
from racing.heuristic import HeuristicDriver
from racing.reproducibility import (
    NudgedActions,
    committed_row,
    differences,
    make_agent,
    nudger,
    on_committed_machine,
    replay,
)

MODELS = Path(__file__).resolve().parents[2] / "docs" / "results" / "racing" / "models"
CROSS_MACHINE = MODELS.parent / "cross-machine"


def test_every_committed_row_is_its_models_seed_plus_the_offset():
    # A row of (agent, seed s, race k) was raced with evaluate(seed=EVAL_SEED_OFFSET + s):
    # evaluate(seed=s) races other races (the "another machine" report of issue 15).
    import csv

    from racing.protocol import EVAL_SEED_OFFSET, _seed
    from racing.reproducibility import PER_RACE

    with open(PER_RACE, newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) > 1000
    for r in rows:
        assert int(r["race_seed"]) == _seed(EVAL_SEED_OFFSET + int(r["seed"]), int(r["race"])), r
    assert _seed(0, 0) != _seed(EVAL_SEED_OFFSET, 0)


def test_heuristic_replays_its_committed_row_exactly():
    from racing.protocol import EVAL_SEED_OFFSET, evaluate

    row = committed_row("heuristic", 0, 0)
    assert row["steps"] == 2740 and row["race_time_s"] == 134.28580455697048
    (new,) = evaluate(HeuristicDriver(), "oval", races=1, seed=EVAL_SEED_OFFSET + 0)  # model seed 0's protocol seed
    assert differences(new, {"race": 0.0, **row}) == {}


@pytest.mark.slow
def test_published_sac_model_replays_its_committed_row_exactly_on_its_machine():
    # Bit for bit where torch picks the recording machine's kernels; elsewhere a learned policy's race is
    # another draw from the same distribution (docs/results/racing-reproducibility.md): every car
    # finishes, within the range of race times measured on both machines.
    import json

    import torch

    threads = torch.get_num_threads()
    try:
        agent = make_agent("sac", "oval", MODELS / "sac_s0", seed=0)  # as `drivebench eval --model` builds it
        row = committed_row("sac", 0, 0)
        new = replay(agent, row)
    finally:
        torch.set_num_threads(threads)
    if on_committed_machine():
        assert differences(new, row) == {}
        return
    times = [committed_row("sac", 0, k)["race_time_s"] for k in range(20)]
    for path in CROSS_MACHINE.glob("sac_s0_*.json"):
        times += json.loads(path.read_text())["here_races"]["race_time_s"]
    assert new["dnf"] == 0 and new["cars_finished"] == 5, new
    assert min(times) <= new["race_time_s"] <= max(times), (new["race_time_s"], min(times), max(times))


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

    nudged = NudgedActions(Fixed(), -1)
    first, _ = nudged.predict(None)
    below, above = np.nextafter(np.float32(0.5), np.float32(-1)), np.nextafter(np.float32(0.5), np.float32(2))
    assert first[0, 0] == below and first[1, 0] == 0.5 and (first[:, 1] == 0.5).all()
    assert (nudged.predict(None)[0] == 0.5).all()  # only the first step
    noisy = NudgedActions(Fixed(), 1, every_step=True)
    for _ in range(3):
        steer = noisy.predict(None)[0][:, 0]
        assert set(steer.tolist()) <= {float(below), float(above)}
