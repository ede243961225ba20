"""The racing suite: five cars on a top-down pymunk track, the racing paper's Unity racer in 2-D.

Importing this package registers Gymnasium env IDs for every track file in
``racing/tracks/``, one per observation version (``racing/Oval-v0``,
``racing/Circuit-v0``, ``racing/Oval-v1``, ``racing/Circuit-v1``; idempotently, see
:mod:`racing.catalogue`), and ``racing/Procedural-v1``, a new generated track at
every reset (``racing/Procedural-v2``: the generator's full shape set, with hairpins
and chicanes). :func:`generate_track` draws a procedural track (:mod:`racing.trackgen`). The multi-agent race is :func:`parallel_env` (PettingZoo),
the SB3 adapter with one slot per car is :func:`vec_env`. The ``heuristic`` agent
registers with :mod:`benchmarks.agents` when :mod:`racing.agents` is imported, which
the registry does on demand.

Layers: :mod:`racing.track` (data) <- :mod:`racing.physics` <- :mod:`racing.sensors`
<- the race (:mod:`racing.config`, :mod:`racing.race`, :mod:`racing.rewards`,
:mod:`racing.observation`, :mod:`racing.metrics`) <- the adapters
(:mod:`racing.env`, :mod:`racing.gym_env`, :mod:`racing.sb3_vec_env`); the SB3 VecEnv
runs its races in one space by default (physics :mod:`racing.shared_world`, races
:mod:`racing.shared_space`); plus
:mod:`racing.heuristic`, :mod:`racing.render` and :mod:`racing.play`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym

from racing.catalogue import (
    ENV_IDS,
    OBSERVATIONS,
    PROCEDURAL_ENV_ID,
    PROCEDURAL_SHAPES,
    PROCEDURAL_V2_ENV_ID,
    TRACKS,
    TRACKS_DIR,
    V1_ENV_IDS,
    env_id,
    track_names,
)

GYM_ENTRY_POINT = "racing.gym_env:RacingGymEnv"
PROCEDURAL_ENTRY_POINT = "racing.trackgen_env:ProceduralGymEnv"


def register_tracks(directory: str | Path = TRACKS_DIR) -> dict[str, str]:
    """Register ``racing/<Name>-v0`` and ``racing/<Name>-v1`` for every track file in ``directory`` (idempotent).

    The shipped tracks are registered by name; tracks of another directory by path.
    The ``-v1`` ID passes ``observation="v1"``.

    Returns:
        Env ID -> track name of the tracks found (observation v0).
    """
    directory = Path(directory)
    shipped = directory.resolve() == TRACKS_DIR
    found = {}
    for name in track_names(directory):
        found[env_id(name)] = name
        track = name if shipped else str(directory / f"{name}.json")
        for version in OBSERVATIONS:
            kwargs = {"track": track} if version == "v0" else {"track": track, "observation": version}
            if env_id(name, version) not in gym.registry:
                gym.register(id=env_id(name, version), entry_point=GYM_ENTRY_POINT, kwargs=kwargs)
    return found


register_tracks()
for _id, _shapes in PROCEDURAL_SHAPES.items():
    if _id not in gym.registry:
        _kwargs = {} if _shapes == "basic" else {"shapes": _shapes, "observation": "v1"}  # v1's as it always was
        gym.register(id=_id, entry_point=PROCEDURAL_ENTRY_POINT, kwargs=_kwargs)


def generate_track(seed: int, shapes: str = "basic", **params: Any) -> Any:
    """A procedural :class:`racing.track.Track`, the same for the same seed (see :func:`racing.trackgen.generate_track`)."""
    from racing.trackgen import generate_track as generate

    return generate(seed, shapes, **params)


def parallel_env(**kwargs: Any) -> Any:
    """The PettingZoo ParallelEnv of a race (see :class:`racing.env.RacingEnv`)."""
    from racing.env import RacingEnv

    return RacingEnv(**kwargs)


def vec_env(num_races: int = 4, **kwargs: Any) -> Any:
    """An SB3 VecEnv over ``num_races`` races, one slot per car (see :class:`racing.sb3_vec_env.RacingVecEnv`)."""
    from racing.sb3_vec_env import RacingVecEnv

    return RacingVecEnv(num_races=num_races, **kwargs)


__all__ = [
    "ENV_IDS",
    "PROCEDURAL_ENV_ID",
    "PROCEDURAL_V2_ENV_ID",
    "TRACKS",
    "V1_ENV_IDS",
    "env_id",
    "generate_track",
    "parallel_env",
    "register_tracks",
    "vec_env",
]
