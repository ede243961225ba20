"""nearaccident.analysis: the seed scenario's comparisons and verdicts, on hand-made run rows."""

import math

import pytest

from nearaccident import analysis


def row(agent, seed, success=1.0, collision=0.0, time_s=4.0, episodes=100):
    return {
        "env": "nearaccident/Intersection-v0",
        "agent": agent,
        "seed": str(seed),
        "episodes": str(episodes),
        "status": "ok",
        "success_rate": str(success),
        "collision_rate": str(collision),
        "timeout_rate": str(round(1 - success - collision, 6)),
        "mean_time_s": str(time_s),
        "mean_return": "1.0",
    }


def test_counts_pool_each_runs_rates_times_its_episodes():
    got = analysis.counts([row("a", 0, 0.75, 0.25), row("a", 1, 0.5, 0.0, episodes=200)])
    assert got == analysis.Counts(episodes=300, successes=175, collisions=25, timeouts=100)


def test_time_ratios_pair_seeds_with_the_oracle_and_nan_without_one():
    rows = [
        row("oracle", 0, time_s=2.0),
        row("oracle", 1, time_s=4.0),
        row("a", 0, time_s=3.0),
        row("a", 1, time_s=5.0),
    ]
    assert analysis.time_ratios(rows, "a") == [1.5, 1.25]
    rows.append(row("a", 2, time_s=1.0))
    assert math.isnan(analysis.time_ratios(rows, "a")[2])


def test_same_runs_needs_every_seed_and_metric_equal():
    a = [row("a", 0), row("a", 1)]
    assert analysis.same_runs(a, [row("b", 0), row("b", 1)])
    assert not analysis.same_runs(a, [row("b", 0), row("b", 1, time_s=4.5)])
    assert not analysis.same_runs(a, [row("b", 0)])
    assert analysis.same_outcome_seeds(a, [row("b", 0, time_s=9.0), row("b", 1, 0.5, 0.5)]) == 1


def test_collision_upper_bound_is_clopper_pearson():
    assert analysis.collision_upper_bound(0, 500) == pytest.approx(1 - 0.05 ** (1 / 500))  # zero of n: 1 - alpha^(1/n)
    assert analysis.collision_upper_bound(5, 5) == 1.0


def test_hrl_target_needs_no_collision_and_every_seed_within_the_time_ratio():
    oracle = [row("oracle", 0, time_s=4.0), row("oracle", 1, time_s=4.0)]
    assert analysis.hrl_target([*oracle, row("hrl", 0, time_s=5.0), row("hrl", 1, time_s=4.4)]).met
    slow = analysis.hrl_target([*oracle, row("hrl", 0, time_s=5.2), row("hrl", 1, time_s=4.4)])
    assert not slow.met and slow.ratios == [1.3, 1.1]
    crash = analysis.hrl_target([*oracle, row("hrl", 0, 0.99, 0.01), row("hrl", 1)])
    assert not crash.met and crash.counts.collisions == 1
