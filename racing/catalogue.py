"""The tracks of the racing suite and their env IDs: the one table.

A track is one JSON file in ``racing/tracks/``; its file name is its name, and its
env ID is derived from the name (``oval`` -> ``racing/Oval-v0``). Adding a track
means adding its file, nothing else: :mod:`racing` registers an env ID for every
file it finds here, the heuristic reads the track's width from the file, and the
tests race every track. :func:`register_tracks` does the same for a directory of
your own.

This module only lists files, so ``import racing`` stays quick.
"""

from __future__ import annotations

from pathlib import Path

TRACKS_DIR = Path(__file__).resolve().parent / "tracks"
"""Where the shipped tracks live (``<name>.json``)."""


def track_names(directory: str | Path = TRACKS_DIR) -> tuple[str, ...]:
    """The names of the track files (``*.json``) in ``directory``, sorted."""
    return tuple(sorted(p.stem for p in Path(directory).glob("*.json")))


TRACKS: tuple[str, ...] = track_names()
"""The shipped tracks, discovered from ``racing/tracks/*.json``."""


def env_id(track: str) -> str:
    """The Gymnasium env ID of a track name: ``"oval"`` -> ``"racing/Oval-v0"``."""
    return f"racing/{track[:1].upper()}{track[1:]}-v0"


ENV_IDS: dict[str, str] = {env_id(t): t for t in TRACKS}
"""Env ID -> track name, for every shipped track."""
