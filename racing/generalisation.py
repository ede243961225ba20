"""Do the racers finish tracks they never saw? What defines the generalisation table.

Two sets of models (:data:`TRAINED_ON`): ``sac`` and ``ppo`` trained on the oval with
observation v0 (the published Table I models), and trained on ``racing/Procedural-v1``
with observation v1 at the ``general`` budget. Each races the track sets of
:data:`RACED_ON` in the env of its observation (:data:`CELLS`), with the protocol of
``racing/suites/protocol.yaml``: every car driven by the model, 20 races of 5 laps per
training seed, 0.5 m start jitter. The ``heuristic`` races the same races (the same
episode seed gives the same track, grid and jitter), and every race time is divided by
the heuristic's on the same race (:func:`racing.analysis.same_race_ratios`).

Run::

    drivebench run --suite racing/suites/protocol.yaml --out docs/results/racing/protocol --workers 1

Train the procedural models (``python -m racing.training AGENT --env racing/Procedural-v1
--budget general --seed S``) and publish them into ``docs/results/racing/models-general/``.
"""

from __future__ import annotations

from racing.catalogue import PROCEDURAL_ENV_ID, env_id

TRAINED_ON: dict[str, tuple[str, str]] = {
    "oval-v0": (env_id("oval"), "docs/results/racing/models"),
    "procedural-v1": (PROCEDURAL_ENV_ID, "docs/results/racing/models-general"),
}
"""Name -> (the env the models were trained on, where they are published, relative to the project)."""

RACED_ON: dict[str, str] = {
    "heldout": "a new held-out generated track per race (racing.trackgen.HELDOUT_TRACK_SEEDS)",
    "oval": "the oval",
    "circuit": "the circuit",
}
"""The track sets, none of which the procedural models trained on (the oval models trained on the oval)."""

CELLS: dict[tuple[str, str], str | None] = {
    ("oval-v0", "heldout"): None,  # no observation-v0 env races generated tracks
    ("oval-v0", "oval"): env_id("oval"),
    ("oval-v0", "circuit"): env_id("circuit"),
    ("procedural-v1", "heldout"): PROCEDURAL_ENV_ID,
    ("procedural-v1", "oval"): env_id("oval", "v1"),
    ("procedural-v1", "circuit"): env_id("circuit", "v1"),
}
"""(trained on, raced on) -> the env ID of its runner cells (``None``: no env races it)."""

AGENTS: tuple[str, ...] = ("sac", "ppo")
REFERENCE = "heuristic"
"""The agent every race time is divided by, on the same race."""
