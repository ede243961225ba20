"""Choose a family scenario's collision cost λ (``collision_cost_s``), once, from a pilot run.

    nice -n 10 .venv/bin/python -m nearaccident.family.choose_lambda --episodes 500 --env nearaccident/Merge-v0

λ is the break-even cost at which the two single modes score alike:
``λ* = (time_timid - time_aggressive) / (collisions_aggressive - collisions_timid)``,
rounded to whole seconds. At it neither mode is the best single mode; at λ/2
aggressive wins and at 2λ timid does. The pilot uses its own run seed
(:data:`PILOT_SEED`), not the evaluation's, and only the scripted modes: λ is fixed
before any learned agent is trained on the scenario. Prints one line per scenario; the
scenario file's ``collision_cost_s`` is then set by hand, with the line as its comment.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass

PILOT_SEED = 99
"""The pilot's run seed: none of the evaluation's (10000 + training seed)."""


@dataclass(frozen=True)
class Pilot:
    """Both modes' mean time and collision rate on the pilot episodes, and the break-even λ."""

    env_id: str
    timid: tuple[float, float]
    """Timid's (mean time [s], collision rate)."""
    aggressive: tuple[float, float]
    """Aggressive's (mean time [s], collision rate)."""

    @property
    def break_even(self) -> float:
        """λ* [s] at which the two modes' mean scores ``-time - λ x collision`` are equal."""
        (tt, ct), (ta, ca) = self.timid, self.aggressive
        return (tt - ta) / max(ca - ct, 1e-9)

    @property
    def collision_cost_s(self) -> int:
        """λ*, rounded to whole seconds: the scenario file's ``collision_cost_s``."""
        return round(self.break_even)

    def line(self) -> str:
        """The line the tool prints."""
        (tt, ct), (ta, ca) = self.timid, self.aggressive
        return (
            f"{self.env_id}: timid {tt:.2f} s / {ct:.3f} collisions, aggressive {ta:.2f} s / {ca:.3f}; "
            f"break-even lambda {self.break_even:.2f} s -> collision_cost_s {self.collision_cost_s}"
        )


def pilot(env_id: str, episodes: int, seed: int = PILOT_SEED) -> Pilot:
    """Run both modes for ``episodes`` episodes of run seed ``seed`` on ``env_id``."""
    import numpy as np

    from benchmarks.evaluation import evaluate
    from nearaccident.family.experts import ModeExpert

    stats = {}
    for mode in ("timid", "aggressive"):
        records = evaluate(env_id, ModeExpert(mode, env_id), episodes, seed)
        stats[mode] = (
            float(np.mean([r["time_s"] for r in records])),
            float(np.mean([r["collision"] for r in records])),
        )
    return Pilot(env_id, stats["timid"], stats["aggressive"])


def main(argv: list[str] | None = None) -> None:
    """Print each scenario's pilot line."""
    import nearaccident.family as family

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=300, help="pilot episodes per mode")
    parser.add_argument("--env", nargs="*", default=list(family.FAMILY_ENV_IDS), help="scenarios (default: all)")
    parser.add_argument("--seed", type=int, default=PILOT_SEED, help="the pilot's run seed")
    args = parser.parse_args(argv)
    for env_id in args.env:
        print(pilot(env_id, args.episodes, args.seed).line(), flush=True)


if __name__ == "__main__":
    main()
