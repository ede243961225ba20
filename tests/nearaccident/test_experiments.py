"""The seed report's claims: each is answered by an agent the standard suite runs."""

from benchmarks.runner import load_suite
from nearaccident.experiments import REPORT_CLAIMS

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
