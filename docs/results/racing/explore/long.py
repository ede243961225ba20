"""Train sac at a given total budget with checkpoints: ``python long.py SEED TOTAL OUT [EVERY=50000]``."""

import sys
from typing import Any

from racing import training as T

seed, total, out = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
every = int(sys.argv[4]) if len(sys.argv) > 4 else 50000
_standard = T.load_config


def patched(agent: str, budget: str) -> dict[str, Any]:
    """The standard config with only the total budget (and checkpoint spacing) changed."""
    cfg = _standard(agent, budget)
    cfg["total_timesteps"] = total
    cfg["checkpoint_every"] = every
    return cfg


T.load_config = patched
if __name__ == "__main__":
    print(T.train_agent("sac", "racing/Oval-v0", seed, "standard", out), flush=True)
