"""Every figure the racing pages quote from the racing paper, defined once.

The racing paper (``docs/provenance.md``) evaluates 5 cars driven by one model, 20 races of
5 laps, on its own track. Nothing here is measured by drivebench; the report sections put
these beside the runner's outputs.
"""

from __future__ import annotations

PAPER_TABLE_I: dict[str, dict[str, float]] = {
    # The paper's Table I: average border collisions, car collisions and race time [s] per race.
    "ppo": {"border_collisions": 1, "car_collisions": 50, "race_time_s": 72.0},
    "sac": {"border_collisions": 0, "car_collisions": 5, "race_time_s": 65.2},
    "sac-gail-0.1": {"border_collisions": 0, "car_collisions": 22, "race_time_s": 67.5},
    "sac-gail-0.5": {"border_collisions": 0, "car_collisions": 5, "race_time_s": 65.3},
    "ppo-gail-0.1": {"border_collisions": 1, "car_collisions": 48, "race_time_s": 69.9},
    "ppo-gail-0.5": {"border_collisions": 1, "car_collisions": 20, "race_time_s": 71.4},
    "ppo-gail-bc-0.1": {"border_collisions": 0, "car_collisions": 28, "race_time_s": 78.3},
}
"""Table I of the racing paper, per agent of ours that reimplements its system."""

PAPER_SAC_PPO_RATIO = PAPER_TABLE_I["sac"]["race_time_s"] / PAPER_TABLE_I["ppo"]["race_time_s"]
"""The paper's SAC / PPO race-time ratio (65.2 / 72.0)."""
