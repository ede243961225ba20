"""Every figure the near-accident pages quote from a paper, defined once.

Two sources, both described in ``docs/provenance.md``:

- the seed report (the near-accident report whose system ``hrl`` reimplements):
  :data:`REPORT_CLAIMS`, its success / collision / timeout rates, each with the agent of
  ours that answers it, and :data:`REPORT_FIGURES`, its other figures about its system;
- H-ReIL (Cao et al., RSS 2020, Fig. 3, CARLA, read off a figure, so approximate):
  :data:`HREIL_FIG3`, the collision rate and completion time of its five systems on its
  five scenarios, each scenario with the family env ID that rebuilds it, and
  :data:`HREIL_AGENTS`, our agent for each of its systems.

Nothing here is measured by drivebench; the report sections put these beside the
runner's outputs.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Claim:
    """One system the seed report (or a re-run of its code) gives figures for, and our agent that answers it."""

    system: str
    """The system as the report names it."""
    claim: str
    """Its success / collision / timeout %, as stated (``–``: not stated), then its mean time where stated."""
    agent: str
    """Our registered agent that implements the same system."""
    source: str
    """Where the figures come from (a section of docs/provenance.md)."""

    @property
    def time(self) -> str | None:
        """The claimed mean time as stated (e.g. ``"6.42 s"``), or ``None`` if the claim has none."""
        parts = self.claim.split(", ")
        return parts[1] if len(parts) > 1 else None


REPORT_CLAIMS: tuple[Claim, ...] = (
    Claim("full system", "94 / 0 / 6, 6.42 s", "hrl-1", "the report, section 4.2 (100 evaluation episodes)"),
    Claim("without hierarchical structure", "68 / 22 / –", "ppo", "the report, section 4.4"),
    Claim("without expert pre-training", "45 / – / –", "hrl-scratch", "the report, section 4.4"),
    Claim(
        "one expert mode alone (the report's 1-D code, normal mode)",
        "94.8 / 5.2 / 0",
        "expert-normal",
        "a re-run of the report's code, 2,000 episodes (docs/provenance.md)",
    ),
)
"""The seed report's figures, in the order the results page shows them."""


@dataclass(frozen=True)
class Figure:
    """One more figure the seed report states about its system, beside which the results page puts ours."""

    key: str
    """A name for the figure, used by the report section that computes ours."""
    what: str
    """What the figure is."""
    value: str
    """The figure as the report states it."""
    source: str
    """Where the report states it."""


REPORT_FIGURES: tuple[Figure, ...] = (
    Figure("samples", "expert-data samples (CoIL's training set)", "33,450", "the report, sections 4.2-4.4"),
    Figure("coil_mse", "CoIL's validation MSE (on the report's own labels)", "0.0063", "the report"),
    Figure(
        "timid_share", "share of steps in which the high level chose timid", "87.9 %", "the report, sections 4.2-4.4"
    ),
    Figure("pipeline_time", "time of one whole pipeline (data, CoIL, PPO, evaluation)", "about 15 min", "the report"),
)
"""The seed report's other figures about its system (docs/provenance.md, "Near-accident report's code")."""


HREIL_SYSTEMS: tuple[str, ...] = ("Timid", "Aggressive", "Random", "IL", "H-ReIL")
"""H-ReIL's five systems, in the order of its Fig. 3 and of each :class:`HReILScenario`'s tuples."""

HREIL_AGENTS: dict[str, str] = {
    "Timid": "expert-timid",
    "Aggressive": "expert-aggressive",
    "Random": "expert-switch",  # a uniformly random mode every 0.5 s
    "IL": "bc",  # CoIL-style imitation of the mixture of modes
    "H-ReIL": "hrl",
}
"""Our agent for each of H-ReIL's systems."""


@dataclass(frozen=True)
class HReILScenario:
    """One scenario of H-ReIL's Fig. 3: each system's collision rate and completion time."""

    name: str
    """The scenario as H-ReIL names it."""
    collision_rate: tuple[float, ...]
    """Per system of :data:`HREIL_SYSTEMS`, the fraction of episodes with a collision."""
    time_s: tuple[float, ...]
    """Per system of :data:`HREIL_SYSTEMS`, the completion time [s] (CARLA seconds)."""

    def of(self, system: str) -> tuple[float, float]:
        """``(collision_rate, time_s)`` of one system."""
        i = HREIL_SYSTEMS.index(system)
        return self.collision_rate[i], self.time_s[i]


HREIL_FIG3: dict[str, HReILScenario] = {
    "nearaccident/CrossTraffic-v0": HReILScenario(
        "Cross Traffic", (0.0, 0.57, 0.26, 0.17, 0.07), (27.5, 14.8, 27.5, 24.5, 18.4)
    ),
    "nearaccident/HaltingCar-v0": HReILScenario(
        "Halting Car", (0.0, 0.41, 0.04, 0.09, 0.02), (19.7, 11.9, 15.0, 14.4, 15.3)
    ),
    "nearaccident/WrongDirection-v0": HReILScenario(
        "Wrong Direction", (0.0, 0.45, 0.10, 0.08, 0.05), (22.8, 13.6, 18.6, 19.4, 18.5)
    ),
    "nearaccident/UnprotectedTurn-v0": HReILScenario(
        "Unprotected Turn", (0.0, 0.82, 0.71, 0.66, 0.30), (14.2, 7.2, 8.6, 13.2, 10.8)
    ),
    "nearaccident/Merge-v0": HReILScenario("Merge", (0.0, 0.54, 0.06, 0.13, 0.0), (10.8, 9.5, 10.1, 11.8, 9.1)),
}
"""H-ReIL's Fig. 3 by the family env ID that rebuilds each scenario (Merge's H-ReIL collision rate reads ~0)."""
