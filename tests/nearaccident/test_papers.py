"""The quoted paper figures: each is answered by an agent the standard suite runs, and each is well formed."""

import nearaccident.family as family
from benchmarks.runner import load_suite
from nearaccident.papers import HREIL_AGENTS, HREIL_FIG3, HREIL_SYSTEMS, REPORT_CLAIMS

ENV_ID = "nearaccident/Intersection-v0"


def test_every_claim_is_answered_by_an_agent_of_the_standard_suite():
    suite_agents = {c.agent for c in load_suite("standard").cells(envs=[ENV_ID])}
    assert len(REPORT_CLAIMS) == 4
    for claim in REPORT_CLAIMS:
        assert claim.agent in suite_agents, f"{claim.agent} is not in the standard suite, so its row cannot be computed"


def test_claims_state_three_outcomes_each():
    for claim in REPORT_CLAIMS:
        outcomes = claim.claim.split(",")[0].split(" / ")
        assert len(outcomes) == 3, claim
        assert all(o == "–" or 0 <= float(o) <= 100 for o in outcomes), claim
    assert [c.time for c in REPORT_CLAIMS] == ["6.42 s", None, None, None]


def test_hreil_fig3_names_family_scenarios_and_has_every_system():
    assert set(HREIL_FIG3) <= set(family.FAMILY_ENV_IDS) and len(HREIL_FIG3) == 5
    for scenario in HREIL_FIG3.values():
        assert len(scenario.collision_rate) == len(scenario.time_s) == len(HREIL_SYSTEMS)
        assert all(0 <= c <= 1 for c in scenario.collision_rate) and all(t > 0 for t in scenario.time_s)
        assert scenario.of("Timid") == (0.0, scenario.time_s[0])  # H-ReIL's timid never collides
    assert HREIL_FIG3["nearaccident/HaltingCar-v0"].of("H-ReIL") == (0.02, 15.3)


def test_every_hreil_system_is_an_agent_of_every_family_scenario_in_the_standard_suite():
    cells = load_suite("standard").cells(envs=list(HREIL_FIG3))
    for env in HREIL_FIG3:
        mine = {c.agent for c in cells if c.env_id == env}
        assert set(HREIL_AGENTS.values()) <= mine, (env, set(HREIL_AGENTS.values()) - mine)


def test_the_report_figures_section_places_every_figure_of_the_report():
    from pathlib import Path

    from benchmarks.runner import report
    from nearaccident.papers import REPORT_FIGURES

    root = Path(__file__).resolve().parents[2]
    text = report.compute(report.load_sections(), "nearaccident-report-figures", report.Sources(root))
    assert len({f.key for f in REPORT_FIGURES}) == len(REPORT_FIGURES)
    for f in REPORT_FIGURES:
        assert f"| {f.what} | {f.value} | " in text, f.key
