"""Lidar: the obstacle sensor and the car sensor, as pure functions of geometry.

Both sensors cast rays from a car's centre and return, per ray, the hit distance
divided by the sensor's range, clipped to [0, 1] (1 means nothing in range). Rays
are cast for all cars at once by one numba-compiled loop (f1tenth_gym compiles its
lidar the same way) against segments:

- the **obstacle sensor** sees the track's walls and building edges
  (:meth:`racing.track.Track.static_segments`) and nothing else: it looks through
  cars;
- the **car sensor** sees only the other cars, as the four edges of their boxes
  (:func:`car_segments`): it looks through walls and buildings.

Trigger zones (checkpoints, infield, pit lane) are never among the segments, so the
rays ignore them by construction. :func:`pymunk_lidar` gives the same readings by
one pymunk ``segment_query_first`` per ray, with the categories of
:data:`racing.physics.CATEGORIES` masking the zones out; it is the baseline of
``drivebench perf racing`` and a cross-check in the tests.

Why numba: for 5 cars x 34 rays x ~170 segments, a per-ray pymunk query costs about
2.6 us a ray, and a brute-force numpy pass over all ray x segment pairs about
320 us a step (docs/provenance.md, "Racing paper and pymunk"). The compiled loop first culls,
per car, the segments farther than the range (one point-to-segment distance each),
then tests each ray only against the survivors.
"""

from __future__ import annotations

import math

import numpy as np
import pymunk
from numba import njit

OBSTACLE_RAY_ANGLES = np.radians(
    np.concatenate([[0.0], np.repeat(np.arange(1, 9) * 360.0 / 17.0, 2) * np.tile([1.0, -1.0], 8)])
)
"""The obstacle sensor's 17 ray directions relative to the heading [rad]: 0, then
+-21.18 deg, +-42.35 deg, ... +-169.4 deg (360/17 apart, covering the full circle)."""

CAR_RAY_ANGLES = np.radians(np.concatenate([[0.0], np.repeat(np.arange(1, 9) * 17.5, 2) * np.tile([1.0, -1.0], 8)]))
"""The car sensor's 17 ray directions [rad]: 0, +-17.5 deg, ... +-140 deg (ML-Agents'
2 x 8 + 1 rays at 140 deg per side)."""


@njit(cache=True)
def cast_rays(
    origins: np.ndarray,
    headings: np.ndarray,
    angles: np.ndarray,
    segments: np.ndarray,
    owners: np.ndarray,
    max_range: float,
    skip: np.ndarray,
) -> np.ndarray:
    """Distances from each car's rays to the nearest segment.

    Args:
        origins: shape (N, 2) [m].
        headings: shape (N,) [rad].
        angles: shape (R,), ray directions relative to the heading [rad].
        segments: shape (S, 4), ``x0, y0, x1, y1`` [m].
        owners: shape (S,) int: the car owning each segment, or -1 for static ones.
            A car's rays ignore its own segments.
        max_range: ray length [m].
        skip: shape (N,) bool; rows of skipped cars are left at ``max_range``.

    Returns:
        Shape (N, R) hit distances [m], ``max_range`` where nothing is hit.
    """
    n, r, m = origins.shape[0], angles.shape[0], segments.shape[0]
    out = np.full((n, r), max_range)
    near = np.empty(m, dtype=np.int64)
    r2 = max_range * max_range
    # Columns of the segments (start, start-to-end, squared length): the floats each test below computes.
    x0, y0 = np.empty(m), np.empty(m)
    ex, ey, ll = np.empty(m), np.empty(m), np.empty(m)
    for s in range(m):
        x0[s], y0[s] = segments[s, 0], segments[s, 1]
        ex[s], ey[s] = segments[s, 2] - segments[s, 0], segments[s, 3] - segments[s, 1]
        ll[s] = ex[s] * ex[s] + ey[s] * ey[s]
    d2 = np.empty(m)
    for c in range(n):
        if skip[c]:
            continue
        ox, oy = origins[c, 0], origins[c, 1]
        for s in range(m):  # the squared distance of every segment from the car (a loop without branches)
            ax, ay = x0[s] - ox, y0[s] - oy
            t = -(ax * ex[s] + ay * ey[s]) / ll[s] if ll[s] > 0.0 else 0.0
            t = min(max(t, 0.0), 1.0)
            qx, qy = ax + t * ex[s], ay + t * ey[s]
            d2[s] = qx * qx + qy * qy
        k = 0
        for s in range(m):
            if owners[s] != c and d2[s] <= r2:
                near[k] = s
                k += 1
        for j in range(r):
            a = headings[c] + angles[j]
            dx, dy = math.cos(a), math.sin(a)
            best = max_range
            for q in range(k):
                s = near[q]
                ax, ay = x0[s] - ox, y0[s] - oy
                denom = dx * ey[s] - dy * ex[s]
                if denom == 0.0:
                    continue
                t = (ax * ey[s] - ay * ex[s]) / denom  # along the ray
                u = (ax * dy - ay * dx) / denom  # along the segment
                if 0.0 <= u <= 1.0 and 0.0 <= t < best:
                    best = t
            out[c, j] = best
    return out


@njit(cache=True)
def _box_segments(poses, length, width, visible):  # noqa: ANN001, ANN202  # fmt: skip
    n = poses.shape[0]
    segs = np.empty((4 * n, 4))
    owners = np.empty(4 * n, dtype=np.int64)
    hx, hy = length / 2.0, width / 2.0
    k = 0
    for i in range(n):
        if not visible[i]:
            continue
        c, s = math.cos(poses[i, 2]), math.sin(poses[i, 2])
        x, y = poses[i, 0], poses[i, 1]
        cx = (x + c * hx - s * hy, x - c * hx - s * hy, x - c * hx + s * hy, x + c * hx + s * hy)
        cy = (y + s * hx + c * hy, y - s * hx + c * hy, y - s * hx - c * hy, y + s * hx - c * hy)
        for e in range(4):
            f = (e + 1) % 4
            segs[k, 0], segs[k, 1], segs[k, 2], segs[k, 3] = cx[e], cy[e], cx[f], cy[f]
            owners[k] = i
            k += 1
    return segs[:k], owners[:k]


@njit(cache=True)
def _sense(poses, static_segments, static_owners, length, width, active, obstacle_range, car_range, obstacle_angles, car_angles):  # noqa: ANN001, ANN202  # fmt: skip
    n = poses.shape[0]
    origins = np.ascontiguousarray(poses[:, :2])
    headings = np.ascontiguousarray(poses[:, 2])
    skip = ~active
    out = np.empty((n, obstacle_angles.shape[0] + car_angles.shape[0]), dtype=np.float32)
    obstacle = cast_rays(origins, headings, obstacle_angles, static_segments, static_owners, obstacle_range, skip)
    segs, owners = _box_segments(poses, length, width, active)
    cars = cast_rays(origins, headings, car_angles, segs, owners, car_range, skip)
    r = obstacle_angles.shape[0]
    for i in range(n):
        for j in range(r):
            out[i, j] = obstacle[i, j] / obstacle_range
        for j in range(car_angles.shape[0]):
            out[i, r + j] = cars[i, j] / car_range
    return out


@njit(cache=True)
def _sense_races(poses, segments, seg_lo, seg_hi, owners, length, width, active, obstacle_range, car_range, obstacle_angles, car_angles, n):  # noqa: ANN001, ANN202, E501  # fmt: skip
    """:func:`_sense` of every race of ``n`` cars: race r's cars see ``segments[seg_lo[r]:seg_hi[r]]`` and race r's cars only."""
    out = np.empty((poses.shape[0], obstacle_angles.shape[0] + car_angles.shape[0]), dtype=np.float32)
    for r in range(seg_lo.shape[0]):
        a, b = r * n, (r + 1) * n
        lo, hi = seg_lo[r], seg_hi[r]
        out[a:b] = _sense(poses[a:b], segments[lo:hi], owners[lo:hi], length, width, active[a:b], obstacle_range, car_range, obstacle_angles, car_angles)  # noqa: E501  # fmt: skip
    return out


def car_segments(poses: np.ndarray, length: float, width: float, visible: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The four edges of every visible car's box.

    Args:
        poses: shape (N, 3): x, y, heading [m, m, rad].
        length, width: car size [m].
        visible: shape (N,) bool (parked cars are invisible).

    Returns:
        ``(segments, owners)``: shape (4V, 4) and (4V,), for :func:`cast_rays`.
    """
    return _box_segments(
        np.ascontiguousarray(poses, dtype=np.float64), float(length), float(width), np.asarray(visible, dtype=bool)
    )


def lidar(
    poses: np.ndarray,
    static_segments: np.ndarray,
    car_length: float,
    car_width: float,
    active: np.ndarray,
    obstacle_range: float,
    car_range: float,
    rng: np.random.Generator | None = None,
    noise_std: float = 0.0,
) -> np.ndarray:
    """Both sensors of every car, normalised, in one compiled call.

    Args:
        poses: shape (N, 3): x, y, heading [m, m, rad].
        static_segments: shape (S, 4) walls and building edges [m].
        car_length, car_width: car size [m].
        active: shape (N,) bool: parked cars neither see nor are seen (their rows are 1).
        obstacle_range, car_range: ray lengths [m].
        rng: source of the optional Gaussian noise.
        noise_std: noise on the normalised readings (0 = none); readings stay in [0, 1].

    Returns:
        Shape (N, 34) float32: the 17 obstacle rays then the 17 car rays, each
        hit distance / range in [0, 1], ray order as in :data:`OBSTACLE_RAY_ANGLES`
        and :data:`CAR_RAY_ANGLES`.
    """
    static_segments = np.ascontiguousarray(static_segments, dtype=np.float64).reshape(-1, 4)
    owners = _static_owners(len(static_segments))
    out = _sense(
        np.ascontiguousarray(poses[:, :3], dtype=np.float64),
        static_segments,
        owners,
        float(car_length),
        float(car_width),
        np.asarray(active, dtype=bool),
        float(obstacle_range),
        float(car_range),
        OBSTACLE_RAY_ANGLES,
        CAR_RAY_ANGLES,
    )
    if noise_std > 0.0 and rng is not None:
        out = np.clip(out + rng.normal(0.0, noise_std, size=out.shape), 0.0, 1.0).astype(np.float32)
    return out


def lidar_races(
    poses: np.ndarray,
    segments: np.ndarray,
    seg_lo: np.ndarray,
    seg_hi: np.ndarray,
    car_length: float,
    car_width: float,
    active: np.ndarray,
    obstacle_range: float,
    car_range: float,
    n: int,
) -> np.ndarray:
    """:func:`lidar` (without noise) of several races in one compiled call; car ``r n + i`` is car i of race r.

    A car's obstacle sensor sees its race's walls, ``segments[seg_lo[r]:seg_hi[r]]``, and its car
    sensor only the cars of its race: each race's rows equal :func:`lidar` of that race alone.

    Args:
        poses: shape (R n, 3), each race in its own track's coordinates.
        segments: shape (S, 4): the walls of every race's track (one copy when they share it).
        seg_lo, seg_hi: shape (R,) int: race r's rows of ``segments``.
        car_length, car_width, active, obstacle_range, car_range: as :func:`lidar`.
        n: cars per race.

    Returns:
        Shape (R n, 34) float32.
    """
    segments = np.ascontiguousarray(segments, dtype=np.float64).reshape(-1, 4)
    return _sense_races(
        np.ascontiguousarray(poses[:, :3], dtype=np.float64),
        segments,
        np.ascontiguousarray(seg_lo, dtype=np.int64),
        np.ascontiguousarray(seg_hi, dtype=np.int64),
        _static_owners(len(segments)),
        float(car_length),
        float(car_width),
        np.asarray(active, dtype=bool),
        float(obstacle_range),
        float(car_range),
        OBSTACLE_RAY_ANGLES,
        CAR_RAY_ANGLES,
        int(n),
    )


_OWNERS: dict[int, np.ndarray] = {}


def _static_owners(n: int) -> np.ndarray:
    """``-1`` for each of ``n`` static segments (cached: the same track every step)."""
    if n not in _OWNERS:
        _OWNERS[n] = np.full(n, -1, dtype=np.int64)
    return _OWNERS[n]


def pymunk_lidar(
    space: pymunk.Space,
    poses: np.ndarray,
    active: np.ndarray,
    obstacle_range: float,
    car_range: float,
    obstacle_filter: pymunk.ShapeFilter,
    car_filters: list[pymunk.ShapeFilter],
) -> np.ndarray:
    """The same readings as :func:`lidar`, by one ``segment_query_first`` per ray.

    Args:
        space: the world's pymunk space.
        poses: shape (N, 3).
        active: shape (N,) bool.
        obstacle_range, car_range: ray lengths [m].
        obstacle_filter: a filter whose mask is the walls and buildings.
        car_filters: per car, a filter whose mask is cars and whose group is the car's
            own (so a ray starting inside the car does not hit it).

    Returns:
        Shape (N, 34) float32, as :func:`lidar`.
    """
    n = len(poses)
    out = np.ones((n, 34), dtype=np.float32)
    for c in range(n):
        if not active[c]:
            continue
        x, y, h = poses[c]
        for j, a in enumerate(OBSTACLE_RAY_ANGLES):
            end = (x + obstacle_range * math.cos(h + a), y + obstacle_range * math.sin(h + a))
            hit = space.segment_query_first((x, y), end, 0.0, obstacle_filter)
            if hit is not None:
                out[c, j] = hit.alpha
        for j, a in enumerate(CAR_RAY_ANGLES):
            end = (x + car_range * math.cos(h + a), y + car_range * math.sin(h + a))
            hit = space.segment_query_first((x, y), end, 0.0, car_filters[c])
            if hit is not None:
                out[c, 17 + j] = hit.alpha
    return out
