"""The results table's arithmetic: time ratio on the same episodes, pooled counts, CIs."""

import math

import pytest

from nearaccident.experiments import markdown, per_seed_rows, summary_rows


def rec(agent, seed, episode, outcome, time_s):
    return {"agent": agent, "seed": seed, "episode": episode, "outcome": outcome, "steps": int(time_s * 10),
            "time_s": time_s, "return": 1.0}


def test_time_ratio_uses_the_oracle_on_the_agents_successful_episodes():
    records = [rec("oracle", 0, 0, "success", 2.0), rec("oracle", 0, 1, "success", 4.0),
               rec("a", 0, 0, "success", 3.0), rec("a", 0, 1, "collision", 1.0)]
    rows = {r["agent"]: r for r in per_seed_rows(records)}
    assert rows["a"]["time_ratio"] == pytest.approx(3.0 / 2.0)  # episode 1 (a collision) is left out
    assert rows["a"]["collisions"] == 1 and rows["a"]["success_rate"] == 0.5
    assert rows["oracle"]["time_ratio"] == pytest.approx(1.0)


def test_summary_pools_counts_and_gives_a_t_interval():
    records = []
    for seed, outcomes in enumerate([["success"] * 4, ["success"] * 3 + ["collision"]]):
        for i, o in enumerate(outcomes):
            records += [rec("oracle", seed, i, "success", 2.0), rec("a", seed, i, o, 2.5)]
    summary = {r["agent"]: r for r in summary_rows(per_seed_rows(records), ["oracle", "a"])}
    a = summary["a"]
    assert a["episodes"] == 8 and a["collisions"] == 1 and a["successs"] == 7
    assert a["success_rate"] == pytest.approx(0.875)
    # t(0.975, 1) = 12.706; sd of (1.0, 0.75) = 0.17678; half-width = 12.706 * 0.17678 / sqrt(2)
    assert a["success_rate_ci95"] == pytest.approx(12.7062 * 0.176777 / math.sqrt(2), rel=1e-3)
    assert a["max_seed_collision_rate"] == 0.25 and a["min_seed_success_rate"] == 0.75
    assert 1 / 8 < a["collision_rate_upper95"] < 1
    assert summary["oracle"]["collision_rate_upper95"] == pytest.approx(1 - 0.05 ** (1 / 8))
    assert "| a | 87.5 ±" in markdown(list(summary.values()))
