"""The racing suite: five cars on a top-down pymunk track, the racing paper's Unity racer in 2-D.

Importing this package registers ``racing/Oval-v0`` and ``racing/Circuit-v0`` with
Gymnasium (idempotently). The multi-agent race is :func:`parallel_env` (PettingZoo),
the SB3 adapter with one slot per car is :func:`vec_env`. The ``heuristic`` agent
registers with :mod:`benchmarks.agents` when :mod:`racing.agents` is imported, which
the registry does on demand.

Layers: :mod:`racing.track` (data) <- :mod:`racing.physics` <- :mod:`racing.sensors`
<- :mod:`racing.env`; plus :mod:`racing.heuristic`, :mod:`racing.render` and
:mod:`racing.play`.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

ENV_IDS: dict[str, str] = {"racing/Oval-v0": "oval", "racing/Circuit-v0": "circuit"}

for _env_id, _track in ENV_IDS.items():
    if _env_id not in gym.registry:
        gym.register(id=_env_id, entry_point="racing.env:RacingGymEnv", kwargs={"track": _track})


def parallel_env(**kwargs: Any) -> Any:
    """The PettingZoo ParallelEnv of a race (see :class:`racing.env.RacingEnv`)."""
    from racing.env import RacingEnv

    return RacingEnv(**kwargs)


def vec_env(num_races: int = 4, **kwargs: Any) -> Any:
    """An SB3 VecEnv over ``num_races`` races, one slot per car (see :class:`racing.env.RacingVecEnv`)."""
    from racing.env import RacingVecEnv

    return RacingVecEnv(num_races=num_races, **kwargs)


__all__ = ["ENV_IDS", "parallel_env", "vec_env"]
