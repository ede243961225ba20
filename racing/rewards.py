"""Reward terms of a race (the racing paper's section III-D), each one configurable.

The env reports every term by name in ``info["rewards"]``; they sum to the reward.
Here are the weights (:class:`RewardConfig`), the table a step fills
(:func:`term_table`), the contact terms (:class:`ContactScorer`) and the optional
progress shaping (:func:`progress_term`). The checkpoint, lap and wrong-way terms
are paid by the race's events (:mod:`racing.race`), the infield and reset terms by
its timers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
from numba import njit

from benchmarks.errors import ConfigError
from racing.physics import Contact, World

REWARD_TERMS: tuple[str, ...] = ("lap", "checkpoint", "collision", "contact", "infield", "reset", "progress")
"""Names of the terms in ``info["rewards"]``."""


@dataclass(frozen=True)
class RewardConfig:
    """Weights of the reward terms. Pass overrides as ``parallel_env(rewards={...})``.

    Attributes:
        lap: crossing the start line pays ``lap x (checkpoints passed / (n - 1)) x
            min(2, lap_time_ref / lap_time)``; the lap counts only with all n - 1
            checkpoints passed in order.
        checkpoint: entering the next checkpoint forward pays
            ``checkpoint x clip(v_along / speed_ref, 0, 2)``, with ``v_along`` the
            velocity along the checkpoint's forward axis [m/s].
        wrong_way: entering any checkpoint with the car at >= 90 degrees to its
            forward axis, or while reversing (negative).
        car_collision: per contact begin with another car (the paper reduced it so
            that agents dare to overtake).
        border_collision: per contact begin with the outer border.
        inner_border_collision: per contact begin with the inner border.
        building_collision: per contact begin with a building.
        contact_per_s: per second in contact with a wall or building.
        car_contact_per_s: per second in contact with another car.
        infield: on entering the infield; paid back on leaving it.
        infield_per_s: per second spent in the infield.
        reset: on a spin-out or stuck reset to the pit.
        progress_per_m: optional dense shaping per metre of centreline progress
            (0 = off, as in the paper).
    """

    lap: float = 10.0
    checkpoint: float = 1.0
    wrong_way: float = -1.0
    car_collision: float = -0.2
    border_collision: float = -1.0
    inner_border_collision: float = -1.0
    building_collision: float = -1.0
    contact_per_s: float = -0.5
    car_contact_per_s: float = -0.1
    infield: float = -1.0
    infield_per_s: float = -0.5
    reset: float = -5.0
    progress_per_m: float = 0.0

    @classmethod
    def from_dict(cls, values: dict[str, Any] | None) -> RewardConfig:
        """Build from overrides, rejecting unknown keys and non-numbers.

        Raises:
            ConfigError: a key is not a field, or a value is not a finite number.
        """
        values = dict(values or {})
        allowed = [f.name for f in fields(cls)]
        unknown = sorted(set(values) - set(allowed))
        if unknown:
            raise ConfigError(f"unknown reward key(s) {unknown}; allowed reward keys: {allowed}")
        for key, value in values.items():
            if not isinstance(value, int | float) or isinstance(value, bool) or not math.isfinite(value):
                raise ConfigError(
                    f"reward {key!r} must be a finite number, got {value!r}; pass e.g. rewards={{{key!r}: -1.0}}"
                )
        return cls(**{k: float(v) for k, v in values.items()})


def term_table(n: int) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """A zeroed table of one step's terms, shape (len(REWARD_TERMS), n), and its rows by name (views)."""
    table = np.zeros((len(REWARD_TERMS), n))
    return table, dict(zip(REWARD_TERMS, table, strict=True))


def term_dicts(table: np.ndarray, cars: list[int]) -> list[dict[str, float]]:
    """Each car's terms of a :func:`term_table` as ``{name: value}`` (``info["rewards"]``), for the cars ``cars``.

    The same dicts as ``dict(zip(REWARD_TERMS, column))``, built from a literal (twice as fast: this runs for
    every car at every step of a :func:`racing.vec_env`).
    """
    columns = list(zip(*table.tolist(), strict=True))  # one tuple of terms per car
    return [
        {"lap": a, "checkpoint": b, "collision": c, "contact": d, "infield": e, "reset": f, "progress": g}
        for a, b, c, d, e, f, g in (columns if len(cars) == len(columns) else [columns[i] for i in cars])
    ]


if tuple(term_dicts(np.zeros((len(REWARD_TERMS), 1)), [0])[0]) != REWARD_TERMS:  # pragma: no cover
    raise AssertionError("term_dicts must name the terms of REWARD_TERMS, in its order")


class ContactScorer:
    """The ``collision`` and ``contact`` terms: per contact begin and per second of contact.

    Reads the world's cumulative contact counters (columns :class:`racing.physics.Contact`)
    and pays what changed since the last call.

    Args:
        weights: the reward weights.
        n: cars in the race.
    """

    def __init__(self, weights: RewardConfig, n: int) -> None:
        begin = {
            Contact.CAR: weights.car_collision,
            Contact.OUTER_BORDER: weights.border_collision,
            Contact.INNER_BORDER: weights.inner_border_collision,
            Contact.BUILDING: weights.building_collision,
        }
        per_s = {
            Contact.CAR: weights.car_contact_per_s,
            Contact.OUTER_BORDER: weights.contact_per_s,
            Contact.INNER_BORDER: weights.contact_per_s,
            Contact.BUILDING: weights.contact_per_s,
        }
        self.begin_weights = np.array([begin[c] for c in Contact])
        self.contact_weights = np.array([per_s[c] for c in Contact])
        self._prev_begins = np.zeros((n, len(Contact)), dtype=np.int64)
        self._prev_n_begins, self._was_touching = 0, False
        self._prev_contact_time = np.zeros((n, len(Contact)))

    def forget(self, cars: slice) -> None:
        """Cars ``cars`` start afresh (their world counters were zeroed): nothing of theirs is paid twice."""
        self._prev_begins[cars] = 0
        self._prev_contact_time[cars] = 0.0

    def score(self, world: World, terms: dict[str, np.ndarray]) -> None:
        """Add this step's contact begins and contact seconds to ``terms`` (in place)."""
        if world.n_begins != self._prev_n_begins or world.n_touching or self._was_touching:
            self._prev_n_begins, self._was_touching = world.n_begins, world.n_touching > 0
            begins = world.contact_begins - self._prev_begins
            self._prev_begins = world.contact_begins.copy()
            contact = world.contact_time - self._prev_contact_time
            self._prev_contact_time = world.contact_time.copy()
            terms["collision"] += begins @ self.begin_weights
            terms["contact"] += contact @ self.contact_weights


MAX_PROGRESS_SPEED = 200.0
"""[m/s] centreline progress faster than this in one control step (5x the cars' top speed) is a jump of
the projection, not driving: a car cutting across the infield comes nearest to another part of the
track, where two parts run close. Such a step earns no progress reward, so shortcuts do not pay."""


def progress_term(
    s_new: np.ndarray, s_old: np.ndarray, length: Any, active: np.ndarray, per_m: float, dt: float = 0.05
) -> np.ndarray:
    """``progress_per_m`` x metres of centreline gained since the last step (0 for parked cars).

    A step whose progress exceeds :data:`MAX_PROGRESS_SPEED` x ``dt`` (the control step [s])
    pays nothing: the car's projection jumped to another part of the track. Before this rule
    (2026-12-17), a car trained on generated tracks learned to cut across their infields for
    the jump's progress reward and never completed a lap. ``length`` is the track length [m],
    one for all cars or one per car.
    """
    s_new = np.ascontiguousarray(s_new, dtype=np.float64)
    lengths = np.broadcast_to(np.asarray(length, dtype=np.float64), s_new.shape)
    out = np.zeros(len(s_new))
    add_progress(out, s_new, np.asarray(s_old, dtype=np.float64), lengths, np.asarray(active, dtype=np.bool_), per_m, MAX_PROGRESS_SPEED * dt)  # noqa: E501  # fmt: skip
    return out


@njit(cache=True)
def add_progress(row, s_new, s_old, lengths, active, per_m, limit):  # noqa: ANN001, ANN201
    """Add :func:`progress_term` to ``row`` in place (``limit`` = :data:`MAX_PROGRESS_SPEED` x dt [m])."""
    for i in range(row.shape[0]):
        half = lengths[i] / 2
        ds = (s_new[i] - s_old[i] + half) % lengths[i] - half
        if not abs(ds) <= limit:
            ds = 0.0
        row[i] += ds * per_m if active[i] else 0.0
