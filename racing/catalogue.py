"""The tracks of the racing suite and their env IDs: the one table.

A track is one JSON file in ``racing/tracks/``; its file name is its name, and its
env IDs are derived from the name and the observation version (``oval`` ->
``racing/Oval-v0``, ``racing/Oval-v1``). Adding a track means adding its file,
nothing else: :mod:`racing` registers an env ID per observation version for every
file it finds here, the heuristic reads the track's width from the file, and the
tests race every track. :func:`register_tracks` does the same for a directory of
your own.

Observation versions (the table of each is in :mod:`racing.observation`):

- ``v0``: the published models' observation; it includes the car's pose in the
  start line's frame, which locates the car on one particular track.
- ``v1``: track-agnostic: those four values are replaced by the curvature of the
  road ahead.

This module only lists files, so ``import racing`` stays quick.
"""

from __future__ import annotations

from pathlib import Path

TRACKS_DIR = Path(__file__).resolve().parent / "tracks"
"""Where the shipped tracks live (``<name>.json``)."""

OBSERVATIONS: tuple[str, ...] = ("v0", "v1")
"""The observation versions, oldest first; an env ID's suffix is its version."""


def track_names(directory: str | Path = TRACKS_DIR) -> tuple[str, ...]:
    """The names of the track files (``*.json``) in ``directory``, sorted."""
    return tuple(sorted(p.stem for p in Path(directory).glob("*.json")))


TRACKS: tuple[str, ...] = track_names()
"""The shipped tracks, discovered from ``racing/tracks/*.json``."""


def env_id(track: str, observation: str = "v0") -> str:
    """The Gymnasium env ID of a track name: ``"oval"`` -> ``"racing/Oval-v0"``, ``("oval", "v1")`` -> ``"racing/Oval-v1"``."""
    return f"racing/{track[:1].upper()}{track[1:]}-{observation}"


ENV_IDS: dict[str, str] = {env_id(t): t for t in TRACKS}
"""Env ID -> track name, for every shipped track, observation v0 (the published models' envs)."""

V1_ENV_IDS: dict[str, str] = {env_id(t, "v1"): t for t in TRACKS}
"""Env ID -> track name, for every shipped track, observation v1 (track-agnostic)."""

PROCEDURAL_ENV_ID = "racing/Procedural-v1"
"""A new generated track at every reset (:mod:`racing.trackgen_env`), observation v1."""

PROCEDURAL_V2_ENV_ID = "racing/Procedural-v2"
"""As ``racing/Procedural-v1`` on the generator's full shape set (hairpins, chicanes), observation v1."""

PROCEDURAL_SHAPES: dict[str, str] = {PROCEDURAL_ENV_ID: "basic", PROCEDURAL_V2_ENV_ID: "full"}
"""Procedural env ID -> the :func:`racing.trackgen.generate_track` shape set it races on."""
