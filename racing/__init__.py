"""The racing suite: five cars on a top-down pymunk track, the racing paper's Unity racer in 2-D.

Importing this package registers one Gymnasium env ID per track file in
``racing/tracks/`` (``racing/Oval-v0``, ``racing/Circuit-v0``; idempotently, see
:mod:`racing.catalogue`). The multi-agent race is :func:`parallel_env` (PettingZoo),
the SB3 adapter with one slot per car is :func:`vec_env`. The ``heuristic`` agent
registers with :mod:`benchmarks.agents` when :mod:`racing.agents` is imported, which
the registry does on demand.

Layers: :mod:`racing.track` (data) <- :mod:`racing.physics` <- :mod:`racing.sensors`
<- the race (:mod:`racing.config`, :mod:`racing.race`, :mod:`racing.rewards`,
:mod:`racing.observation`, :mod:`racing.metrics`) <- the adapters
(:mod:`racing.env`, :mod:`racing.gym_env`, :mod:`racing.sb3_vec_env`); plus
:mod:`racing.heuristic`, :mod:`racing.render` and :mod:`racing.play`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym

from racing.catalogue import ENV_IDS, TRACKS, TRACKS_DIR, env_id, track_names

GYM_ENTRY_POINT = "racing.gym_env:RacingGymEnv"


def register_tracks(directory: str | Path = TRACKS_DIR) -> dict[str, str]:
    """Register ``racing/<Name>-v0`` for every track file in ``directory`` (idempotent).

    The shipped tracks are registered by name; tracks of another directory by path.

    Returns:
        Env ID -> track name of the tracks found.
    """
    directory = Path(directory)
    shipped = directory.resolve() == TRACKS_DIR
    found = {}
    for name in track_names(directory):
        found[env_id(name)] = name
        if env_id(name) not in gym.registry:
            track = name if shipped else str(directory / f"{name}.json")
            gym.register(id=env_id(name), entry_point=GYM_ENTRY_POINT, kwargs={"track": track})
    return found


register_tracks()


def parallel_env(**kwargs: Any) -> Any:
    """The PettingZoo ParallelEnv of a race (see :class:`racing.env.RacingEnv`)."""
    from racing.env import RacingEnv

    return RacingEnv(**kwargs)


def vec_env(num_races: int = 4, **kwargs: Any) -> Any:
    """An SB3 VecEnv over ``num_races`` races, one slot per car (see :class:`racing.sb3_vec_env.RacingVecEnv`)."""
    from racing.sb3_vec_env import RacingVecEnv

    return RacingVecEnv(num_races=num_races, **kwargs)


__all__ = ["ENV_IDS", "TRACKS", "env_id", "parallel_env", "register_tracks", "vec_env"]
