"""Procedural tracks: :func:`generate_track` draws a closed circuit from a seed.

A generated track is the same data as a shipped one (``racing/tracks/*.json``): a
turtle ``recipe`` of straights and arcs, the centreline it gives, the shipped
tracks' width, margins, pit lane, starting grid and checkpoint spacing, inner walls
along the left-hand bends and buildings in the infield. :func:`track_data` returns
that data (``python -m racing.trackgen --seed 7 --out t.json`` writes it as a track
file), :func:`generate_track` the loaded :class:`racing.track.Track`.

How a track is drawn (``np.random.default_rng(seed)``, nothing else is random):

1. ``n`` corners at increasing angles round a centre, at random distances from it:
   a star-shaped, hence simple, counter-clockwise polygon (Gymnasium's CarRacing
   draws its checkpoints the same way).
2. Each corner is rounded by an arc tangent to both edges, with a radius drawn
   log-uniformly in ``[min_radius, max_radius]``: the centreline is straights and
   arcs, so its curvature never exceeds ``1 / min_radius``, and it closes exactly.
3. The polygon is scaled so the lap has a length drawn in
   ``[min_length, max_length]``; its longest edge becomes the start/finish straight,
   long enough for the pit lane and the grid before the line.
4. The draw is rejected and redrawn (from the same generator) when a straight would
   be negative, a corner turns more than ``max_turn_deg``, two parts of the track
   come closer than ``separation``, or any border (outer wall, infield edge, inner
   walls) crosses itself or another. So every returned track passes
   :func:`border_crossings` with 0.

Parameters (keyword arguments of :func:`generate_track`, fields of :class:`TrackParams`):

| parameter | default | meaning |
|---|---|---|
| min_length, max_length | 600, 1500 | lap length range [m] |
| min_radius, max_radius | 18, 60 | corner radius range of the centreline [m] |
| max_turn_deg | 135 | largest heading change of one corner [deg] |
| separation | 32 | least distance between centreline points more than 120 m apart along the track [m] |
| buildings | 3 | buildings to place in the infield (fewer if they do not fit; 0 for none) |
| half_width | 7 | half width of the asphalt [m] (the shipped tracks') |

Everything else (margins, pit lane, grid, checkpoint spacing, reward references)
is the shipped tracks' (:data:`FIXED`).
"""

from __future__ import annotations

import argparse
import math
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path
from typing import Any

import numpy as np
from numba import njit

from benchmarks.errors import ConfigError
from racing.track import CENTRELINE_DECIMALS, Building, Track, build_track, dumps_track, turtle_centreline

FIXED: dict[str, Any] = {
    "outer_margin": 1.0,
    "inner_margin": 3.0,
    "pit": {
        "from_s": -95.0,
        "to_s": -25.0,
        "ramp": 10.0,
        "width": 5.0,
        "slots": 5,
        "first_slot_s": -88.0,
        "slot_spacing": 13.0,
    },
    "grid": {"slots": 5, "first_s": 8.0, "spacing": 7.0, "lateral": 3.0},
    "speed_ref": 20.0,
}
"""The parts every generated track shares with the shipped ones (racing/tracks/oval.json)."""

STRAIGHT_BEFORE_LINE = 115.0
"""[m] of straight before the start line: the pit lane (95 m, plus its 10 m entry ramp) and the grid."""
STRAIGHT_AFTER_LINE = 20.0
"""[m] of straight after the start line, at least."""
CHECKPOINT_SPACING = 30.0
"""[m] between checkpoints (the oval has 20 over 563 m, the circuit 32 over 955 m)."""
LAP_SPEED_REF = 19.0
"""[m/s] the lap reward's reference lap time is the length over this (oval 563 m / 30 s, circuit 955 m / 50 s)."""
PIECE = 25.0
"""[m] longest straight piece of the centreline (the shipped tracks' 20-25 m)."""
MAX_ATTEMPTS = 400

SHAPES: tuple[str, ...] = ("basic", "full")
"""The shape sets of :func:`generate_track`: ``basic`` (``racing/Procedural-v1``), ``full`` (``racing/Procedural-v2``)."""
FEATURES: tuple[str, ...] = ("chicane", "hairpin", "double_hairpin")
"""What ``shapes="full"`` cuts into a basic track's straights (:func:`_feature`)."""
HAIRPIN_RADIUS = (16.0, 20.0)
"""[m] centreline radius range of the full set's hairpins: from the circuit's tightest, 16 m
(the walls allow 15: half_width + inner_margin + 5), where the heuristic still finishes."""
FEATURE_ENTRY_RADIUS = (25.0, 40.0)
"""[m] radius range of the turns into and out of a hairpin feature (the circuit's are 30-40 m)."""
FULL_CORNER_SPACING = (110.0, 220.0)
"""[m] of lap per polygon corner of a full track's base: fewer, longer straights to cut features into."""
FULL_FEATURE_LENGTH = 300.0
"""[m] a full track's base polygon is drawn this much shorter than ``max_length``: room for its features."""
FULL_SEPARATION = 30.0
"""[m] ``separation`` of a full track (at most): the legs of a 16 m hairpin run 32 m apart."""
MAX_FEATURES = 3
FEATURE_MARGIN = 20.0
"""[m] of straight kept before and after a feature."""

HELDOUT_TRACK_SEEDS = range(0, 1_000)
"""Track seeds kept for evaluation: never trained on (the gallery and the validation use some of them)."""
TRAIN_TRACK_SEEDS = range(1_000, 1_000_000)
"""Track seeds training draws from (``racing/Procedural-v1``'s default); disjoint from :data:`HELDOUT_TRACK_SEEDS`."""
GENERALISATION_TRACK_SEEDS = range(0, 20)
"""The 20 held-out tracks of the generalisation table (:mod:`racing.generalisation`), one race each."""
LARGE_HELDOUT_TRACK_SEEDS = range(0, 100)
"""The 100 held-out tracks the learned racers' finishing targets are measured on, each race on one drawn
by its reset seed, with replacement (a subset of :data:`HELDOUT_TRACK_SEEDS`, so disjoint from
:data:`TRAIN_TRACK_SEEDS`); ``track_seeds="heldout-100"`` of the procedural envs."""


def check_shapes(shapes: str) -> str:
    """``shapes`` if it names a shape set of :data:`SHAPES`.

    Raises:
        ConfigError: any other value (the message lists the sets).
    """
    if not isinstance(shapes, str) or shapes not in SHAPES:
        raise ConfigError(f"shapes must be one of {list(SHAPES)}, got {shapes!r}")
    return shapes


def check_heldout(seed: int) -> int:
    """``seed`` if it is a held-out track seed; evaluation calls this so it never races a training track.

    Raises:
        ConfigError: ``seed`` is a training seed, or no track seed at all.
    """
    if seed in TRAIN_TRACK_SEEDS:
        raise ConfigError(
            f"track seed {seed} is a training seed ({TRAIN_TRACK_SEEDS}); evaluate on held-out seeds {HELDOUT_TRACK_SEEDS}"
        )
    if seed not in HELDOUT_TRACK_SEEDS:
        raise ConfigError(f"track seed {seed!r} is not a held-out seed; use one of {HELDOUT_TRACK_SEEDS}")
    return int(seed)


@dataclass(frozen=True)
class TrackParams:
    """The parameters of :func:`generate_track`; the table is in the module docstring."""

    min_length: float = 600.0
    max_length: float = 1500.0
    min_radius: float = 18.0
    max_radius: float = 60.0
    max_turn_deg: float = 135.0
    separation: float = 32.0
    buildings: int = 3
    half_width: float = 7.0

    @classmethod
    def from_kwargs(cls, kwargs: dict[str, Any]) -> TrackParams:
        """Validate keyword arguments.

        Raises:
            ConfigError: an unknown key (the message lists the allowed ones) or a bad value.
        """
        allowed = [f.name for f in fields(cls)]
        unknown = sorted(set(kwargs) - set(allowed))
        if unknown:
            raise ConfigError(f"unknown track generator parameter(s) {unknown}; allowed: {allowed}")
        p = cls(**kwargs)
        for name in allowed:
            value = getattr(p, name)
            if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
                raise ConfigError(f"track generator parameter {name} must be a number, got {value!r}")
        if not isinstance(p.buildings, int) or p.buildings < 0:
            raise ConfigError(f"buildings must be a non-negative integer, got {p.buildings!r}")
        if not 2.0 <= p.half_width <= 15.0:
            raise ConfigError(f"half_width must be in [2, 15] m, got {p.half_width!r}")
        wall = p.half_width + FIXED["inner_margin"]
        if not wall + 5.0 <= p.min_radius <= p.max_radius:
            raise ConfigError(
                f"need half_width + inner_margin + 5 = {wall + 5.0} <= min_radius <= max_radius, "
                f"got min_radius={p.min_radius!r}, max_radius={p.max_radius!r}"
            )
        if not STRAIGHT_BEFORE_LINE + STRAIGHT_AFTER_LINE + 100.0 <= p.min_length <= p.max_length:
            raise ConfigError(
                f"need {STRAIGHT_BEFORE_LINE + STRAIGHT_AFTER_LINE + 100.0} <= min_length <= max_length [m], "
                f"got min_length={p.min_length!r}, max_length={p.max_length!r}"
            )
        if not 30.0 <= p.max_turn_deg <= 170.0:
            raise ConfigError(f"max_turn_deg must be in [30, 170], got {p.max_turn_deg!r}")
        if p.separation < 2 * (p.half_width + FIXED["outer_margin"] + FIXED["pit"]["width"]):
            raise ConfigError(
                f"separation {p.separation!r} m is less than two tracks' width with the pit lane "
                f"({2 * (p.half_width + FIXED['outer_margin'] + FIXED['pit']['width'])} m)"
            )
        return p


class TrackGenerationError(ConfigError):
    """No valid track within :data:`MAX_ATTEMPTS` draws: the parameters ask for too much."""


# ----------------------------------------------------------------- geometry checks
@njit(cache=True)
def _crossings(a, b, same, neighbours):  # noqa: ANN001, ANN202
    """Count proper crossings between segments ``a`` (K, 4) and ``b`` (L, 4).

    With ``same``, ``a`` is ``b`` (one closed polyline) and segments within
    ``neighbours`` places of each other (circularly) are skipped.
    """
    count = 0
    k_n, l_n = a.shape[0], b.shape[0]
    for i in range(k_n):
        ax0, ay0, ax1, ay1 = a[i, 0], a[i, 1], a[i, 2], a[i, 3]
        lo_x, hi_x = min(ax0, ax1), max(ax0, ax1)
        lo_y, hi_y = min(ay0, ay1), max(ay0, ay1)
        for j in range(i + 1 if same else 0, l_n):
            if same:
                gap = j - i
                if gap <= neighbours or k_n - gap <= neighbours:
                    continue
            bx0, by0, bx1, by1 = b[j, 0], b[j, 1], b[j, 2], b[j, 3]
            if max(bx0, bx1) < lo_x or min(bx0, bx1) > hi_x or max(by0, by1) < lo_y or min(by0, by1) > hi_y:
                continue
            d1 = (ax1 - ax0) * (by0 - ay0) - (ay1 - ay0) * (bx0 - ax0)
            d2 = (ax1 - ax0) * (by1 - ay0) - (ay1 - ay0) * (bx1 - ax0)
            d3 = (bx1 - bx0) * (ay0 - by0) - (by1 - by0) * (ax0 - bx0)
            d4 = (bx1 - bx0) * (ay1 - by0) - (by1 - by0) * (ax1 - bx0)
            if d1 * d2 <= 0.0 and d3 * d4 <= 0.0:
                count += 1
    return count


def _segments(points: np.ndarray, closed: bool) -> np.ndarray:
    nxt = np.roll(points, -1, axis=0) if closed else points[1:]
    start = points if closed else points[:-1]
    return np.ascontiguousarray(np.hstack([start, nxt]), dtype=np.float64)


def border_crossings(track: Track) -> int:
    """How many times the track's borders cross: 0 for a valid track.

    Counts the crossings of the centreline, the outer wall and the infield edge with
    themselves, and of the outer wall, the infield edge, the inner walls and the
    buildings with one another. A border meeting itself only at neighbouring
    segments (its own vertices) does not count.
    """
    centre = _segments(track.centreline, True)
    outer = _segments(track.outer_border, True)
    infield = _segments(track.infield, True)
    inner = [_segments(line, False) for line in track.inner_borders]
    boxes = [_segments(b.corners(), True) for b in track.buildings]
    n = _crossings(centre, centre, True, 1) + _crossings(outer, outer, True, 1) + _crossings(infield, infield, True, 1)
    walls = [outer, infield, *inner, *boxes]
    for i in range(len(walls)):
        for j in range(i + 1, len(walls)):
            n += _crossings(walls[i], walls[j], False, 0)
    return n


def _too_close(points: np.ndarray, s: np.ndarray, length: float, separation: float, window: float) -> bool:
    """Whether two centreline points more than ``window`` apart along the track are closer than ``separation``."""
    d = np.linalg.norm(points[:, None, :] - points[None, :, :], axis=2)
    ds = np.abs(s[:, None] - s[None, :])
    ds = np.minimum(ds, length - ds)
    return bool(np.any((ds > window) & (d < separation)))


# ----------------------------------------------------------------- drawing
def _polygon(rng: np.random.Generator, n: int) -> np.ndarray:
    """``n`` corners of a star-shaped counter-clockwise polygon round (0, 0), unit scale."""
    angles = 2 * np.pi * (np.arange(n) + rng.uniform(-0.4, 0.4, n)) / n
    radii = rng.uniform(0.2, 1.0, n)
    return np.stack([radii * np.cos(angles), radii * np.sin(angles)], axis=1)


def _recipe(
    rng: np.random.Generator, p: TrackParams, spacing: tuple[float, float] = (75.0, 150.0)
) -> list[list[Any]] | None:
    """One draw of a rounded polygon as turtle commands from the start line, or None if it fails a check.

    ``spacing`` is the range of lap metres per polygon corner (``basic``'s 75-150 m).
    """
    target = rng.uniform(p.min_length, p.max_length)
    n = int(rng.integers(max(5, round(target / spacing[1])), max(6, round(target / spacing[0])) + 1))
    corners = _polygon(rng, n)
    edges = np.roll(corners, -1, axis=0) - corners  # edge k runs from corner k to corner k + 1
    edge_len = np.linalg.norm(edges, axis=1)
    heading = np.arctan2(edges[:, 1], edges[:, 0])
    turn = (heading - np.roll(heading, 1) + np.pi) % (2 * np.pi) - np.pi  # at corner k, from edge k-1 to edge k
    if np.max(np.abs(turn)) > math.radians(p.max_turn_deg):
        return None
    radius = p.min_radius * (p.max_radius / p.min_radius) ** rng.uniform(0.0, 1.0, n)
    for _ in range(3):  # tighten the corners of an edge too short for its two arcs (not below min_radius)
        tangent = radius * np.tan(np.abs(turn) / 2)
        scale = (target + 2 * tangent.sum() - (radius * np.abs(turn)).sum()) / edge_len.sum()
        straight = scale * edge_len - tangent - np.roll(tangent, -1)  # of edge k, between corners k and k + 1
        if straight.min() >= 0.0:
            break
        fit = np.minimum(scale * edge_len / np.maximum(tangent + np.roll(tangent, -1), 1e-9), 1.0)
        radius = np.maximum(radius * np.minimum(fit, np.roll(fit, 1)), p.min_radius)
    start = int(np.argmax(straight))
    if straight.min() < 0.0 or straight[start] < STRAIGHT_BEFORE_LINE + STRAIGHT_AFTER_LINE:
        return None
    after = STRAIGHT_AFTER_LINE + 0.25 * (straight[start] - STRAIGHT_BEFORE_LINE - STRAIGHT_AFTER_LINE)
    recipe: list[list[Any]] = [["S", float(after), PIECE]]
    for step in range(1, n + 1):
        k = (start + step) % n
        recipe.append(["A", float(radius[k]), float(math.degrees(turn[k]))])
        run = float(straight[k]) if k != start else float(straight[start] - after)
        if run > 1e-6:
            recipe.append(["S", run, PIECE])
    return recipe


# ----------------------------------------------------------------- the full shape set
def _end(pieces: list[list[Any]]) -> tuple[np.ndarray, float]:
    """Where turtle ``pieces`` end, from (0, 0) heading +x: the exact position and heading [rad]."""
    pos, h = np.zeros(2), 0.0
    for c in pieces:
        if c[0] == "S":
            pos = pos + c[1] * np.array([math.cos(h), math.sin(h)])
        else:
            r, turn = float(c[1]), math.radians(c[2])
            pos = pos + math.copysign(r, turn) * np.array(
                [math.sin(h + turn) - math.sin(h), math.cos(h) - math.cos(h + turn)]
            )
            h += turn
    return pos, h


def _feature(rng: np.random.Generator, kind: str) -> list[list[Any]]:
    """The turtle pieces of one feature of :data:`FEATURES`, leaving on the line and heading it arrived on.

    Each feature turns by 0 in all and ends on the straight it was cut into (no lateral
    offset), so inserting it into a straight keeps the lap closed: the straight only
    gets shorter by the feature's forward length. ``side`` -1 bulges to the right of
    the direction of travel, which on these counter-clockwise laps is away from the infield.
    """
    side = -1.0 if rng.uniform() < 0.75 else 1.0
    lo, hi = HAIRPIN_RADIUS
    if kind == "chicane":  # right-left-right (or mirrored), symmetric: no lateral offset
        r, angle, gap = rng.uniform(25.0, 40.0), rng.uniform(20.0, 35.0), rng.uniform(0.0, 10.0)
        pieces = [["A", r, side * angle], ["S", gap, PIECE], ["A", r, -2 * side * angle], ["S", gap, PIECE]]
        return [*pieces, ["A", r, side * angle]]
    if kind == "hairpin":  # a long straight into a hairpin of 2 x psi (120-180 deg) and back out: a V
        psi, r = rng.uniform(60.0, 90.0), rng.uniform(lo, hi)
        entry, leg = rng.uniform(*FEATURE_ENTRY_RADIUS), rng.uniform(40.0, 150.0)
        pieces = [["A", entry, side * psi], ["S", leg, PIECE], ["A", r, -2 * side * psi], ["S", leg, PIECE]]
        return [*pieces, ["A", entry, side * psi]]
    if kind == "double_hairpin":  # two 180-degree hairpins back to back (the circuit's), a zigzag of 3 legs
        while True:  # the middle leg's length cancels the lateral offset; draw until it is >= 20 m
            psi, r, entry = rng.uniform(45.0, 75.0), rng.uniform(lo, hi), rng.uniform(*FEATURE_ENTRY_RADIUS)
            first, last = rng.uniform(25.0, 50.0), rng.uniform(25.0, 50.0)

            def zigzag(middle: float) -> list[list[Any]]:
                head = [["A", entry, side * psi], ["S", first, PIECE], ["A", r, -side * 180.0]]  # noqa: B023
                tail = [["A", r, side * 180.0], ["S", last, PIECE], ["A", entry, -side * psi]]  # noqa: B023
                return [*head, ["S", middle, PIECE], *tail]

            lateral0, lateral1 = _end(zigzag(0.0))[0][1], _end(zigzag(1.0))[0][1]
            middle = lateral0 / (lateral0 - lateral1)  # lateral is linear in the middle leg's length
            if middle >= 20.0:
                return zigzag(float(middle))
    raise ValueError(f"unknown feature {kind!r}; features: {FEATURES}")


def _decorate(rng: np.random.Generator, recipe: list[list[Any]]) -> list[list[Any]] | None:
    """``recipe`` with :data:`FEATURES` cut into its straights, or None if the first (a hairpin) fits nowhere.

    Up to :data:`MAX_FEATURES` features, the first a ``hairpin`` or ``double_hairpin``,
    each into a different straight long enough for it and :data:`FEATURE_MARGIN` of
    straight before and after; the start straight (the recipe's first and last
    command) is never cut.
    """
    count = int(rng.integers(1, MAX_FEATURES + 1))
    kinds = [str(rng.choice(FEATURES[1:]))] + [str(k) for k in rng.choice(FEATURES, size=count - 1)]
    out = [list(c) for c in recipe]
    free = [i for i in range(1, len(out) - 1) if out[i][0] == "S"]
    for n, kind in enumerate(kinds):
        pieces = _feature(rng, kind)
        (forward, lateral), heading = _end(pieces)
        assert abs(lateral) < 1e-9 and abs(heading) < 1e-12, (kind, lateral, heading)  # a feature keeps the line
        fits = [i for i in free if out[i][1] >= forward + 2 * FEATURE_MARGIN]
        if not fits:
            if n == 0:
                return None
            continue
        i = int(rng.choice(fits))
        free.remove(i)
        before = FEATURE_MARGIN + rng.uniform() * (out[i][1] - forward - 2 * FEATURE_MARGIN)
        after = out[i][1] - forward - before
        out[i] = [["S", float(before), PIECE], *pieces, ["S", float(after), PIECE]]
    flat: list[list[Any]] = []
    for c in out:
        flat.extend(c if isinstance(c[0], list) else [c])
    return [[c[0], float(c[1]), *c[2:]] for c in flat]


def _inner_border(recipe: list[list[Any]]) -> list[list[float]]:
    """Inner walls along every left-hand bend, 1 m beyond each end (as on the shipped tracks)."""
    s, out = 0.0, []
    for c in recipe:
        length = c[1] if c[0] == "S" else c[1] * math.radians(abs(c[2]))
        if c[0] == "A" and c[2] > 0:
            out.append([round(s - 1.0, 3), round(s + length + 1.0, 3)])
        s += length
    return out


def _inside(point: np.ndarray, polygon: np.ndarray) -> bool:
    """Whether ``point`` is inside the closed ``polygon`` (even-odd ray casting)."""
    a, b = polygon, np.roll(polygon, -1, axis=0)
    straddle = (a[:, 1] > point[1]) != (b[:, 1] > point[1])
    with np.errstate(divide="ignore", invalid="ignore"):
        x_cross = a[:, 0] + (point[1] - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
    return bool(np.count_nonzero(straddle & (x_cross > point[0])) % 2)


def _buildings(rng: np.random.Generator, track: Track, count: int, clearance: float) -> list[dict[str, Any]]:
    """Up to ``count`` boxes in the infield, ``clearance`` m clear of the centreline and of one another."""
    lo, hi = track.infield.min(axis=0), track.infield.max(axis=0)
    a = track.centreline
    e = np.roll(a, -1, axis=0) - a
    placed: list[dict[str, Any]] = []
    for _ in range(30 * count):
        if len(placed) == count:
            break
        centre = rng.uniform(lo, hi)
        size = rng.uniform(8.0, 22.0, 2)
        half_diag = float(np.linalg.norm(size)) / 2
        if not _inside(centre, track.infield):
            continue
        t = np.clip(np.sum((centre - a) * e, axis=1) / np.sum(e * e, axis=1), 0.0, 1.0)
        dist = np.min(np.linalg.norm(a + t[:, None] * e - centre, axis=1))
        if dist < clearance + half_diag:
            continue
        if any(np.linalg.norm(centre - b["centre"]) < half_diag + b["_r"] + 4.0 for b in placed):
            continue
        placed.append({"centre": centre, "size": size, "angle": float(rng.uniform(0.0, 90.0)), "_r": half_diag})
    return [
        {
            "centre": np.round(b["centre"], 2).tolist(),
            "size": np.round(b["size"], 2).tolist(),
            "angle": round(b["angle"], 1),
        }
        for b in placed
    ]


def track_data(seed: int, shapes: str = "basic", **params: Any) -> dict[str, Any]:
    """The data (a track file's JSON) of generated track ``seed``; see :func:`generate_track`."""
    return _generate(seed, params, shapes)[0]


def _generate(seed: int, params: dict[str, Any], shapes: str = "basic") -> tuple[dict[str, Any], Track]:
    """Generated track ``seed`` of shape set ``shapes``: its data and the track built from it."""
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ConfigError(f"track seed must be a non-negative integer, got {seed!r}")
    check_shapes(shapes)
    p = TrackParams.from_kwargs(params)
    full = shapes == "full"
    rng = np.random.default_rng(int(seed))
    hw = p.half_width
    separation = min(p.separation, FULL_SEPARATION) if full else p.separation
    base = replace(p, max_length=max(p.min_length, p.max_length - FULL_FEATURE_LENGTH)) if full else p
    for _ in range(MAX_ATTEMPTS):
        recipe = _recipe(rng, base, FULL_CORNER_SPACING) if full else _recipe(rng, p)
        if recipe is not None and full:
            recipe = _decorate(rng, recipe)
        if recipe is None:
            continue
        points = turtle_centreline(recipe)
        closing = np.linalg.norm(points[-1] - points[0])
        if not 1e-3 < closing <= PIECE + 1e-6:  # the turtle drops the closing point only if it closes to 1e-6
            continue
        seg = np.linalg.norm(np.roll(points, -1, axis=0) - points, axis=1)
        length = float(seg.sum())
        if full and not p.min_length <= length <= p.max_length:
            continue
        if _too_close(points, np.concatenate([[0.0], np.cumsum(seg)[:-1]]), length, separation, 120.0):
            continue
        data: dict[str, Any] = {
            "name": f"gen-{seed}",
            "description": f"Generated by racing.trackgen from seed {seed} ({round(length)} m a lap).",
            "recipe": recipe,
            "centreline": np.round(points, CENTRELINE_DECIMALS).tolist(),  # = centreline_from_recipe(recipe)
            "half_width": hw,
            **{k: FIXED[k] for k in ("outer_margin", "inner_margin")},
            "inner_border": _inner_border(recipe),
            "pit": dict(FIXED["pit"]),
            "buildings": [],
            "checkpoints": max(10, round(length / CHECKPOINT_SPACING)),
            "grid": dict(FIXED["grid"]),
            "lap_time_ref": round(length / LAP_SPEED_REF, 1),
            "speed_ref": FIXED["speed_ref"],
        }
        track = build_track(data)
        if border_crossings(track):
            continue
        if p.buildings:
            data["buildings"] = _buildings(rng, track, p.buildings, hw + FIXED["inner_margin"] + 4.0)
        if full:
            data["description"] += " Shapes: full (hairpins, chicanes)."
        if non_default := {k: v for k, v in asdict(p).items() if v != getattr(TrackParams, k)}:
            data["description"] += f" Parameters: {non_default}."
        # What build_track(data) gives, without deriving the geometry a second time.
        buildings = tuple(
            Building(np.asarray(b["centre"], float), np.asarray(b["size"], float), math.radians(b["angle"]))
            for b in data["buildings"]
        )
        return data, replace(track, buildings=buildings, description=data["description"], _cache={})
    raise TrackGenerationError(
        f"no valid track in {MAX_ATTEMPTS} draws for seed {seed} with {p}, shapes={shapes!r}; "
        "widen the length or radius range, or lower separation or max_turn_deg's strictness"
    )


def generate_track(seed: int, shapes: str = "basic", **params: Any) -> Track:
    """A procedural track, the same for the same seed, shape set and parameters.

    Args:
        seed: which track (a non-negative integer).
        shapes: ``"basic"`` (rounded star polygons: ``racing/Procedural-v1``'s tracks) or
            ``"full"`` (those with hairpins, back-to-back hairpins and chicanes cut into
            their straights: ``racing/Procedural-v2``'s); see :data:`SHAPES`.
        **params: :class:`TrackParams` fields (table in the module docstring).

    Returns:
        The loaded track, named ``"gen-<seed>"``, equal to loading the file
        :func:`write_track` writes; race it with
        ``racing.parallel_env(track=generate_track(seed))``.

    Raises:
        ConfigError: a bad seed or parameter, or (:class:`TrackGenerationError`) no
            valid track for these parameters.
    """
    return _generate(seed, params, shapes)[1]


def write_track(path: str | Path, seed: int, shapes: str = "basic", **params: Any) -> Path:
    """Write generated track ``seed`` as a track file (the format of ``racing/tracks/*.json``)."""
    path = Path(path)
    path.write_text(dumps_track(track_data(seed, shapes, **params)))
    return path


def main(argv: list[str] | None = None) -> int:
    """``python -m racing.trackgen --seed 7 --out t.json [--param value ...]``."""
    parser = argparse.ArgumentParser(
        prog="python -m racing.trackgen",
        description="Write a generated track file (the parameters: racing.trackgen's docstring, docs/racing.md).",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    parser.add_argument("--seed", type=int, required=True, help="which track")
    parser.add_argument("--out", required=True, help="the .json file to write")
    parser.add_argument("--shapes", default="basic", choices=SHAPES, help="the shape set")
    for f in fields(TrackParams):
        parser.add_argument(f"--{f.name.replace('_', '-')}", type=type(f.default), default=f.default, help=f.name)
    args = vars(parser.parse_args(argv))
    seed, out, shapes = args.pop("seed"), args.pop("out"), args.pop("shapes")
    if not out.endswith(".json"):
        parser.error(f"--out must name a .json file (parallel_env(track=...) reads paths ending in .json), got {out!r}")
    params = {k: v for k, v in args.items() if v != getattr(TrackParams, k)}
    path = write_track(out, seed, shapes, **params)
    track = generate_track(seed, shapes, **params)
    print(f"{path}: {track.name}, {track.length:.0f} m, {len(track.checkpoints)} checkpoints")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
