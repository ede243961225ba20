"""What a race reports: each car's ``info`` every step, and the episode metrics at the end.

Both read the race (:class:`racing.env.RacingEnv`): its world's contact counters
(columns :class:`racing.physics.Contact`) and its :class:`racing.race.RaceState`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numba import njit

from racing.physics import CONTACT_COLUMNS, Contact

CAR, OUTER, INNER, BUILDING = (int(c) for c in Contact)
if (CAR, OUTER, INNER, BUILDING) != (0, 1, 2, 3):  # pragma: no cover (car_infos unpacks the columns in this order)
    raise AssertionError("racing.physics.Contact's columns must be car, outer border, inner border, building")
_CAR, _OUTER, _INNER, _BUILDING = CONTACT_COLUMNS  # the contact_time keys, in column order


def step_infos(env: Any, cars: list[int], terms: list[dict[str, float]]) -> list[dict[str, Any]]:
    """The ``info`` of each car of ``cars`` (keys in :class:`racing.env.RacingEnv`'s docstring), with its reward ``terms``.

    ``terms[k]`` is car ``cars[k]``'s terms of this step. The race's arrays become
    Python lists once for all cars (this runs at every step for every car).
    """
    w, race = env.world, env.race_state
    race_length = env.config.laps * env.track.length
    return car_infos(
        cars,
        terms,
        w.contact_begins.tolist(),
        w.contact_time.tolist(),
        race,
        race.lap_times,
        [race_length] * len(race.laps),
    )


def car_infos(
    cars: list[int],
    terms: list[dict[str, float]],
    begins: list[list[int]],
    contact_time: list[list[float]],
    race: Any,
    lap_times: Sequence[list[float]],
    race_length: Sequence[float],
    n_per_race: int = 0,
) -> list[dict[str, Any]]:
    """:func:`step_infos` from a world's contact counters as lists and a race state's arrays (of one race or a batch).

    Args:
        cars: the cars (indices into every per-car sequence).
        terms: each car's reward terms of this step.
        begins, contact_time: the world's ``contact_begins`` and ``contact_time`` as lists.
        race: anything with the :class:`racing.race.RaceState` arrays ``laps``, ``dist``,
            ``infield_time``, ``resets``, ``overtakes``, ``ranks``, ``finished``, ``race_time``.
        lap_times: each car's completed lap times.
        race_length: each car's race length [m] (laps x track length).
        n_per_race: if > 0, car ``g`` is car ``g % n_per_race`` of race ``g // n_per_race`` of a
            :func:`racing.vec_env`, and its info ends with the VecEnv's ``"parked": False``,
            ``"race"`` and ``"car"``.
    """
    laps, dist, infield_time = race.laps.tolist(), race.dist.tolist(), race.infield_time.tolist()
    resets, overtakes, ranks = race.resets.tolist(), race.overtakes.tolist(), race.ranks.tolist()
    finished = race.finished.tolist()
    infos = []
    for i, car_terms in zip(cars, terms, strict=True):
        b_car, b_outer, b_inner, b_building = begins[i]
        t_car, t_outer, t_inner, t_building = contact_time[i]
        progress = dist[i] / race_length[i]
        info: dict[str, Any] = {
            "laps": laps[i],
            "lap_times": list(lap_times[i]),
            "progress": min(max(progress, 0.0), 1.0) if not 0.0 <= progress <= 1.0 else progress,
            "border_collisions": b_outer + b_inner,
            "outer_border_collisions": b_outer,
            "inner_border_collisions": b_inner,
            "car_collisions": b_car,
            "building_collisions": b_building,
            "contact_time": {_CAR: t_car, _OUTER: t_outer, _INNER: t_inner, _BUILDING: t_building},
            "infield_time": infield_time[i],
            "resets": resets[i],
            "overtakes": overtakes[i],
            "position": ranks[i],
            "rewards": car_terms,
        }
        if finished[i]:
            info["race_time"] = float(race.race_time[i])
        if n_per_race:
            info["parked"], info["race"], info["car"] = False, i // n_per_race, i % n_per_race
        infos.append(info)
    return infos


def step_info(env: Any, i: int, terms: dict[str, float]) -> dict[str, Any]:
    """Car ``i``'s ``info`` with this step's reward ``terms`` (see :func:`step_infos`)."""
    return step_infos(env, [i], [terms])[0]


@njit(cache=True)
def gaps(dist: np.ndarray, racing: np.ndarray, length: float) -> np.ndarray:
    """For every racing car, the circular along-track distance [m] to the nearest other racing car.

    ``dist``: each car's race distance [m]; ``racing``: which cars count (on track, past the
    line, not finished); ``length``: the track length [m]. Empty below two racing cars.
    Circular, so a lapped car right behind counts as close.
    """
    idx = np.nonzero(racing)[0]
    n = idx.shape[0]
    if n < 2:
        return np.empty(0)
    d = np.empty(n)
    for k in range(n):
        d[k] = dist[idx[k]] % length
    out = np.empty(n)
    for a in range(n):
        best = np.inf
        for b in range(n):
            if a != b:
                diff = abs(d[a] - d[b])
                diff = min(diff, length - diff)
                best = min(best, diff)
        out[a] = best
    return out


class GapMeter:
    """The mean along-track gap of a race [m], over its steps and racing cars (:func:`gaps` after every step)."""

    def __init__(self) -> None:
        self.total, self.count = 0.0, 0

    def add(self, env: Any) -> None:
        """Add the gaps of ``env`` (a :class:`racing.env.RacingEnv`) as it is now."""
        race = env.race_state
        g = gaps(race.dist, env.world.active & ~race.finished & race.started, env.track.length)
        self.total += float(g.sum())
        self.count += g.shape[0]

    @property
    def mean(self) -> float:
        """The mean gap so far (NaN before two cars raced at once)."""
        return self.total / self.count if self.count else float("nan")


def race_metrics(env: Any, cars: list[int], gap: GapMeter) -> dict[str, float]:
    """What the whole race of ``cars`` gives, beyond their means (:func:`episode_metrics`).

    ``cars_finished`` (of ``cars``), ``all_finished`` (1.0 if every one finished, else 0.0),
    ``race_overtakes`` (overtakes summed over the cars), ``border_per_lap`` and ``car_per_lap``
    (border / car-car contact begins summed over the cars per car-lap they completed; NaN
    with no lap completed) and ``gap_m`` (``gap``'s mean).
    """
    w, race = env.world, env.race_state
    begins = w.contact_begins[cars]
    laps = float(np.sum(race.laps[cars]))
    finished = int(np.sum(race.finished[cars]))
    return {
        "cars_finished": float(finished),
        "all_finished": float(finished == len(cars)),
        "race_overtakes": float(np.sum(race.overtakes[cars])),
        "border_per_lap": float(np.sum(begins[:, OUTER] + begins[:, INNER]) / laps) if laps else float("nan"),
        "car_per_lap": float(np.sum(begins[:, CAR]) / laps) if laps else float("nan"),
        "gap_m": gap.mean,
    }


def episode_metrics(env: Any, cars: list[int]) -> dict[str, float]:
    """Race metrics of ``cars``, averaged over them (one car: its own values); NaNs are left out of a mean."""
    w, race = env.world, env.race_state
    per_car = []
    for i in cars:
        b = w.contact_begins[i]
        laps = race.lap_times[i]
        per_car.append(
            {
                "race_time_s": float(race.race_time[i]),
                "lap_time_s": float(np.mean(laps)) if laps else float("nan"),
                "best_lap_s": float(np.min(laps)) if laps else float("nan"),
                "laps": float(race.laps[i]),
                "dnf": float(not race.finished[i]),
                "border_collisions": float(b[OUTER] + b[INNER]),
                "outer_border_collisions": float(b[OUTER]),
                "inner_border_collisions": float(b[INNER]),
                "car_collisions": float(b[CAR]),
                "building_collisions": float(b[BUILDING]),
                "infield_time_s": float(race.infield_time[i]),
                "resets": float(race.resets[i]),
                "overtakes": float(race.overtakes[i]),
            }
        )
    out: dict[str, float] = {}
    for key in per_car[0]:
        values = np.array([m[key] for m in per_car])
        finite = values[np.isfinite(values)]
        out[key] = float(finite.mean()) if len(finite) else float("nan")
    out["cars"] = float(len(cars))
    return out
