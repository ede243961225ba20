"""nearaccident.family.analysis: the family's statistics and verdicts, by hand and on the committed outputs."""

import math
from pathlib import Path

import pytest

from benchmarks.io import read_csv
from nearaccident.family import analysis
from nearaccident.family.analysis import Estimate

STANDARD = Path(__file__).resolve().parents[2] / "docs/results/standard"
ENV = "nearaccident/HaltingCar-v0"


def est(value, half=0.1, n=5):
    return Estimate(value, value - half, value + half, n)


def agent(score, collision=0.0, time_s=None, timid_share=None):
    m = {
        "score": est(score),
        "collision_rate": est(collision, 0.0),
        "mean_time_s": est(-score if time_s is None else time_s),
    }
    if timid_share is not None:
        m |= {"mode_share_timid": est(timid_share, 0.0), "mode_share_aggressive": est(1 - timid_share, 0.0)}
    return m


def scripted():
    return {
        "expert-timid": agent(-10.0, time_s=10.0),
        "expert-aggressive": agent(-10.05, collision=0.3, time_s=5.0),
        "expert-switch": agent(-9.0, collision=0.1, time_s=8.0),
        "switch-rule": agent(-8.0, time_s=8.0),
        "oracle": agent(-6.0, time_s=6.0),
    }


def test_score_at_is_the_leaderboards_statistic_and_gives_its_score_back():
    """At the scenario's own cost the recomputed score is the runner's score row, value and CI."""
    runs, board = (
        read_csv(STANDARD / "runs.csv"),
        analysis.read_board(read_csv(STANDARD / "leaderboard.csv"), read_csv(STANDARD / "runs.csv")),
    )
    lam = 11.0  # HaltingCar's collision_cost_s
    for name in ("expert-aggressive", "hrl"):
        got = analysis.score_at(runs, ENV, name, lam)
        want = board.metrics[(ENV, name)]["score"]
        assert got.n == want.n == 5
        assert got[:3] == pytest.approx(want[:3], abs=1e-9)
    # A higher cost lowers a colliding agent's score by the cost times its collision rate (per seed).
    low = analysis.per_seed_scores(runs, ENV, "expert-aggressive", lam)
    high = analysis.per_seed_scores(runs, ENV, "expert-aggressive", 2 * lam)
    rates = [
        float(r["collision_rate"])
        for r in sorted(
            (r for r in runs if r["env"] == ENV and r["agent"] == "expert-aggressive"), key=lambda r: int(r["seed"])
        )
    ]
    assert [a - b for a, b in zip(low, high, strict=True)] == pytest.approx([lam * c for c in rates])


def test_read_board_keeps_only_the_family():
    board = analysis.read_board(read_csv(STANDARD / "leaderboard.csv"), read_csv(STANDARD / "runs.csv"))
    assert all(env.startswith("nearaccident/") and env != "nearaccident/Intersection-v0" for env in board.envs())
    assert board.agents(ENV)[:5] == list(analysis.SCRIPTED)
    assert board.episodes[(ENV, "oracle")] == 5 * 200


def test_scripted_checks_by_hand():
    checks = analysis.scripted_checks(scripted())
    assert [c.met for c in checks] == [True] * 8
    bad = scripted() | {"expert-aggressive": agent(-7.0, collision=0.1, time_s=9.0)}
    met = {c.text.split(" ")[0] + " " + c.text.split(" ")[1]: c.met for c in analysis.scripted_checks(bad)}
    assert met["aggressive collisions"] is False and met["aggressive time"] is False
    assert met["neither mode"] is False  # -7.0 +- 0.1 and -10.0 +- 0.1 do not overlap
    assert analysis.scripted_checks({"oracle": agent(-1.0)})[0].met is None  # not measured, not a verdict


def test_learned_checks_by_hand():
    agents = scripted() | {"bc": agent(-7.15), "hrl": agent(-7.0, collision=0.03, time_s=7.0, timid_share=0.4)}
    checks = {c.text: c.met for c in analysis.learned_checks(ENV, agents)}
    assert checks["hrl score -7.00 above expert-switch's -9.00, CIs apart"] is True
    assert checks["hrl score -7.00 above bc's -7.15, CIs apart"] is False  # low -7.1 is not above high -7.05
    assert checks["hrl vs ppo: not measured (no ppo cell finished on this scenario)"] is None
    assert checks["hrl collision rate 0.030 <= 0.02"] is False  # H-ReIL's 0.02 on Halting Car
    assert checks["hrl switches (largest mode share 0.60 <= 0.95)"] is True
    assert any(t.startswith("price of not knowing: hrl score / oracle score = 1.17") for t in checks)


def test_collision_targets_come_from_hreil_where_it_has_the_scenario():
    assert analysis.collision_target("nearaccident/CrossTraffic-v0") == 0.07
    assert analysis.collision_target("nearaccident/Merge-v0") == analysis.COLLISION_FLOOR  # H-ReIL's ~0
    assert analysis.collision_target("nearaccident/HiddenIntent-v0") == 0.02
    assert analysis.collision_target("nearaccident/Intersection-v0") is None


def test_hreil_rows_pair_each_system_with_our_agent():
    rows = analysis.hreil_rows(ENV, scripted())
    assert [r.agent for r in rows] == ["expert-timid", "expert-aggressive", "expert-switch", "bc", "hrl"]
    assert rows[0].theirs == (0.0, 19.7) and rows[0].ours == (0.0, 10.0)
    assert rows[3].ours is None  # no bc cell
    assert analysis.time_ratio(rows, "ours") == 0.5
    assert analysis.time_ratio(rows, "theirs") == pytest.approx(11.9 / 19.7)
    assert math.isnan(analysis.time_ratio(analysis.hreil_rows(ENV, {}), "ours"))


def test_hrl_record_sorts_each_scenario_into_above_overlapping_or_below():
    board = analysis.Board()
    a, b = "nearaccident/HaltingCar-v0", "nearaccident/Merge-v0"
    for env, hrl_score in ((a, -7.0), (b, -8.5)):
        agents = scripted() | {"hrl": agent(hrl_score, collision=0.015, time_s=7.0, timid_share=0.3)}
        agents["hrl-1"] = agent(hrl_score - 1)
        board.metrics |= {(env, name): m for name, m in agents.items()}
    r = analysis.hrl_record(board)
    assert r.scenarios == [a, b]
    assert r.beats["expert-timid"] == [a, b]
    assert r.beats["switch-rule"] == [a] and r.below["switch-rule"] == [b]  # -7.0 and -8.5 (+- 0.1) vs -8.0
    assert r.beats["ppo"] == [] and r.below["ppo"] == []  # no ppo cell: neither
    assert r.collision_met == [a]  # 0.015 meets H-ReIL's 0.02 on Halting Car, not Merge's floor of 0.01
    assert r.faster_than_timid == [a, b] and r.largest_share == 0.7 and r.every_step_lower == [a, b]
