"""The generalisation table's driver: held-out tracks only, the heuristic on the same races, honest ratios,
a resumable run, and a clear error for a model that is not there."""

import json
import math

import pytest
import torch

from benchmarks.errors import ConfigError
from racing import generalisation as gen
from racing.trackgen import GENERALISATION_TRACK_SEEDS, HELDOUT_TRACK_SEEDS, TRAIN_TRACK_SEEDS

torch.set_num_threads(1)


def test_the_held_out_set_is_20_generated_tracks_of_held_out_seeds():
    assert len(GENERALISATION_TRACK_SEEDS) == 20
    assert set(GENERALISATION_TRACK_SEEDS) <= set(HELDOUT_TRACK_SEEDS)
    assert not set(GENERALISATION_TRACK_SEEDS) & set(TRAIN_TRACK_SEEDS)
    tracks = gen.tracks_of("heldout")
    assert [t.name for t in tracks] == [f"gen-{s}" for s in GENERALISATION_TRACK_SEEDS]
    assert gen.tracks_of("circuit") == ["circuit"] * 20
    with pytest.raises(ConfigError, match="'hill'.*heldout"):
        gen.tracks_of("hill")


def _row(seed, race, time, dnf=0.0, laps=5.0, border=0.0, car=0.0, agent="sac"):
    return {
        "trained_on": "x",
        "agent": agent,
        "seed": seed,
        "raced_on": "oval",
        "race": race,
        "race_time_s": time,
        "dnf": dnf,
        "laps": laps,
        "border_collisions": border,
        "car_collisions": car,
    }


def test_per_seed_columns_are_shares_per_lap_rates_and_ratios_to_the_same_race():
    heuristic = {(0, "oval", 0): _row(0, 0, 100.0), (0, "oval", 1): _row(0, 1, 200.0)}
    rows = [_row(0, 0, 110.0, border=1.0, car=0.5), _row(0, 1, float("nan"), dnf=5.0, laps=1.0, border=2.0)]
    s = gen.per_seed(rows, heuristic)
    assert s["all_finished"] == 0.5 and s["dnf"] == 2.5 and s["races_timed"] == 1
    assert math.isclose(s["time_ratio"], 1.1)
    assert math.isclose(s["border_per_lap"], 3.0 / 6.0) and math.isclose(s["car_per_lap"], 0.5 / 6.0)


def test_jobs_name_a_missing_model_and_the_command_that_makes_it(tmp_path, monkeypatch):
    monkeypatch.setattr(gen, "TRAINED_ON", {"procedural-v1": ("racing/Procedural-v1", str(tmp_path))})
    with pytest.raises(ConfigError, match=r"sac_s0.*--env racing/Procedural-v1 --budget general --seed 0"):
        gen.jobs(["procedural-v1"], ["sac"], [0])


def test_a_short_run_races_model_and_heuristic_alike_resumes_and_writes_the_table(tmp_path, monkeypatch):
    monkeypatch.setattr(gen, "tracks_of", lambda raced_on: ["oval", "oval"])
    monkeypatch.setattr(gen, "RACED_ON", ("oval",))
    monkeypatch.setattr(gen, "MAX_STEPS", 60)
    todo = gen.jobs(["oval-v0"], ["sac"], [0])
    assert [j[:4] for j in todo] == [("heuristic", "heuristic", 0, "oval"), ("oval-v0", "sac", 0, "oval")]
    gen.run(tmp_path, todo)
    races = json.loads((tmp_path / "parts" / "oval-v0_sac_s0_oval.json").read_text())
    heur = json.loads((tmp_path / "parts" / "heuristic_heuristic_s0_oval.json").read_text())
    assert [r["race_seed"] for r in races] == [r["race_seed"] for r in heur]  # the same races
    assert all(r["steps"] == 60 and r["dnf"] == 5 for r in races)  # 3 s: nobody finishes 5 laps
    summary = (tmp_path / "summary.md").read_text()
    assert "| oval-v0 | sac | oval | 1 × 2 | 0.00 |" in summary and "| heuristic | heuristic | oval |" in summary
    # A rerun races nothing: every part is there.
    stamp = (tmp_path / "parts" / "oval-v0_sac_s0_oval.json").stat().st_mtime_ns
    gen.run(tmp_path, todo)
    assert (tmp_path / "parts" / "oval-v0_sac_s0_oval.json").stat().st_mtime_ns == stamp
