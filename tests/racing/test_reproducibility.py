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


def test_the_replay_uses_the_protocol_suites_own_cells():
    from benchmarks.runner.suites import load_suite
    from racing.reproducibility import EPISODES, PROTOCOL_ENV_KWARGS, RUN_SEED_OFFSET

    (oval,) = [
        e
        for e in load_suite(str(EPISODES.parents[4] / "racing/suites/protocol.yaml")).envs
        if e.env_id == "racing/Oval-v0"
    ]
    assert dict(oval.env_kwargs) == PROTOCOL_ENV_KWARGS
    from benchmarks.runner.cells import EVAL_SEED_OFFSET

    assert RUN_SEED_OFFSET == EVAL_SEED_OFFSET


def test_every_committed_row_is_its_cells_run_seed_episode():
    import csv

    from benchmarks.evaluation import episode_seed
    from racing.reproducibility import EPISODES, RUN_SEED_OFFSET

    with open(EPISODES, newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) >= 60
    for r in rows:
        assert int(r["episode_seed"]) == episode_seed(RUN_SEED_OFFSET + int(r["seed"]), int(r["episode"])), r


def test_heuristic_replays_its_committed_row_exactly():
    row = committed_row("heuristic", 0, 0)
    new = replay(HeuristicDriver(), row, seed=0)
    assert differences(new, row) == {}
    assert differences({**new, "steps": new["steps"] + 1}, row) == {"steps": (new["steps"] + 1, row["steps"])}


@pytest.mark.slow
def test_published_sac_model_replays_its_committed_row_exactly_on_its_machine():
    # Bit for bit where torch picks the recording machine's kernels; elsewhere a learned policy's race is
    # another draw from the same distribution (docs/results/racing-reproducibility.md): every car
    # finishes, within the range of race times of the committed races.
    import torch

    threads = torch.get_num_threads()
    try:
        agent = make_agent("sac", "oval", MODELS / "sac_s0", seed=0)  # as `drivebench eval --model` builds it
        row = committed_row("sac", 0, 0)
        new = replay(agent, row, seed=0)
    finally:
        torch.set_num_threads(threads)
    if on_committed_machine():
        assert differences(new, row) == {}
        return
    times = [committed_row("sac", 0, k)["race_time_s"] for k in range(20)]
    assert new["dnf"] == 0, new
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
