"""racing.analysis: the comparisons and ratios the racing pages place, on hand-made runner rows."""

import math

import pytest

from racing import analysis, generalisation
from racing.papers import PAPER_SAC_PPO_RATIO


def _episode(env, agent, seed, episode_seed, race_time, **extra):
    return {"env": env, "agent": agent, "seed": str(seed), "episode_seed": str(episode_seed), "race_time_s": str(race_time), **extra}  # fmt: skip


def test_same_race_ratios_divide_by_the_reference_on_the_same_episode_seed_only():
    env = "racing/Procedural-v1"
    rows = [
        _episode(env, "heuristic", 0, 11, 100.0),
        _episode(env, "heuristic", 0, 12, 200.0),
        _episode(env, "heuristic", 1, 11, 50.0),  # another seed's race with the same episode seed is not the same race
        _episode(env, "sac", 0, 12, 220.0),
        _episode(env, "sac", 0, 11, 90.0),
        _episode(env, "sac", 0, 13, 90.0),  # the heuristic never raced it
        _episode(env, "sac", 1, 11, float("nan")),  # no finisher
    ]
    ratios = analysis.same_race_ratios(rows, env, "sac")
    assert ratios[0] == pytest.approx((0.9 + 1.1) / 2)
    assert math.isnan(ratios[1])


def test_seed_ratios_pair_the_same_training_seed():
    runs = [
        {"env": "e", "agent": "sac", "seed": "0", "race_time_s": "100"},
        {"env": "e", "agent": "sac", "seed": "1", "race_time_s": ""},
        {"env": "e", "agent": "ppo", "seed": "1", "race_time_s": "90"},
        {"env": "e", "agent": "ppo", "seed": "0", "race_time_s": "125"},
    ]
    assert analysis.seed_ratios(runs, "e", "sac", "ppo", "race_time_s") == {0: 0.8}
    assert PAPER_SAC_PPO_RATIO == pytest.approx(65.2 / 72.0)


def test_curve_phases_split_at_a_third_and_four_fifths_of_the_steps():
    curve = [{"timesteps": str(t), "mean_return": str(t / 10), "mean_laps": str(t / 100)} for t in range(10, 101, 10)]
    curve.append({"timesteps": "105", "mean_return": "", "mean_laps": "9"})  # no return: not a row of the curve
    p = analysis.curve_phases(curve)
    assert p["timesteps"] == 100
    assert p["early_return"] == pytest.approx((1 + 2 + 3) / 3)  # steps 10-30 <= 100 / 3
    assert p["late_return"] == pytest.approx((8 + 9 + 10) / 3)  # steps >= 80
    assert analysis.curve_phases([{"timesteps": "5", "mean_return": ""}]) is None
    assert analysis.first_lap(curve) == 10 and math.isinf(analysis.first_lap([{"timesteps": "5", "mean_laps": "0"}]))


def _run(env, agent, seed, **metrics):
    return {"env": env, "agent": agent, "seed": str(seed), **{k: str(v) for k, v in metrics.items()}}


def test_the_generalisation_table_reads_each_cells_env_and_the_targets_judge_it():
    cells = generalisation.CELLS
    runs, episodes = [], []
    for (_trained, raced), env in cells.items():
        if env is None:
            continue
        for s in (0, 1):
            for agent, t in (("heuristic", 100.0), ("sac", 95.0 if raced != "circuit" else 120.0)):
                runs.append(
                    _run(env, agent, s, dnf_rate=0.02, all_finished_rate=0.9, border_per_lap=0.1, car_per_lap=0.3)
                )
                episodes.append(_episode(env, agent, s, 7, t))
    table = analysis.generalisation_table(runs, episodes, cells, ("sac", "ppo"))
    assert ("oval-v0", "sac", "heldout") not in table and ("procedural-v1", "ppo", "oval") not in table
    assert ("heuristic", "heuristic", "circuit") in table  # once, from the env of the procedural models
    assert sum(k[0] == "heuristic" for k in table) == 4  # held-out, 100 held-out full-shape, oval, circuit
    held = table[("procedural-v1", "sac", "heldout")]
    assert held["cars_finished"] == {0: pytest.approx(0.98), 1: pytest.approx(0.98)}
    assert held["time_ratio"] == {0: pytest.approx(0.95), 1: pytest.approx(0.95)}
    targets = analysis.general_targets(table, [50.0, 70.0], lambda v, d: f"{sum(v) / len(v):.{d}f}")
    met = {t: ok for t, _, ok in targets}
    assert (
        met["at least 95 % of cars finish (held-out generated)"]
        and met["at most 0.2 border contacts per lap (circuit)"]
    )
    assert not met["faster than the heuristic on the circuit (time ratio < 1)"]  # 1.2x
    assert met["on the oval, within 1.10x the oval-trained sac's race time"]  # the same ratio
    assert not met["training and selection within 60 min on the 2-core machine"]  # one seed took 70 min
