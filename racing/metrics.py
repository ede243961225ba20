"""What a race reports: each car's ``info`` every step, and the episode metrics at the end.

Both read the race (:class:`racing.env.RacingEnv`): its world's contact counters
(columns :class:`racing.physics.Contact`) and its :class:`racing.race.RaceState`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from racing.physics import CONTACT_COLUMNS, Contact

CAR, OUTER, INNER, BUILDING = (int(c) for c in Contact)


def info_lists(env: Any) -> dict[str, list[Any]]:
    """The per-car arrays behind ``info``, as Python lists (converted once per step)."""
    w, race = env.world, env.race_state
    return {
        "begins": w.contact_begins.tolist(),
        "laps": race.laps.tolist(),
        "dist": race.dist.tolist(),
        "contact_time": w.contact_time.tolist(),
        "infield_time": race.infield_time.tolist(),
        "resets": race.resets.tolist(),
        "overtakes": race.overtakes.tolist(),
        "ranks": race.ranks.tolist(),
    }


def step_info(env: Any, i: int, terms: dict[str, float], lists: dict[str, list[Any]] | None = None) -> dict[str, Any]:
    """Car ``i``'s ``info`` (keys in :class:`racing.env.RacingEnv`'s docstring), with this step's reward ``terms``."""
    lists = lists or info_lists(env)
    race = env.race_state
    b = lists["begins"][i]
    info: dict[str, Any] = {
        "laps": lists["laps"][i],
        "lap_times": list(race.lap_times[i]),
        "progress": min(max(lists["dist"][i] / (env.config.laps * env.track.length), 0.0), 1.0),
        "border_collisions": b[OUTER] + b[INNER],
        "outer_border_collisions": b[OUTER],
        "inner_border_collisions": b[INNER],
        "car_collisions": b[CAR],
        "building_collisions": b[BUILDING],
        "contact_time": dict(zip(CONTACT_COLUMNS, lists["contact_time"][i], strict=True)),
        "infield_time": lists["infield_time"][i],
        "resets": lists["resets"][i],
        "overtakes": lists["overtakes"][i],
        "position": lists["ranks"][i],
        "rewards": terms,
    }
    if race.finished[i]:
        info["race_time"] = float(race.race_time[i])
    return info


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
