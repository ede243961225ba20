"""IQM, stratified bootstrap CIs and probability of improvement against hand-computed values."""

import math

import numpy as np
import pytest

from benchmarks.metrics import run_metrics
from benchmarks.plugins import metrics_for
from benchmarks.runner.leaderboard import leaderboard
from benchmarks.stats import (
    iqm,
    probability_of_improvement,
    stratified_bootstrap_ci,
    t_interval,
)


def test_iqm_cuts_a_quarter_off_each_end():
    assert iqm([1, 2, 3, 4, 5, 6, 7, 8]) == pytest.approx(4.5)  # mean of 3, 4, 5, 6
    assert iqm([100, 1, 3, 2]) == pytest.approx(2.5)  # mean of 2, 3: the outlier is cut
    assert iqm([0.0, 1.0, 2.0]) == pytest.approx(1.0)  # < 4 values: nothing cut
    with pytest.raises(ValueError):
        iqm([])


def test_t_interval_by_hand_and_degenerate_cases():
    # 3 seeds 1, 2, 3: sd 1, t(0.975, 2) = 4.3027, half-width 4.3027 / sqrt(3).
    mean, half = t_interval([1.0, 2.0, float("nan"), 3.0, float("inf")])
    assert mean == 2.0 and abs(half - 4.302653 / 3**0.5) < 1e-5
    assert t_interval([5.0])[0] == 5.0 and math.isnan(t_interval([5.0])[1])
    assert all(math.isnan(v) for v in t_interval([]))


def test_bootstrap_ci_of_constant_data_is_a_point():
    assert stratified_bootstrap_ci([0.3] * 5) == (pytest.approx(0.3), pytest.approx(0.3))


def test_bootstrap_ci_matches_the_exact_resampling_distribution():
    # Runs [0, 0, 1]: a resample's IQM (= mean, 3 values) is k/3 with k ~ Binomial(3, 1/3):
    # P(k=0) = 8/27, P(k=3) = 1/27 = 3.7 % > 2.5 %. So the 95 % CI is exactly [0, 1].
    low, high = stratified_bootstrap_ci([0.0, 0.0, 1.0], reps=4000, seed=1)
    assert (low, high) == (0.0, 1.0)
    # Runs [0, 1]: resample means 0, 0.5, 1 with P = 1/4, 1/2, 1/4: again [0, 1].
    assert stratified_bootstrap_ci([0.0, 1.0], reps=4000) == (0.0, 1.0)


def test_bootstrap_is_deterministic_and_fast_path_equals_generic_path():
    x = np.array([0.1, 0.9, 0.4, 0.35, 0.8, 0.2, 0.55])
    assert stratified_bootstrap_ci(x, seed=3) == stratified_bootstrap_ci(x, seed=3)
    assert stratified_bootstrap_ci(x, seed=3) == stratified_bootstrap_ci(x, lambda r: iqm(r), seed=3)
    low, high = stratified_bootstrap_ci(x)
    assert low < iqm(x) < high


def test_bootstrap_resamples_within_each_task():
    # Task 1 is 10 in every run: a stratified resample never mixes task 0's runs into it.
    scores = np.array([[0.0, 10.0], [1.0, 10.0], [2.0, 10.0]])
    assert stratified_bootstrap_ci(scores, lambda r: float(r[:, 1].mean())) == (10.0, 10.0)
    low, high = stratified_bootstrap_ci(scores, lambda r: float(r[:, 0].mean()))
    assert low < high


def test_probability_of_improvement_by_hand():
    # pairs (x, y): (1,1) tie = 0.5; (1,0), (2,1), (2,0) wins = 1 each -> 3.5 / 4
    assert probability_of_improvement([1, 2], [1, 0]) == pytest.approx(0.875)
    assert probability_of_improvement([1, 0], [1, 2]) == pytest.approx(0.125)
    assert probability_of_improvement([3, 3], [3, 3]) == 0.5
    # two tasks: 1.0 on the first, 0.0 on the second -> mean 0.5
    assert probability_of_improvement([[2, 0], [2, 0]], [[1, 1], [1, 1]]) == 0.5


def test_run_metrics_near_accident_and_leaderboard_rows():
    records = [
        {"outcome": "success", "return": 10.0, "time_s": 4.0, "mode_share_timid": 0.25},
        {"outcome": "collision", "return": -20.0, "time_s": 2.0, "mode_share_timid": 0.75},
        {"outcome": "success", "return": 12.0, "time_s": 6.0, "mode_share_timid": float("nan")},
        {"outcome": "timeout", "return": 0.0, "time_s": 20.0, "mode_share_timid": 0.5},
    ]
    m = run_metrics(records, metrics_for("nearaccident/Intersection-v0"))
    assert list(m) == [
        "success_rate",
        "collision_rate",
        "timeout_rate",
        "mean_time_s",
        "mean_return",
        "score",
        "mode_share_timid",
    ]
    assert math.isnan(m["score"])  # the seed scenario reports no score; the family's episodes do
    assert m["success_rate"] == 0.5 and m["collision_rate"] == 0.25 and m["timeout_rate"] == 0.25
    assert m["mean_time_s"] == 8.0 and m["mean_return"] == 0.5
    assert m["mode_share_timid"] == pytest.approx(0.5)  # NaN skipped
    runs = [{"env": "e/E-v0", "agent": "a", "status": "ok", "score": v} for v in (1.0, 2.0, 3.0, 100.0)] + [
        {"env": "e/E-v0", "agent": "a", "status": "failed", "score": ""}
    ]
    (row,) = leaderboard(runs)
    assert (row["metric"], row["value"], row["n_runs"]) == ("score", 2.5, 4)
    assert row["ci_low"] <= 2.5 <= row["ci_high"]


def test_racing_metrics_count_dnf_as_a_rate():
    records = [
        {
            "outcome": "finished",
            "return": 1.0,
            "border_collisions": 2,
            "car_collisions": 0,
            "race_time_s": 80.0,
            "lap_time_s": 16.0,
            "dnf": False,
        },
        {
            "outcome": "dnf",
            "return": 0.0,
            "border_collisions": 4,
            "car_collisions": 1,
            "race_time_s": float("nan"),
            "lap_time_s": float("nan"),
            "dnf": True,
        },
    ]
    m = run_metrics(records, metrics_for("racing/Oval-v0"))
    expected = {
        "border_collisions": 3.0,
        "car_collisions": 0.5,
        "race_time_s": 80.0,
        "lap_time_s": 16.0,
        "dnf_rate": 0.5,
        "mean_return": 0.5,
    }
    assert {k: m[k] for k in expected} == expected
    # the race's own figures (cars finished, contacts per lap, ...) are NaN where the rows lack them
    assert all(math.isnan(v) for k, v in m.items() if k not in expected)


def test_training_curve_reader_accepts_mean_return_or_per_episode_return(tmp_path):
    from benchmarks.io import write_csv
    from benchmarks.runner.plots import curve_band, read_curve

    write_csv(tmp_path / "a.csv", [{"timesteps": t, "mean_return": r} for t, r in [(20, 2.0), (10, 1.0)]])
    x, y = read_curve(tmp_path / "a.csv")
    assert list(x) == [10.0, 20.0] and list(y) == [1.0, 2.0]
    write_csv(tmp_path / "b.csv", [{"timesteps": t, "return": r} for t, r in [(1, 0.0), (2, 2.0), (3, 4.0)]])
    x, y = read_curve(tmp_path / "b.csv", window=2)
    assert list(y) == [0.0, 1.0, 3.0]  # running mean over the last 2 rows
    assert read_curve(tmp_path / "missing.csv") is None
    grid, mean, low, high = curve_band(
        [(np.array([0.0, 10.0]), np.array([0.0, 10.0])), (np.array([0.0, 10.0]), np.array([2.0, 12.0]))], points=3
    )
    assert list(grid) == [0.0, 5.0, 10.0] and list(mean) == [1.0, 6.0, 11.0]
    assert all(low <= mean) and all(mean <= high)
