"""The TTC expert follows its margins in hand-made situations, and never collides."""

import numpy as np
import pytest

from benchmarks.evaluation import evaluate
from nearaccident.experts import (
    MODE_PARAMS,
    MODES,
    ExpertSwitch,
    TTCExpert,
    ado_window,
    ego_window,
    expert_throttle,
    travel_time,
)

ENV = "nearaccident/Intersection-v0"


def obs(ego_pos, ego_speed, ado_pos, ado_speed):
    return np.array([ego_pos / 100, ego_speed / 20, ado_pos / 100, ado_speed / 20], dtype=np.float32)


def test_travel_time_matches_hand_computation():
    # 10 m/s accelerating at 5 m/s^2 to 20 m/s covers 30 m in 2 s, then 24 m more in 1.2 s.
    assert travel_time(30.0, 10.0, 20.0, 5.0) == pytest.approx(2.0)
    assert travel_time(54.0, 10.0, 20.0, 5.0) == pytest.approx(3.2)
    assert travel_time(10.0, 10.0, 10.0, 5.0) == pytest.approx(1.0)
    assert travel_time(-1.0, 10.0, 20.0, 5.0) == 0.0
    assert travel_time(20.0, 10.0, 0.0, 5.0) == float("inf")  # braking to 0 stops after 10 m


@pytest.mark.parametrize("mode", MODES)
def test_brakes_when_the_ttcs_overlap(mode):
    # Ego 30 m before the centre at 10 m/s, ado 10 m before it at 8 m/s: both reach the
    # zone within ~2 s of each other; going first or after is impossible with any margin.
    o = obs(20.0, 10.0, 60.0, 8.0)
    assert expert_throttle(o, mode) == MODE_PARAMS[mode].brake == -1.0


@pytest.mark.parametrize("mode", MODES)
def test_goes_when_the_ado_has_passed(mode):
    # The ado is 10 m past the centre (the seed's |ado - 50| would call it approaching).
    o = obs(30.0, 0.0, 40.0, 6.0)
    assert expert_throttle(o, mode) == 1.0


def test_margins_order_the_modes():
    # The ado enters the zone in 6 s. Aggressive (0.5 s) and normal (2 s) can clear the
    # zone first with their margins; timid (4 s) cannot, and yields.
    o = obs(0.0, 10.0, 78.0, 4.0)
    ado_in, _ = ado_window(78.0, 4.0, 50.0, 4.0)
    assert ado_in == pytest.approx(6.0)
    for mode, goes in (("aggressive", True), ("normal", True), ("timid", False)):
        p = MODE_PARAMS[mode]
        _, t_out = ego_window(0.0, 10.0, p.cruise_speed, 5.0, 50.0, 4.0)
        assert (t_out + p.margin <= ado_in) is goes
        assert (expert_throttle(o, mode) > 0) is goes


def test_goes_after_the_ado_once_the_margin_is_kept():
    # Stopped 16 m before the zone; the ado has 1 m of zone left at 5 m/s (0.2 s), and
    # the ego needs sqrt(2 * 16 / 5) = 2.53 s to reach the zone: margins <= 2.33 s are kept,
    # timid's 4 s is not.
    o = obs(30.0, 0.0, 47.0, 5.0)
    assert expert_throttle(o, "aggressive") == 1.0
    assert expert_throttle(o, "normal") == 1.0
    assert expert_throttle(o, "timid") == -1.0


def test_distance_rule_is_the_seed_code():
    near = obs(10.0, 5.0, 71.0, 6.0)  # |ado - 50| = 21 m
    assert expert_throttle(near, "timid", rule="distance") == pytest.approx(-0.8)
    assert expert_throttle(near, "normal", rule="distance") == pytest.approx(0.5)  # 21 m is not < 20 m
    assert expert_throttle(obs(10.0, 16.0, 95.0, 6.0), "aggressive", rule="distance") == 0.0  # at speed cap


@pytest.mark.parametrize("mode", MODES)
def test_ttc_experts_never_collide(mode):
    records = evaluate(ENV, TTCExpert(mode), 60, seed=3)
    outcomes = {r["outcome"] for r in records}
    assert outcomes == {"success"}, outcomes


def test_expert_switch_changes_modes_and_reports_shares():
    agent = ExpertSwitch(seed=1)
    records = evaluate(ENV, agent, 5, seed=0)
    for r in records:
        shares = [r[f"mode_share_{m}"] for m in MODES]
        assert sum(shares) == pytest.approx(1.0)
        assert max(shares) < 0.9  # one mode per step, drawn uniformly


def test_each_switching_name_has_one_interval_on_the_seed_scenario():
    """``expert-switch`` and ``hrl`` pick a mode every 0.5 s (5 steps), ``expert-switch-1`` and ``hrl-1`` every step."""
    from benchmarks import agents
    from nearaccident import training

    assert agents.make("expert-switch", ENV, seed=0).interval == 5
    assert agents.make("expert-switch-1", ENV, seed=0).interval == 1
    assert training.recipe("hrl", "smoke").interval == 5
    assert training.recipe("hrl-1", "smoke").interval == 1
    assert training.recipe("hrl-scratch", "smoke").interval == 1
    assert "hrl-5" not in agents.available(ENV)
    assert {"hrl", "hrl-1", "expert-switch", "expert-switch-1"} <= set(agents.available(ENV))
