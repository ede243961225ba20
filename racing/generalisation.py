"""Do the racers finish tracks they never saw? What defines the generalisation table.

Three sets of models (:data:`TRAINED_ON`): ``sac`` and ``ppo`` trained on the oval with
observation v0 (the published Table I models); the same trained on ``racing/Procedural-v1``
with observation v1 at the ``general`` budget; and the learners of the scripted driver,
``dagger``, ``residual-sac`` and ``dagger-plr``, trained on ``racing/Procedural-v2`` (the
full shape set) at the ``general`` budget (:data:`AGENTS` says which agents each set has).
Each races the track sets of :data:`RACED_ON` in the env of its observation
(:data:`CELLS`), with the protocol of ``racing/suites/protocol.yaml``: every car driven by
the model, races of 5 laps, 0.5 m start jitter (20 races per training seed; 100 on the
100 held-out full-shape tracks, each race on one drawn by its episode seed). The ``heuristic`` races the same races
(the same episode seed gives the same track, grid and jitter), and every race time is
divided by the heuristic's on the same race (:func:`racing.analysis.same_race_ratios`).

Run::

    drivebench run --suite racing/suites/protocol.yaml --out docs/results/racing/protocol --workers 1

The procedural models are trained by the runner (``drivebench run --suite standard
--publish``; or ``drivebench train racing/Procedural-v2 --agent dagger --budget general
--seed S --out DIR``) and published into ``docs/results/racing/models-general/``.
"""

from __future__ import annotations

from racing.catalogue import PROCEDURAL_ENV_ID, PROCEDURAL_V2_ENV_ID, env_id

TRAINED_ON: dict[str, tuple[str, str]] = {
    "oval-v0": (env_id("oval"), "docs/results/racing/models"),
    "procedural-v1": (PROCEDURAL_ENV_ID, "docs/results/racing/models-general"),
    "procedural-v2": (PROCEDURAL_V2_ENV_ID, "docs/results/racing/models-general"),
}
"""Name -> (the env the models were trained on, where they are published, relative to the project)."""

AGENTS: dict[str, tuple[str, ...]] = {
    "oval-v0": ("sac", "ppo"),
    "procedural-v1": ("sac", "ppo"),
    "procedural-v2": ("dagger", "residual-sac", "dagger-plr"),
}
"""Name of a model set -> its agents (rows of the table once their protocol cells exist)."""

RACED_ON: dict[str, str] = {
    "heldout": "a new held-out generated track per race (racing.trackgen.HELDOUT_TRACK_SEEDS, shapes basic)",
    "heldout-100": "a track of the 100 held-out ones of the full shape set per race (racing.trackgen.LARGE_HELDOUT_TRACK_SEEDS)",
    "oval": "the oval",
    "circuit": "the circuit",
}
"""The track sets, none of which the procedural models trained on (the oval models trained on the oval)."""

TRACK_SEEDS: dict[str, str] = {"heldout": "heldout", "heldout-100": "heldout-100"}
"""A generated track set -> its env's ``track_seeds`` in the protocol suite."""

CELLS: dict[tuple[str, str], str | None] = {
    ("oval-v0", "heldout"): None,  # no observation-v0 env races generated tracks
    ("oval-v0", "heldout-100"): None,
    ("oval-v0", "oval"): env_id("oval"),
    ("oval-v0", "circuit"): env_id("circuit"),
    ("procedural-v1", "heldout"): PROCEDURAL_ENV_ID,
    ("procedural-v1", "heldout-100"): PROCEDURAL_V2_ENV_ID,
    ("procedural-v1", "oval"): env_id("oval", "v1"),
    ("procedural-v1", "circuit"): env_id("circuit", "v1"),
    ("procedural-v2", "heldout"): PROCEDURAL_ENV_ID,
    ("procedural-v2", "heldout-100"): PROCEDURAL_V2_ENV_ID,
    ("procedural-v2", "oval"): env_id("oval", "v1"),
    ("procedural-v2", "circuit"): env_id("circuit", "v1"),
}
"""(trained on, raced on) -> the env ID of its runner cells (``None``: no env races it)."""

NOT_IN_PROTOCOL: dict[tuple[str, str], tuple[str, ...]] = {
    ("procedural-v1", "heldout-100"): ("ppo",),  # the full-shape tracks' baseline is the procedural sac
    **{("procedural-v2", raced): ("dagger-plr",) for raced in RACED_ON},  # one seed: racing/suites/curriculum.yaml
}
"""(trained on, raced on) -> agents of :data:`AGENTS` the protocol suite does not race there (a row
appears if their cells are raced all the same)."""


def protocol_agents(trained: str, raced: str) -> tuple[str, ...]:
    """The agents of model set ``trained`` that ``racing/suites/protocol.yaml`` races on track set ``raced``."""
    return tuple(a for a in AGENTS[trained] if a not in NOT_IN_PROTOCOL.get((trained, raced), ()))


REFERENCE = "heuristic"
"""The agent every race time is divided by, on the same race."""

CURRICULUM = ("dagger", "dagger-plr")
"""The curriculum comparison (``racing/suites/curriculum.yaml``): uniform training tracks against
prioritised level replay, one training seed, on the 100 held-out full-shape tracks."""
