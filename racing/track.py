"""Track geometry: a closed centreline plus widths, and everything derived from it.

A track is data (``racing/tracks/<name>.json``): the centreline points, the half
width of the asphalt, wall margins, the pit lane, the inner walls, the buildings and
the number of checkpoints. :func:`load_track` derives the rest in SI units (m, rad):
the outer border, the inner border, the infield polygon, the checkpoints (the start
line is checkpoint 0), the pit slots and the starting grid.

Frames. The track runs counter-clockwise. ``s`` is the arc length along the
centreline from the start line [m]; the lateral offset is positive to the left of
the driving direction, i.e. towards the infield. The infield is the region inside
the asphalt's inner edge.

:func:`turtle_centreline` turns a track's ``recipe`` (turtle commands) into its
``centreline``; ``python -m racing.track --rebuild NAME`` rewrites a track file's
centreline from its recipe (``--check`` only compares). A track knows no physics:
its walls are labelled with :class:`Wall`, which :mod:`racing.physics` maps to
collision types.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from enum import IntEnum
from pathlib import Path
from typing import Any

import numpy as np
from numba import njit

from benchmarks.errors import ConfigError, DataFileError, brief
from racing.catalogue import TRACKS, TRACKS_DIR

CENTRELINE_DECIMALS = 4
"""A track file's centreline is its recipe's points rounded to this many decimals [m]."""

_TRACK_KEYS = {
    "name",
    "description",
    "recipe",
    "centreline",
    "half_width",
    "outer_margin",
    "inner_margin",
    "inner_border",
    "pit",
    "buildings",
    "checkpoints",
    "grid",
    "lap_time_ref",
    "speed_ref",
}


class Wall(IntEnum):
    """What a static segment of a track is (:meth:`Track.static_segments`)."""

    OUTER_BORDER = 0
    INNER_BORDER = 1
    BUILDING = 2


@dataclass(frozen=True)
class Checkpoint:
    """A trigger zone across the track: a thin box with a forward direction.

    Attributes:
        index: 0 is the start/finish line; the others follow in driving order.
        s: arc length of its centre along the centreline [m].
        centre: centre of the box, shape (2,) [m].
        forward: unit driving direction through it, shape (2,).
        half_span: half its extent across the track [m].
        depth: its extent along ``forward`` [m].
    """

    index: int
    s: float
    centre: np.ndarray
    forward: np.ndarray
    half_span: float
    depth: float

    def corners(self) -> np.ndarray:
        """The box's four corners, shape (4, 2), counter-clockwise."""
        f = self.forward
        n = np.array([-f[1], f[0]])
        d, w = self.depth / 2.0, self.half_span
        return np.array([self.centre + sx * d * f + sy * w * n for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))])


@dataclass(frozen=True)
class Building:
    """A static box in the infield: centre [m], size (length, width) [m], angle [rad]."""

    centre: np.ndarray
    size: np.ndarray
    angle: float

    def corners(self) -> np.ndarray:
        """The four corners, shape (4, 2), counter-clockwise."""
        c, s = math.cos(self.angle), math.sin(self.angle)
        hx, hy = self.size / 2.0
        local = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
        return self.centre + local @ np.array([[c, s], [-s, c]])


@dataclass(frozen=True)
class Track:
    """A loaded track. All lengths in metres, angles in radians.

    Attributes:
        name: e.g. ``"oval"``.
        centreline: closed loop of points, shape (M, 2); the last point connects to
            the first. Point 0 is on the start line.
        half_width: half width of the asphalt at each point, shape (M,).
        s: arc length at each point, shape (M,); ``s[0] == 0``.
        length: lap length [m].
        headings: unwrapped tangent direction of each centreline segment, shape (M,).
        outer_border: closed polyline of the outer wall, shape (M, 2).
        inner_borders: open polylines of the inner walls, each shape (K, 2).
        infield: closed polygon of the asphalt's inner edge, shape (M, 2).
        buildings: static boxes in the infield.
        checkpoints: trigger zones in driving order; ``checkpoints[0]`` is the start line.
        pit_zone: quadrilaterals covering the pit lane, each shape (4, 2).
        pit_slots: one reset pose (x, y, heading) per car, shape (P, 3).
        grid_slots: starting poses (x, y, heading), shape (G, 3), nearest the line first.
        lap_time_ref: reference lap time of the lap reward [s].
        speed_ref: reference speed of the checkpoint reward [m/s].
    """

    name: str
    centreline: np.ndarray
    half_width: np.ndarray
    s: np.ndarray
    length: float
    headings: np.ndarray
    outer_border: np.ndarray
    inner_borders: tuple[np.ndarray, ...]
    infield: np.ndarray
    buildings: tuple[Building, ...]
    checkpoints: tuple[Checkpoint, ...]
    pit_zone: tuple[np.ndarray, ...]
    pit_slots: np.ndarray
    grid_slots: np.ndarray
    lap_time_ref: float
    speed_ref: float
    description: str = ""
    _cache: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)

    # ------------------------------------------------------------------ lookups
    def pose_at(self, s: float, lateral: float = 0.0) -> np.ndarray:
        """(x, y, heading) at arc length ``s`` and ``lateral`` offset (left positive)."""
        s = float(s) % self.length
        i = int(np.searchsorted(self.s, s, side="right") - 1)
        j = (i + 1) % len(self.centreline)
        seg_len = (self.s[j] if j else self.length) - self.s[i]
        t = (s - self.s[i]) / seg_len
        a, b = self.centreline[i], self.centreline[j]
        tangent = (b - a) / np.linalg.norm(b - a)
        normal = np.array([-tangent[1], tangent[0]])
        p = a + t * (b - a) + lateral * normal
        return np.array([p[0], p[1], math.atan2(tangent[1], tangent[0])])

    def static_segments(self) -> tuple[np.ndarray, np.ndarray]:
        """Every wall and building edge as segments, for the lidar.

        Returns:
            ``(segments, kinds)``: shape (S, 4) rows ``x0, y0, x1, y1`` [m], and the
            :class:`Wall` value of each (outer border, inner border or building).
            Trigger zones are never included.
        """
        if "segments" not in self._cache:
            rows, kinds = [], []
            outer = self.outer_border
            for k in range(len(outer)):
                rows.append((*outer[k], *outer[(k + 1) % len(outer)]))
                kinds.append(Wall.OUTER_BORDER)
            for line in self.inner_borders:
                for k in range(len(line) - 1):
                    rows.append((*line[k], *line[k + 1]))
                    kinds.append(Wall.INNER_BORDER)
            for b in self.buildings:
                c = b.corners()
                for k in range(4):
                    rows.append((*c[k], *c[(k + 1) % 4]))
                    kinds.append(Wall.BUILDING)
            self._cache["segments"] = (np.asarray(rows, dtype=np.float64), np.asarray(kinds, dtype=np.int64))
        return self._cache["segments"]

    def heading_nodes(self) -> tuple[np.ndarray, float]:
        """The nodes of :meth:`smooth_heading`: each segment's midpoint arc length [m], and the heading turned in one lap [rad]."""
        if "heading_nodes" not in self._cache:
            seg = np.diff(np.append(self.s, self.length))
            h = self.headings
            total = (h[-1] - h[0]) + ((h[0] + 2 * math.pi - h[-1] + math.pi) % (2 * math.pi) - math.pi)
            self._cache["heading_nodes"] = (self.s + seg / 2, float(total))
        return self._cache["heading_nodes"]

    def smooth_heading(self, s: np.ndarray) -> np.ndarray:
        """Centreline heading [rad] at arc lengths ``s`` (any real, continued round the laps).

        Unlike :attr:`headings` (one per segment, stepping at the vertices), it is
        interpolated linearly between the segments' midpoints: continuous in ``s``.
        It is unwrapped and grows by the lap's turn (2 pi: the track runs
        counter-clockwise) per lap. See :func:`smooth_heading_at`.
        """
        s_mid, total = self.heading_nodes()
        return smooth_heading_at(s_mid, self.headings, self.length, total, np.ascontiguousarray(s, dtype=np.float64))

    def project(self, points: np.ndarray) -> np.ndarray:
        """Project points onto the centreline.

        Args:
            points: shape (N, 2) [m].

        Returns:
            Shape (N, 4): ``s`` [m], lateral offset [m] (left positive), tangent
            heading [rad] and half width [m] at the projection.
        """
        return project_points(
            np.ascontiguousarray(points, dtype=np.float64),
            self.centreline,
            self.s,
            self.length,
            self.headings,
            self.half_width,
        )


@njit(cache=True)
def project_points(points, centreline, s_at, length, headings, half_width):  # noqa: ANN001, ANN201
    """:meth:`Track.project` of ``points`` (shape (N, 2), contiguous), compiled: for callers in numba."""
    m = centreline.shape[0]
    out = np.empty((points.shape[0], 4))
    for n in range(points.shape[0]):
        px, py = points[n, 0], points[n, 1]
        best = 1e300
        for i in range(m):
            j = i + 1 if i + 1 < m else 0
            ax, ay = centreline[i, 0], centreline[i, 1]
            ex, ey = centreline[j, 0] - ax, centreline[j, 1] - ay
            ll = ex * ex + ey * ey
            t = ((px - ax) * ex + (py - ay) * ey) / ll
            t = min(max(t, 0.0), 1.0)
            qx, qy = ax + t * ex - px, ay + t * ey - py
            d2 = qx * qx + qy * qy
            if d2 < best:
                best = d2
                seg_len = math.sqrt(ll)
                lat = (ex * (py - ay) - ey * (px - ax)) / seg_len
                s = s_at[i] + t * seg_len
                out[n, 0] = s - length if s >= length else s
                out[n, 1] = lat
                out[n, 2] = headings[i]
                out[n, 3] = half_width[i] + t * (half_width[j] - half_width[i])
    return out


@njit(cache=True)
def heading_at(s_at, headings, length, s):  # noqa: ANN001, ANN201
    """Centreline heading at arc lengths ``s`` (unwrapped, continued past the line)."""
    m = s_at.shape[0]
    turn = headings[m - 1] - headings[0]
    # One lap turns by 2 pi (counter-clockwise); the last segment closes the loop.
    total = turn + ((headings[0] + 2 * math.pi - headings[m - 1] + math.pi) % (2 * math.pi) - math.pi)
    out = np.empty(s.shape[0])
    for n in range(s.shape[0]):
        laps = math.floor(s[n] / length)
        r = s[n] - laps * length
        lo, hi = 0, m - 1
        while lo < hi:  # last index with s_at <= r
            mid = (lo + hi + 1) // 2
            if s_at[mid] <= r:
                lo = mid
            else:
                hi = mid - 1
        out[n] = headings[lo] + laps * total
    return out


@njit(cache=True)
def smooth_heading_at(s_mid, headings, length, total, s):  # noqa: ANN001, ANN201
    """Centreline heading at arc lengths ``s``, linear between segment midpoints (unwrapped, continued past the line).

    ``s_mid`` and ``total`` are :meth:`Track.heading_nodes`.
    """
    m = s_mid.shape[0]
    out = np.empty(s.shape[0])
    for n in range(s.shape[0]):
        laps = math.floor(s[n] / length)
        r = s[n] - laps * length
        if r < s_mid[0]:  # between the last segment's midpoint (a lap earlier) and the first's
            s0, h0, s1, h1 = s_mid[m - 1] - length, headings[m - 1] - total, s_mid[0], headings[0]
        elif r >= s_mid[m - 1]:
            s0, h0, s1, h1 = s_mid[m - 1], headings[m - 1], s_mid[0] + length, headings[0] + total
        else:
            lo, hi = 0, m - 1
            while lo < hi - 1:  # s_mid[lo] <= r < s_mid[hi]
                mid = (lo + hi) // 2
                if s_mid[mid] <= r:
                    lo = mid
                else:
                    hi = mid
            s0, h0, s1, h1 = s_mid[lo], headings[lo], s_mid[hi], headings[hi]
        out[n] = h0 + (h1 - h0) * (r - s0) / (s1 - s0) + laps * total
    return out


# --------------------------------------------------------------------- building
def _offset(points: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """Offset a closed polyline to the left by ``offsets`` (mitred at the vertices)."""
    prev_pts = np.roll(points, 1, axis=0)
    next_pts = np.roll(points, -1, axis=0)
    t_in = points - prev_pts
    t_out = next_pts - points
    t_in /= np.linalg.norm(t_in, axis=1, keepdims=True)
    t_out /= np.linalg.norm(t_out, axis=1, keepdims=True)
    n_in = np.stack([-t_in[:, 1], t_in[:, 0]], axis=1)
    n_out = np.stack([-t_out[:, 1], t_out[:, 0]], axis=1)
    bis = n_in + n_out
    bis /= np.linalg.norm(bis, axis=1, keepdims=True)
    cos_half = np.sum(bis * n_out, axis=1)
    return points + bis * (offsets / cos_half)[:, None]


def _ramp(s: np.ndarray, length: float, start: float, end: float, ramp: float) -> np.ndarray:
    """1 inside [start, end] (arc lengths, may be negative = before the line), ramping over ``ramp``."""
    s = np.where(s > length / 2, s - length, s)  # signed: negative is before the line
    up = np.clip((s - (start - ramp)) / ramp, 0.0, 1.0)
    down = np.clip(((end + ramp) - s) / ramp, 0.0, 1.0)
    return np.minimum(up, down)


def _in_ranges(s: np.ndarray, ranges: list[list[float]]) -> np.ndarray:
    inside = np.zeros(len(s), dtype=bool)
    for lo, hi in ranges:
        inside |= (s >= lo) & (s <= hi)
    return inside


def track_file(name_or_path: str | Path) -> Path:
    """The JSON file of a shipped track's name (see :data:`racing.catalogue.TRACKS`) or of a path.

    Raises:
        ConfigError: neither a shipped track nor a ``.json`` path (a loaded :class:`Track` has no file).
    """
    if isinstance(name_or_path, Track):
        raise ConfigError(
            f"track {name_or_path.name!r} is a loaded Track, not a file; write it as one "
            "(racing.trackgen.write_track, or python -m racing.trackgen) to use it where a file is needed"
        )
    if isinstance(name_or_path, Path) or str(name_or_path).endswith(".json"):
        return Path(name_or_path)
    if name_or_path in TRACKS:
        return TRACKS_DIR / f"{name_or_path}.json"
    raise ConfigError(f"unknown track {name_or_path!r}; shipped tracks: {list(TRACKS)}, or pass a path to a .json file")


def load_track(name_or_path: str | Path | Track) -> Track:
    """Load a shipped track by name (e.g. ``"oval"``) or a JSON file by path; a :class:`Track` is returned as is.

    Raises:
        ConfigError: unknown track name; :class:`benchmarks.errors.DataFileError` (a
            ``ConfigError``) for a missing or unreadable file or a bad field
            (:func:`check_track_data`).
    """
    if isinstance(name_or_path, Track):
        return name_or_path
    path = track_file(name_or_path)
    if not path.is_file():
        raise DataFileError(
            f"track file {str(path)!r} does not exist; pass a shipped track's name ({', '.join(TRACKS)}) "
            "or the path of a track .json file (python -m racing.trackgen writes one)"
        )
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise DataFileError(f"track file {path} is not valid JSON ({exc}); fix the file or regenerate it") from exc
    check_track_data(data, f"track file {path}")
    return build_track(data)


_REQUIRED_TRACK_KEYS = sorted(_TRACK_KEYS - {"description", "recipe"})
_PIT_KEYS = {"from_s", "to_s", "ramp", "width", "slots", "first_slot_s", "slot_spacing"}
_GRID_KEYS = {"slots", "first_s", "spacing", "lateral"}
_BUILDING_KEYS = {"centre", "size", "angle"}


def _number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _segments_cross(pts: np.ndarray) -> tuple[int, int] | None:
    """The first pair of edges of the closed polyline ``pts`` that cross properly, if any.

    Edge ``i`` runs from point ``i`` to point ``i + 1`` (the last one back to point 0).
    Edges sharing a point (neighbours) never count: their shared end lies on both.
    """
    a, d = pts, np.roll(pts, -1, axis=0) - pts
    # side[i, j]: the sign of point j relative to edge i's line (0 on it)
    side_a = np.sign(d[:, None, 0] * (a[None, :, 1] - a[:, None, 1]) - d[:, None, 1] * (a[None, :, 0] - a[:, None, 0]))
    side_b = np.roll(side_a, -1, axis=1)  # point j + 1 is edge j's end
    straddles = side_a * side_b < 0  # edge j's ends lie on both sides of edge i's line
    i, j = np.nonzero(np.triu(straddles & straddles.T, k=1))
    return (int(i[0]), int(j[0])) if len(i) else None


def check_track_data(data: Any, where: str = "track data") -> None:
    """Refuse track data (a parsed track file) that :func:`build_track` would choke on or race wrongly.

    Checks every key's presence and type, finiteness (no NaN or inf), signs (widths,
    margins, spacings and references > 0 or >= 0), the centreline's shape (at least 3
    points, no zero-length edge, counter-clockwise, not crossing itself) and the
    sub-objects ``pit``, ``grid`` and ``buildings``.

    Args:
        data: the parsed JSON.
        where: how the message names the data, e.g. ``"track file racing/tracks/oval.json"``.

    Raises:
        DataFileError: one line naming ``where``, the field, the value, what was expected and the fix.
    """

    def bad(field: str, value: Any, expected: str, fix: str = "fix the file") -> DataFileError:
        return DataFileError(f"{where}: {field} = {brief(value)}; expected {expected}; {fix}")

    if not isinstance(data, dict):
        raise bad("the top level", data, "a JSON object with keys " + ", ".join(_REQUIRED_TRACK_KEYS))
    unknown = sorted(set(data) - _TRACK_KEYS)
    if unknown:
        raise DataFileError(
            f"{where}: unknown track key(s) {unknown}; allowed keys: {sorted(_TRACK_KEYS)}; remove or rename them"
        )
    missing = [k for k in _REQUIRED_TRACK_KEYS if k not in data]
    if missing:
        raise DataFileError(
            f"{where}: missing key(s) {missing}; a track file needs {_REQUIRED_TRACK_KEYS} "
            "(see racing/tracks/oval.json); add them"
        )
    if not isinstance(data["name"], str) or not data["name"]:
        raise bad("name", data["name"], "a non-empty string")
    if not isinstance(data.get("description", ""), str):
        raise bad("description", data["description"], "a string")
    if "recipe" in data and not (
        isinstance(data["recipe"], list) and all(isinstance(c, list) and c for c in data["recipe"])
    ):
        raise bad("recipe", data["recipe"], 'a list of turtle commands such as ["S", 40] or ["A", 45, 180]')

    pts = data["centreline"]
    points_fix = "give the loop's points in order (or rebuild them: python -m racing.track --rebuild PATH)"
    if not isinstance(pts, list) or len(pts) < 3:
        size = f"{len(pts)} point(s)" if isinstance(pts, list) else type(pts).__name__
        raise bad("centreline", pts, f"a closed loop of at least 3 [x, y] points [m], got {size}", points_fix)
    for k, p in enumerate(pts):
        if not (isinstance(p, list) and len(p) == 2 and all(map(_number, p))):
            raise bad(f"centreline[{k}]", p, "an [x, y] pair of finite numbers [m]", points_fix)
    xy = np.asarray(pts, dtype=np.float64)
    seg_len = np.linalg.norm(np.roll(xy, -1, axis=0) - xy, axis=1)
    if (seg_len < 1e-9).any():
        k = int(np.argmax(seg_len < 1e-9))
        raise bad(
            f"centreline[{k}]",
            pts[k],
            f"a point distinct from the next one (centreline[{(k + 1) % len(pts)}] is the same)",
            "remove the duplicate (the loop closes by itself: do not repeat the first point at the end)",
        )
    area = 0.5 * float(np.sum(xy[:, 0] * np.roll(xy[:, 1], -1) - np.roll(xy[:, 0], -1) * xy[:, 1]))
    if area <= 0:
        raise bad(
            "centreline",
            pts,
            f"a counter-clockwise loop enclosing an area, got signed area {area:.3g} m^2",
            "reverse the points' order" if area < 0 else points_fix,
        )
    crossing = _segments_cross(xy)
    if crossing is not None:
        i, j = crossing
        raise bad(
            "centreline",
            pts,
            f"a simple loop, but edge {i}-{(i + 1) % len(pts)} crosses edge {j}-{(j + 1) % len(pts)}",
            points_fix,
        )

    hw = data["half_width"]
    if isinstance(hw, list):
        if len(hw) != len(pts) or not all(_number(w) and w > 0 for w in hw):
            raise bad("half_width", hw, f"a number > 0 [m] or a list of {len(pts)} numbers > 0, one per point")
    elif not (_number(hw) and hw > 0):
        raise bad("half_width", hw, "a finite number > 0 [m] (half the asphalt's width)")
    for key in ("outer_margin", "inner_margin"):
        if not (_number(data[key]) and data[key] >= 0):
            raise bad(key, data[key], "a finite number >= 0 [m]")
    for key in ("lap_time_ref", "speed_ref"):
        if not (_number(data[key]) and data[key] > 0):
            raise bad(key, data[key], f"a finite number > 0 [{'s' if key == 'lap_time_ref' else 'm/s'}]")
    n_cp = data["checkpoints"]
    if not (isinstance(n_cp, int) and not isinstance(n_cp, bool) and n_cp >= 2):
        raise bad("checkpoints", n_cp, "an integer >= 2 (the start line is checkpoint 0)")

    borders = data["inner_border"]
    if not isinstance(borders, list):
        raise bad("inner_border", borders, "a list of [from_s, to_s] arc-length ranges [m]")
    for k, r in enumerate(borders):
        if not (isinstance(r, list) and len(r) == 2 and all(map(_number, r)) and r[0] <= r[1]):
            raise bad(f"inner_border[{k}]", r, "a [from_s, to_s] pair of finite numbers with from_s <= to_s [m]")

    def sub(key: str, allowed: set[str], required: set[str]) -> dict[str, Any]:
        value = data[key]
        if not isinstance(value, dict):
            raise bad(key, value, f"an object with keys {sorted(required)}")
        extra = sorted(set(value) - allowed)
        if extra:
            raise bad(key, value, f"only the keys {sorted(allowed)}, got unknown {extra}", "remove or rename them")
        absent = sorted(required - set(value))
        if absent:
            raise bad(key, value, f"the keys {sorted(required)}, missing {absent}", "add them")
        return value

    def numbers(key: str, obj: dict[str, Any], positive: tuple[str, ...], finite: tuple[str, ...]) -> None:
        for k in positive:
            if k in obj and not (_number(obj[k]) and obj[k] > 0):
                raise bad(f"{key}.{k}", obj[k], "a finite number > 0 [m]")
        for k in finite:
            if not _number(obj[k]):
                raise bad(f"{key}.{k}", obj[k], "a finite number [m]")
        if not (isinstance(obj["slots"], int) and not isinstance(obj["slots"], bool) and obj["slots"] >= 1):
            raise bad(f"{key}.slots", obj["slots"], "an integer >= 1 (one per car)")

    pit = sub("pit", _PIT_KEYS, _PIT_KEYS - {"ramp"})
    numbers("pit", pit, ("width", "ramp", "slot_spacing"), ("from_s", "to_s", "first_slot_s"))
    if not pit["from_s"] < pit["to_s"]:
        raise bad("pit", pit, f"from_s < to_s (arc lengths [m]), got {pit['from_s']} >= {pit['to_s']}")
    grid = sub("grid", _GRID_KEYS, _GRID_KEYS)
    numbers("grid", grid, ("spacing",), ("first_s", "lateral"))

    buildings = data["buildings"]
    if not isinstance(buildings, list):
        raise bad("buildings", buildings, 'a list of {"centre": [x, y], "size": [length, width], "angle": deg}')
    for k, b in enumerate(buildings):
        field = f"buildings[{k}]"
        if not (isinstance(b, dict) and {"centre", "size"} <= set(b) <= _BUILDING_KEYS):
            raise bad(field, b, 'an object {"centre": [x, y], "size": [length, width]} with an optional "angle" [deg]')
        if not (isinstance(b["centre"], list) and len(b["centre"]) == 2 and all(map(_number, b["centre"]))):
            raise bad(f"{field}.centre", b["centre"], "an [x, y] pair of finite numbers [m]")
        if not (isinstance(b["size"], list) and len(b["size"]) == 2 and all(_number(v) and v > 0 for v in b["size"])):
            raise bad(f"{field}.size", b["size"], "a [length, width] pair of finite numbers > 0 [m]")
        if not _number(b.get("angle", 0.0)):
            raise bad(f"{field}.angle", b["angle"], "a finite number [deg]")


def build_track(data: dict[str, Any]) -> Track:
    """Derive a :class:`Track` from its data (the parsed JSON)."""
    pts = np.asarray(data["centreline"], dtype=np.float64)
    m = len(pts)
    seg = np.roll(pts, -1, axis=0) - pts
    seg_len = np.linalg.norm(seg, axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg_len)[:-1]])
    length = float(seg_len.sum())
    headings = np.unwrap(np.arctan2(seg[:, 1], seg[:, 0]))
    hw = np.broadcast_to(np.asarray(data["half_width"], dtype=np.float64), (m,)).copy()

    pit = data["pit"]
    pit_w = float(pit["width"])
    in_pit = _ramp(s, length, pit["from_s"], pit["to_s"], pit.get("ramp", 15.0))
    outer_margin = float(data["outer_margin"]) + pit_w * in_pit
    outer = _offset(pts, -(hw + outer_margin))
    infield = _offset(pts, hw)

    inner_margin = float(data["inner_margin"])
    inner_line = _offset(pts, hw + inner_margin)
    inner_borders = []
    for lo, hi in data["inner_border"]:
        idx = np.nonzero((s >= lo) & (s <= hi))[0]
        if len(idx) >= 2:
            inner_borders.append(inner_line[idx])

    track_stub = Track(
        name=data["name"],
        centreline=pts,
        half_width=hw,
        s=s,
        length=length,
        headings=headings,
        outer_border=outer,
        inner_borders=tuple(inner_borders),
        infield=infield,
        buildings=(),
        checkpoints=(),
        pit_zone=(),
        pit_slots=np.zeros((0, 3)),
        grid_slots=np.zeros((0, 3)),
        lap_time_ref=float(data["lap_time_ref"]),
        speed_ref=float(data["speed_ref"]),
    )
    n_cp = int(data["checkpoints"])
    depth = 1.0
    checkpoints = []
    for k in range(n_cp):
        sk = length * k / n_cp
        x, y, h = track_stub.pose_at(sk)
        i = int(np.searchsorted(s, sk, side="right") - 1)
        span_out = (
            hw[i]
            + float(data["outer_margin"])
            + pit_w * float(_ramp(np.array([sk]), length, pit["from_s"], pit["to_s"], pit.get("ramp", 15.0))[0])
        )
        span_in = hw[i]
        half_span = (span_out + span_in) / 2.0
        f = np.array([math.cos(h), math.sin(h)])
        n = np.array([-f[1], f[0]])
        centre = np.array([x, y]) + n * (span_in - span_out) / 2.0
        checkpoints.append(Checkpoint(k, sk, centre, f, half_span, depth))

    pit_slots, pit_zone = [], []
    lat_pit = -(float(hw[0]) + pit_w / 2.0)
    for k in range(int(pit["slots"])):
        sk = pit["first_slot_s"] + k * pit["slot_spacing"]
        pit_slots.append(track_stub.pose_at(sk, lat_pit))
    zs = np.arange(pit["from_s"], pit["to_s"], 10.0).tolist() + [pit["to_s"]]
    for a, b in zip(zs[:-1], zs[1:], strict=True):
        quad = []
        for sk, lat in ((a, -hw[0]), (b, -hw[0]), (b, -hw[0] - pit_w), (a, -hw[0] - pit_w)):
            quad.append(track_stub.pose_at(sk, lat)[:2])
        pit_zone.append(np.array(quad))

    grid = data["grid"]
    grid_slots = []
    for k in range(int(grid["slots"])):
        sk = -grid["first_s"] - k * grid["spacing"]
        lat = grid["lateral"] * (1 if k % 2 == 0 else -1)
        grid_slots.append(track_stub.pose_at(sk, lat))

    buildings = tuple(
        Building(np.asarray(b["centre"], float), np.asarray(b["size"], float), math.radians(b.get("angle", 0.0)))
        for b in data["buildings"]
    )
    return Track(
        name=data["name"],
        centreline=pts,
        half_width=hw,
        s=s,
        length=length,
        headings=headings,
        outer_border=outer,
        inner_borders=tuple(inner_borders),
        infield=infield,
        buildings=buildings,
        checkpoints=tuple(checkpoints),
        pit_zone=tuple(pit_zone),
        pit_slots=np.array(pit_slots),
        grid_slots=np.array(grid_slots),
        lap_time_ref=float(data["lap_time_ref"]),
        speed_ref=float(data["speed_ref"]),
        description=data.get("description", ""),
    )


def turtle_centreline(commands: list[list[Any]], arc_step_deg: float = 6.0) -> np.ndarray:
    """Build a centreline from turtle commands, starting at (0, 0) heading +x.

    Args:
        commands: ``["S", length]`` or ``["S", length, max_piece]`` for a straight
            (split into pieces of at most ``max_piece`` m), ``["A", radius, degrees]``
            for an arc (positive turns left).
        arc_step_deg: angular resolution of arcs.

    Returns:
        The points, shape (M, 2); the closing point (back at the start) is dropped.
    """
    pts = [np.zeros(2)]
    h = 0.0
    p = np.zeros(2)
    for c in commands:
        if c[0] == "S":
            a = p.copy()
            p = p + c[1] * np.array([math.cos(h), math.sin(h)])
            n = int(math.ceil(c[1] / c[2])) if len(c) > 2 else 1
            pts.extend(a + (p - a) * k / n for k in range(1, n + 1))
        else:
            r, ang = float(c[1]), math.radians(c[2])
            sgn = 1.0 if ang > 0 else -1.0
            n = max(2, int(math.ceil(abs(c[2]) / arc_step_deg)))
            centre = p + sgn * r * np.array([-math.sin(h), math.cos(h)])
            for k in range(1, n + 1):
                hh = h + ang * k / n
                pts.append(centre - sgn * r * np.array([-math.sin(hh), math.cos(hh)]))
            p = pts[-1]
            h += ang
    out = np.array(pts)
    if np.linalg.norm(out[-1] - out[0]) < 1e-6:
        out = out[:-1]
    return out


def centreline_from_recipe(recipe: list[list[Any]]) -> list[list[float]]:
    """A track file's ``centreline`` from its ``recipe``: :func:`turtle_centreline`, rounded."""
    return np.round(turtle_centreline(recipe), CENTRELINE_DECIMALS).tolist()


def dumps_track(data: dict[str, Any]) -> str:
    """A track's data as the text of its file (compact JSON, one point or command a line)."""
    return json.dumps(data, separators=(",", ":")).replace("],[", "],\n[")


def rebuild(name_or_path: str | Path, check: bool = False) -> bool:
    """Set a track file's ``centreline`` to what its ``recipe`` gives.

    Args:
        name_or_path: a shipped track's name or a path to a track file.
        check: only compare; write nothing.

    Returns:
        Whether the file already matched its recipe.
    """
    path = track_file(name_or_path)
    text = path.read_text()
    data = json.loads(text)
    data["centreline"] = centreline_from_recipe(data["recipe"])
    new = dumps_track(data)
    if new != text and not check:
        path.write_text(new)
    return new == text


def main(argv: list[str] | None = None) -> int:
    """``python -m racing.track --rebuild NAME|PATH ... [--check]``: centrelines from recipes."""
    import argparse

    p = argparse.ArgumentParser(
        prog="python -m racing.track", description="Rewrite a track file's centreline from its recipe."
    )
    p.add_argument(
        "--rebuild", nargs="+", metavar="TRACK", required=True, help="track names or paths to track JSON files"
    )
    p.add_argument("--check", action="store_true", help="only report files whose centreline differs from their recipe")
    a = p.parse_args(argv)
    stale = [t for t in a.rebuild if not rebuild(t, check=a.check)]
    for t in stale:
        print(f"{t}: centreline {'differs from' if a.check else 'rebuilt from'} its recipe")
    return 1 if (a.check and stale) else 0


if __name__ == "__main__":
    raise SystemExit(main())
