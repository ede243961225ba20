"""Train sac at a given total budget with checkpoints: ``python long.py SEED TOTAL OUT [EVERY=50000] [REWARDS_JSON]``.

``REWARDS_JSON`` (e.g. ``'{"border_collision": -1.5}'``) is merged into the config's ``env.rewards``.
"""

import json
import sys
from typing import Any

from racing import training as T

seed, total, out = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
every = int(sys.argv[4]) if len(sys.argv) > 4 else 50000
rewards = json.loads(sys.argv[5]) if len(sys.argv) > 5 else {}
_standard = T.load_config


def patched(agent: str, budget: str) -> dict[str, Any]:
    """The standard config with only the total budget, checkpoint spacing (and rewards) changed."""
    cfg = _standard(agent, budget)
    cfg["total_timesteps"] = total
    cfg["checkpoint_every"] = every
    cfg["env"]["rewards"] = {**cfg["env"].get("rewards", {}), **rewards}
    return cfg


T.load_config = patched
if __name__ == "__main__":
    print(T.train_agent("sac", "racing/Oval-v0", seed, "standard", out), flush=True)
