"""Routes through highway-env's intersection, parametrised by arc length, and where two cars' paths conflict.

The ego drives a fixed route: its approach's incoming lane, then straight on, a left or a
right turn (highway-env's own lanes: :class:`~highway_env.road.lane.StraightLane` and
:class:`~highway_env.road.lane.CircularLane`), then the exit lane. :class:`Route` maps an
arc length ``s`` [m] to a pose by sampling those lanes every 5 cm once, so a turning ego
follows its lane exactly (pure lane following; only the throttle is controlled).

An ado drives the straight lane of its approach, possibly shifted sideways
(:class:`AdoLine`: a wrong-way driver is its lane shifted 4 m left, into the ego's).
An approach with a left-turn pocket (:func:`pocket_network`) keeps highway-env's incoming
lane as a left-turn lane beside the centreline and gains a through lane one lane width
outward, straight across the intersection: its ado drives that lane (:func:`ado_path`).

:func:`conflict_zones` gives, in each car's own coordinate along its path, the stretch
over which its 5 m x 2 m box overlaps the other car's corridor: the family's experts
plan on those two intervals, as the seed's do on the ±R zone around a crossing.
Pure geometry: no env, no vehicle objects.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache, cached_property
from types import SimpleNamespace

import numpy as np
from highway_env.envs.intersection_env import IntersectionEnv
from highway_env.road.lane import AbstractLane, LineType, StraightLane
from highway_env.road.road import RoadNetwork
from highway_env.vehicle.kinematics import Vehicle

from nearaccident.family.occlusion import box_corners
from nearaccident.scenario import APPROACHES, StraightPath

TURNS: dict[str, int] = {"straight": 2, "left": 1, "right": -1}
"""Ego turn -> corner offset of its exit (highway-env: a left turn from corner k exits at k + 1)."""

SAMPLE_M = 0.05  # [m] route sampling step
CAR_LENGTH, CAR_WIDTH = Vehicle.LENGTH, Vehicle.WIDTH
POCKET_SHIFT = AbstractLane.DEFAULT_WIDTH  # [m] a pocketed approach's through lane lies this far outward
_ACCESS = 100.0  # [m] highway-env's access length (incoming and exit lanes)


@cache
def network() -> RoadNetwork:
    """highway-env's four-way intersection lanes (built by ``IntersectionEnv._make_road``, once)."""
    host = SimpleNamespace(
        config={"show_trajectories": False, "neighbour_vehicles_connected_lanes": False},
        np_random=np.random.default_rng(0),
    )
    IntersectionEnv._make_road(host)
    return host.road.network


def ado_path(approach: str, pocket: bool = False) -> StraightPath:
    """The straight lane an ado from ``approach`` drives: its right-hand lane, or with a left-turn
    ``pocket`` the through lane :data:`POCKET_SHIFT` further out (to its right)."""
    path = StraightPath.from_approach(approach)
    if not pocket:
        return path
    right = np.array([-path.direction[1], path.direction[0]])  # highway-env's y axis points down the screen
    return StraightPath(path.corner, path.point + POCKET_SHIFT * right, path.direction)


def pocket_lanes(approach: str) -> list[tuple[str, str, int]]:
    """highway-env lane indices of the through lane of a pocketed ``approach``: incoming, across, exit."""
    k = APPROACHES[approach]
    out = (k + 2) % 4
    return [(f"o{k}p", f"ir{k}p", 0), (f"ir{k}p", f"il{out}p", 0), (f"il{out}p", f"o{out}p", 0)]


@cache
def pocket_network(approach: str) -> RoadNetwork:
    """highway-env's intersection with a left-turn pocket on ``approach`` (built once per approach).

    The approach's own incoming lane (``o{k}`` -> ``ir{k}``, which leads into its left
    turn) becomes the pocket beside the centreline; a through lane :data:`POCKET_SHIFT`
    outward is added as three :class:`~highway_env.road.lane.StraightLane` segments
    (:func:`pocket_lanes`: incoming, across the intersection, and on as an extra exit lane
    on the opposite side), so highway-env's renderer draws it. The other lanes are the
    stock ones (the ego's routes, :class:`Route`, are the same lanes).
    """
    host = SimpleNamespace(
        config={"show_trajectories": False, "neighbour_vehicles_connected_lanes": False},
        np_random=np.random.default_rng(0),
    )
    IntersectionEnv._make_road(host)
    net = host.road.network
    path = ado_path(approach, pocket=True)
    outer = 11.0  # [m] highway-env's outer_distance: where its lanes enter the intersection
    base = path.point - (path.point @ path.direction) * path.direction  # the lane's point nearest the centre
    n, c, s = LineType.NONE, LineType.CONTINUOUS, LineType.STRIPED
    pocket = net.get_lane((f"o{path.corner}", f"ir{path.corner}", 0))
    pocket.line_types = [s, s]  # its right side now borders the through lane
    points = [-(outer + _ACCESS), -outer, outer, outer + _ACCESS]
    types = ([s, c], [n, n], [s, c])
    for (start, end, _), a0, a1, lt in zip(pocket_lanes(approach), points[:-1], points[1:], types, strict=True):
        net.add_lane(start, end, StraightLane(base + a0 * path.direction, base + a1 * path.direction, line_types=lt))
    return net


class Route:
    """A route of highway-env lanes, as a pose lookup by arc length ``s`` [m] from the route's start.

    Attributes:
        lanes: the highway-env lane indices, in order.
        s: sampled arc lengths; ``xy``, ``heading``: the centreline pose at each.
    """

    def __init__(self, lanes: list[tuple[str, str, int]]) -> None:
        net = network()
        self.lanes = lanes
        s_all, xy_all, h_all = [], [], []
        offset = 0.0
        for index in lanes:
            lane = net.get_lane(index)
            longs = np.arange(0.0, lane.length, SAMPLE_M)
            if index == lanes[-1]:
                longs = np.append(longs, lane.length)
            s_all.append(offset + longs)
            xy_all.append(np.array([lane.position(x, 0.0) for x in longs]))
            h_all.append(np.array([lane.heading_at(x) for x in longs]))
            offset += lane.length
        self.s = np.concatenate(s_all)
        self.xy = np.concatenate(xy_all)
        self.heading = np.unwrap(np.concatenate(h_all))
        self.length = offset

    @classmethod
    def from_approach(cls, approach: str, turn: str = "straight") -> Route:
        """The ego's route from ``approach`` ("south", ...) going ``turn`` ("straight", "left", "right")."""
        k = APPROACHES[approach]
        out = (k + TURNS[turn]) % 4
        return cls([(f"o{k}", f"ir{k}", 0), (f"ir{k}", f"il{out}", 0), (f"il{out}", f"o{out}", 0)])

    def pose(self, s: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Centreline position ``(..., 2)`` [m] and heading ``(...)`` [rad] at arc length(s) ``s`` (linear interpolation)."""
        s = np.asarray(s, dtype=np.float64)
        x = np.interp(s, self.s, self.xy[:, 0])
        y = np.interp(s, self.s, self.xy[:, 1])
        return np.stack([x, y], axis=-1), np.interp(s, self.s, self.heading)

    def locate(self, point: np.ndarray) -> float:
        """Arc length of the sampled centreline point nearest ``point``."""
        return float(self.s[int(np.argmin(np.linalg.norm(self.xy - point, axis=1)))])

    def lane_at(self, s: float) -> tuple[str, str, int]:
        """The lane index the route is on at arc length ``s``."""
        net, offset = network(), 0.0
        for index in self.lanes:
            offset += net.get_lane(index).length
            if s <= offset:
                return index
        return self.lanes[-1]


@dataclass(frozen=True)
class AdoLine:
    """An ado's straight lane, shifted ``offset`` [m] to its left (a wrong-way driver: 4 m, the oncoming lane).

    ``a`` is the signed distance past ``reference`` along ``direction`` [m]; the lane
    centre shifted by ``lateral`` [m] to the left gives the pose.
    """

    path: StraightPath
    reference: np.ndarray

    @property
    def direction(self) -> np.ndarray:
        return self.path.direction

    @property
    def left(self) -> np.ndarray:
        """Unit vector to the ado's left (highway-env's y axis points down the screen)."""
        d = self.path.direction
        return np.array([d[1], -d[0]])

    @cached_property
    def _frame(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, tuple[float, ...]]:
        """``(base, direction, left)`` and the same six numbers as floats, computed once."""
        left, direction = self.left, self.direction
        base = self.reference + (self.path.point - self.reference) @ left * left
        return base, direction, left, (*base.tolist(), *direction.tolist(), *left.tolist())

    def position(self, a: float | np.ndarray, lateral: float | np.ndarray = 0.0) -> np.ndarray:
        """World position(s) ``(..., 2)`` at ``a`` with ``lateral`` shift."""
        base, direction, left, (b0, b1, d0, d1, l0, l1) = self._frame
        if isinstance(a, float) and isinstance(lateral, float):  # one pose per substep: the same float64 ops
            return np.array([b0 + a * d0 + lateral * l0, b1 + a * d1 + lateral * l1])
        a, lateral = np.asarray(a, dtype=np.float64), np.asarray(lateral, dtype=np.float64)
        return base + a[..., None] * direction + lateral[..., None] * left


def _axes(quads: np.ndarray) -> np.ndarray:
    """The two edge normals of each rectangle ``(K, 4, 2)``: ``(K, 2, 2)``."""
    e = quads[:, [1, 2]] - quads[:, [0, 1]]
    return np.stack([-e[..., 1], e[..., 0]], axis=-1)


def boxes_overlap(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Whether rectangles ``a`` ``(N, 4, 2)`` and ``b`` ``(M, 4, 2)`` overlap, for every pair: ``(N, M)``.

    The separating-axis test on the four edge normals, as highway-env's
    ``utils.are_polygons_intersecting`` (touching counts as overlap here: conservative).
    """
    ax = _axes(a)
    own = np.einsum("nvd,nkd->nkv", a, ax)  # (N, 2, 4)
    other = np.einsum("mvd,nkd->nmkv", b, ax)  # (N, M, 2, 4)
    sep = (own.max(-1)[:, None] < other.min(-1)) | (other.max(-1) < own.min(-1)[:, None])
    out = ~sep.any(-1)
    ax = _axes(b)
    own = np.einsum("mvd,mkd->mkv", b, ax)  # (M, 2, 4)
    other = np.einsum("nvd,mkd->nmkv", a, ax)  # (N, M, 2, 4)
    sep = (other.max(-1) < own.min(-1)[None]) | (own.max(-1)[None] < other.min(-1))
    return out & ~sep.any(-1)


def _interval(mask: np.ndarray, values: np.ndarray) -> tuple[float, float] | None:
    if not mask.any():
        return None
    idx = np.flatnonzero(mask)
    return float(values[idx[0]]), float(values[idx[-1]])


def conflict_zones(
    route: Route, s_ref: float, s_end: float, line: AdoLine, a_range: tuple[float, float], margin: float
) -> tuple[tuple[float, float], tuple[float, float]] | None:
    """Where the ego's and the ado's boxes can overlap, each in its own coordinate.

    Args:
        route: the ego's route; ``s_ref``: its reference point's arc length; ``s_end``: where it leaves (success).
        line: the ado's lane (unshifted); ``a_range``: the stretch of it the ado can drive.
        margin: added at both ends of both intervals [m] (the substep travel of the faster car).

    Returns:
        ``((z_lo, z_hi), (w_lo, w_hi))``: ego distances past ``s_ref`` and ado ``a`` over
        which its box meets the other's swept corridor, or ``None`` if the paths never meet.
    """
    s = np.arange(0.0, s_end + SAMPLE_M, 0.25)
    xy, heading = route.pose(s)
    ego_boxes = np.array([box_corners(p, h, CAR_LENGTH, CAR_WIDTH) for p, h in zip(xy, heading, strict=True)])
    a = np.arange(a_range[0], a_range[1], 0.25)
    ado_xy = line.position(a)
    ado_boxes = np.array([box_corners(p, line.path.heading, CAR_LENGTH, CAR_WIDTH) for p in ado_xy])
    hit = boxes_overlap(ego_boxes, ado_boxes)  # (S, A)
    ego = _interval(hit.any(axis=1), s - s_ref)
    ado = _interval(hit.any(axis=0), a)
    if ego is None or ado is None:
        return None
    return (ego[0] - margin, ego[1] + margin), (ado[0] - margin, ado[1] + margin)


KINDS: tuple[str, ...] = ("crossing", "lead", "head_on")
"""How the ado meets the ego: it crosses or joins the ego's route (``crossing``: also a
left turn across oncoming traffic, or a merge), drives ahead of the ego in its lane
(``lead``), or comes down the ego's lane towards it (``head_on``)."""


@dataclass(frozen=True)
class Geometry:
    """Where the ego and the ado drive in one scenario config, and where they conflict.

    Attributes:
        kind: one of :data:`KINDS`.
        route: the ego's route; ``s_ref``: arc length of its reference point ``reference``
            (the ego's observed distance is measured to it): where its centreline meets the
            ado's (``crossing``), or its point nearest the intersection centre.
        straight: the ego drives straight on (highway-env's own integration of the ego is used then).
        line: the ado's lane, unshifted; ``a`` along it is measured from ``reference``.
        ego_zone, ado_zone: :func:`conflict_zones` (``crossing`` only; ``None`` otherwise).
        ado_lanes: the highway-env lane indices the ado drives (its approach's straight
            route, or the through lane of a left-turn pocket, :func:`pocket_lanes`).
        pocket: the ado's approach has a left-turn pocket (:func:`pocket_network`).
    """

    kind: str
    route: Route
    s_ref: float
    reference: np.ndarray
    straight: bool
    line: AdoLine
    ego_zone: tuple[float, float] | None
    ado_zone: tuple[float, float] | None
    ado_lanes: tuple[tuple[str, str, int], ...] = ()
    pocket: bool = False


def _key(cfg: dict) -> tuple:
    return (
        cfg["ego_approach"],
        cfg["ego_turn"],
        cfg["ado_approach"],
        float(cfg["ado_lane_offset"]),
        float(cfg["success_distance"]),
        float(max(cfg["ego_speed_range"][1], cfg["ado_speed_range"][1]) / cfg["simulation_frequency"]),
        float(cfg["sensor_range"]),
        bool(cfg["ado_turn_pocket"]),
    )


def geometry(cfg: dict) -> Geometry:
    """The :class:`Geometry` of a complete family config (cached per geometry-relevant keys).

    Raises:
        ValueError: the ado's lane never meets the ego's route (the config check turns it into a ConfigError).
    """
    return _geometry(_key(cfg))


@cache
def _geometry(key: tuple) -> Geometry:
    from nearaccident.scenario import CAR_HALF_EXTENT, crossing_point

    ego_approach, turn, ado_approach, offset, success, margin, sensor, pocket = key
    route = Route.from_approach(ego_approach, turn)
    ego_path, ado_lane = StraightPath.from_approach(ego_approach), ado_path(ado_approach, pocket)
    ego_k, ado_k = APPROACHES[ego_approach], APPROACHES[ado_approach]
    straight = turn == "straight"
    if pocket and (ego_k == ado_k or offset != 0.0):
        raise ValueError(
            f"ado_turn_pocket puts the ado on a through lane beside a left-turn pocket of its own approach: it needs "
            f"an ado that crosses or meets the ego's route (ado_approach other than ego_approach {ego_approach!r}, "
            f"ado_lane_offset 0, got {offset})"
        )
    lanes = tuple(pocket_lanes(ado_approach) if pocket else ado_lane.route)
    if straight and (ego_k - ado_k) % 2 == 1 and offset == 0.0:
        # The seed's crossing: perpendicular straight paths, the zone is +-R (3.5 m + one substep) on both.
        ref = crossing_point(ego_path, ado_lane)
        r = CAR_HALF_EXTENT + margin
        s_ref = route.locate(ref)
        line = AdoLine(ado_lane, ref)
        return Geometry("crossing", route, s_ref, ref, True, line, (-r, r), (-r, r), lanes, pocket)
    if (
        straight
        and (ego_k == ado_k or ((ego_k - ado_k) % 4 == 2 and abs(offset - 4.0) < 1e-9))
        and (ego_k == ado_k and offset == 0.0 or ego_k != ado_k)
    ):
        kind = "lead" if ego_k == ado_k else "head_on"
        s_ref = route.locate(np.zeros(2))
        ref = route.pose(s_ref)[0]
        return Geometry(kind, route, s_ref, ref, True, AdoLine(ado_lane, ref), None, None, lanes, pocket)
    if ego_k == ado_k or offset != 0.0:
        raise ValueError(
            f"an ado from {ado_approach!r} with lane offset {offset} m never meets an ego from {ego_approach!r} "
            f"turning {turn!r}: a lead ado shares the ego's approach (offset 0, ego straight); a wrong-way ado comes "
            "from the opposite approach with ado_lane_offset 4 (ego straight)"
        )
    # The first point of the ego's route on the ado's lane centreline.
    line0 = AdoLine(ado_lane, np.zeros(2))
    dist = np.abs((route.xy - line0.position(0.0)) @ line0.left)
    on = np.flatnonzero(dist < 0.05)
    if on.size == 0:
        raise ValueError(
            f"the ado's lane from {ado_approach!r} never meets the route of an ego from {ego_approach!r} "
            f"turning {turn!r}; pick an ado whose lane the ego's route crosses or joins"
        )
    s_ref = float(route.s[on[0]])
    ref = route.pose(s_ref)[0]
    line = AdoLine(ado_lane, ref)
    zones = conflict_zones(route, s_ref, s_ref + success, line, (-sensor, success + CAR_LENGTH + 5.0), margin)
    if zones is None:
        raise ValueError(f"the ado from {ado_approach!r} never meets the ego's route")
    return Geometry("crossing", route, s_ref, ref, False, line, zones[0], zones[1], lanes, pocket)
