"""The seed report's claims that the near-accident results page compares against.

This module used to be a second results pipeline (train, evaluate 5 x 100 episodes,
t-interval tables). It is not one any more: every published near-accident number comes
from the standard run (``drivebench run --suite standard``, committed in
``docs/results/standard/``) and is placed in the pages by ``drivebench report``, whose
section ``nearaccident-vs-report`` (``docs/report/nearaccident.py``) reads
:data:`REPORT_CLAIMS` to put the report's figures beside ours.

What is left is data the runner cannot measure: what the report says its system and
ablations achieved, with the agent of ours that answers each claim. The sources are in
``docs/provenance.md`` ("Near-accident report's code").
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Claim:
    """One system the report (or a re-run of its code) gives figures for, and our agent that answers it."""

    system: str
    """The system as the report names it."""
    claim: str
    """Its success / collision / timeout %, as stated (``–``: not stated)."""
    agent: str
    """Our registered agent that implements the same system."""
    source: str
    """Where the figures come from (a section of docs/provenance.md)."""


REPORT_CLAIMS: tuple[Claim, ...] = (
    Claim("full system", "94 / 0 / 6, 6.42 s", "hrl", "the report, section 4.2 (100 evaluation episodes)"),
    Claim("without hierarchical structure", "68 / 22 / –", "ppo", "the report, section 4.4"),
    Claim("without expert pre-training", "45 / – / –", "hrl-scratch", "the report, section 4.4"),
    Claim(
        "one expert mode alone (the report's 1-D code, normal mode)",
        "94.8 / 5.2 / 0",
        "expert-normal",
        "a re-run of the report's code, 2,000 episodes (docs/provenance.md)",
    ),
)
"""The report's figures, in the order the results page shows them."""
