"""The near-accident scenario: where the cars are, in the world and in the seed's 1-D frame.

The seed report's code is 1-D: the ego's position runs from 0 m at its start to the
crossing at 50 m and on to success past 60 m; the ado's position starts at 60-100 m
and decreases through 50 m at the crossing. Here both cars drive straight through a
real highway-env four-way intersection, and this module maps between that 1-D frame
and world coordinates. It holds geometry only: no env, no reward.

Approach names follow highway-env's intersection: corner 0 is south (bottom of the
screen, large +y), 1 west, 2 north, 3 east. A car from corner ``k`` drives its
incoming lane, straight through the crossing, and out at corner ``k + 2``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from highway_env.road.lane import AbstractLane
from highway_env.vehicle.kinematics import Vehicle

APPROACHES: dict[str, int] = {"south": 0, "west": 1, "north": 2, "east": 3}
"""Approach name -> highway-env intersection corner index."""

_LANE_OFFSET = AbstractLane.DEFAULT_WIDTH / 2  # right-hand lane centre [m]

CAR_HALF_EXTENT = (Vehicle.LENGTH + Vehicle.WIDTH) / 2.0
"""[m] 3.5: half a car length plus half a car width. Two 5 m x 2 m cars on perpendicular
straight paths overlap only while both are within this distance of the crossing centre."""


def conflict_half_width(config: Mapping[str, Any]) -> float:
    """R [m]: half-width of the conflict zone around the crossing centre, for a scenario config.

    :data:`CAR_HALF_EXTENT` of car geometry plus one simulation substep of the faster
    car's travel (highway-env's swept collision test displaces a polygon by one substep
    of velocity): ``3.5 + 20 / 40 = 4.0`` m for the seed scenario.
    """
    top_speed = max(float(config["ego_speed_range"][1]), float(config["ado_speed_range"][1]))
    return CAR_HALF_EXTENT + top_speed / float(config["simulation_frequency"])


def _rotation(corner: int) -> np.ndarray:
    angle = np.radians(90.0 * corner)
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s], [s, c]])


@dataclass(frozen=True)
class StraightPath:
    """A straight drive through the intersection from one approach.

    Attributes:
        corner: highway-env corner index of the approach.
        point: a point on the path's centreline [m, world frame].
        direction: unit vector of travel.
    """

    corner: int
    point: np.ndarray
    direction: np.ndarray

    @classmethod
    def from_approach(cls, approach: str) -> StraightPath:
        """The right-hand lane of ``approach`` ("south", "west", "north" or "east")."""
        corner = APPROACHES[approach]
        rot = _rotation(corner)
        return cls(
            corner=corner,
            point=rot @ np.array([_LANE_OFFSET, 0.0]),
            direction=rot @ np.array([0.0, -1.0]),
        )

    @property
    def route(self) -> list[tuple[str, str, int]]:
        """highway-env lane indices driven in order: incoming, straight across, exit."""
        k, out = self.corner, (self.corner + 2) % 4
        return [(f"o{k}", f"ir{k}", 0), (f"ir{k}", f"il{out}", 0), (f"il{out}", f"o{out}", 0)]

    @property
    def heading(self) -> float:
        """Heading of travel [rad], in highway-env's convention."""
        return float(np.arctan2(self.direction[1], self.direction[0]))


def crossing_point(a: StraightPath, b: StraightPath) -> np.ndarray:
    """Where two straight paths cross [m, world frame].

    Raises:
        ValueError: the paths are parallel (e.g. both from "south" and "north").
    """
    matrix = np.column_stack([a.direction, -b.direction])
    if abs(np.linalg.det(matrix)) < 1e-9:
        raise ValueError(
            f"approaches at corners {a.corner} and {b.corner} are parallel and never cross; "
            "pick perpendicular approaches, e.g. ego 'south' and ado 'west'"
        )
    t = np.linalg.solve(matrix, b.point - a.point)
    return a.point + t[0] * a.direction


@dataclass(frozen=True)
class SeedFrame:
    """The seed's 1-D coordinates of the ego and the ado, anchored at the crossing.

    ``ego_pos`` grows along the ego's path and equals ``crossing_pos`` at the
    crossing. ``ado_pos`` equals ``crossing_pos`` at the crossing and *decreases* as
    the ado drives on, as in the seed's code.
    """

    ego_path: StraightPath
    ado_path: StraightPath
    crossing: np.ndarray
    crossing_pos: float

    @classmethod
    def build(cls, ego_approach: str, ado_approach: str, crossing_pos: float) -> SeedFrame:
        """The frame for an ego from ``ego_approach`` and an ado from ``ado_approach``."""
        ego = StraightPath.from_approach(ego_approach)
        ado = StraightPath.from_approach(ado_approach)
        return cls(ego, ado, crossing_point(ego, ado), crossing_pos)

    def ego_world(self, ego_pos: float) -> np.ndarray:
        """World position of the ego at 1-D position ``ego_pos``."""
        return self.crossing + (ego_pos - self.crossing_pos) * self.ego_path.direction

    def ado_world(self, ado_pos: float) -> np.ndarray:
        """World position of the ado at 1-D position ``ado_pos``."""
        return self.crossing - (ado_pos - self.crossing_pos) * self.ado_path.direction

    def ego_pos(self, position: np.ndarray) -> float:
        """1-D position of the ego at world ``position``."""
        return self.crossing_pos + float(np.dot(position - self.crossing, self.ego_path.direction))

    def ado_pos(self, position: np.ndarray) -> float:
        """1-D position of the ado at world ``position``."""
        return self.crossing_pos - float(np.dot(position - self.crossing, self.ado_path.direction))


def time_to_crossing(distance: float, speed: float) -> float:
    """Seconds until a car ``distance`` m before the crossing reaches it at ``speed`` m/s.

    Negative once the car is past the crossing (seconds since, at that speed);
    ``inf`` for a stopped car before it, ``-inf`` for one stopped past it.
    """
    if speed > 1e-9:
        return distance / speed
    return float("inf") if distance >= 0 else float("-inf")
