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


@njit(cache=True, inline="always")
def _columns(segments, lo, hi, x0, y0, ex, ey, ll):  # noqa: ANN001, ANN202  # fmt: skip
    """Rows ``lo:hi`` of ``segments`` (``x0, y0, x1, y1``) as columns from index 0: start, start-to-end, squared length."""
    for s in range(hi - lo):
        x0[s], y0[s] = segments[lo + s, 0], segments[lo + s, 1]
        ex[s], ey[s] = segments[lo + s, 2] - segments[lo + s, 0], segments[lo + s, 3] - segments[lo + s, 1]
        ll[s] = ex[s] * ex[s] + ey[s] * ey[s]


@njit(cache=True, inline="always", error_model="numpy")
def _cast_car(c, ox, oy, heading, angles, x0, y0, ex, ey, ll, owners, m, max_range, near, d2, best_out):  # noqa: ANN001, ANN202, E501  # fmt: skip
    """Car ``c``'s rays (from ``ox, oy``) against the first ``m`` segments of the columns: each hit distance into ``best_out``.

    First culls the segments farther than ``max_range`` (one point-to-segment distance
    each) and car ``c``'s own (``owners``), keeping the survivors' start relative to the
    car and their direction as the rows 0-3 of ``near`` (shape (7, >= m)); then, per ray,
    computes every survivor's ``denom`` and position ``u`` along the segment in one loop
    without branches (rows 4-6), and divides for the distance only where ``u`` is in [0, 1].
    """
    r2 = max_range * max_range
    for s in range(m):  # the squared distance of every segment from the car (a loop without branches)
        ax, ay = x0[s] - ox, y0[s] - oy
        t = -(ax * ex[s] + ay * ey[s]) / ll[s] if ll[s] > 0.0 else 0.0
        t = min(max(t, 0.0), 1.0)
        qx, qy = ax + t * ex[s], ay + t * ey[s]
        d2[s] = qx * qx + qy * qy
    k = 0
    for s in range(m):
        if owners[s] != c and d2[s] <= r2:
            near[0, k], near[1, k], near[2, k], near[3, k] = x0[s] - ox, y0[s] - oy, ex[s], ey[s]
            k += 1
    sx, sy, sex, sey, den, num = near[0], near[1], near[2], near[3], near[4], near[5]
    for j in range(angles.shape[0]):
        a = heading + angles[j]
        dx, dy = math.cos(a), math.sin(a)
        for q in range(k):  # vectorised: no branch (a zero denom gives inf or nan, rejected below)
            den[q] = dx * sey[q] - dy * sex[q]
            num[q] = (sx[q] * dy - sy[q] * dx) / den[q]  # u, along the segment
        best = max_range
        for q in range(k):
            u = num[q]
            if den[q] != 0.0 and 0.0 <= u <= 1.0:
                t = (sx[q] * sey[q] - sy[q] * sex[q]) / den[q]  # along the ray
                if 0.0 <= t < best:
                    best = t
        best_out[j] = best


@njit(cache=True, error_model="numpy")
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
    n, m = origins.shape[0], segments.shape[0]
    out = np.full((n, angles.shape[0]), max_range)
    x0, y0, ex, ey, ll, d2 = np.empty(m), np.empty(m), np.empty(m), np.empty(m), np.empty(m), np.empty(m)
    near = np.empty((6, m))
    _columns(segments, 0, m, x0, y0, ex, ey, ll)
    for c in range(n):
        if not skip[c]:
            _cast_car(c, origins[c, 0], origins[c, 1], headings[c], angles, x0, y0, ex, ey, ll, owners, m, max_range, near, d2, out[c])  # noqa: E501  # fmt: skip
    return out


@njit(cache=True, inline="always")
def _box_corners(x, y, heading, hx, hy):  # noqa: ANN001, ANN202  # fmt: skip
    """The four corners of a box of half size ``hx, hy`` at ``x, y, heading``: ``(xs, ys)``, counter-clockwise from front left."""
    c, s = math.cos(heading), math.sin(heading)
    cx = (x + c * hx - s * hy, x - c * hx - s * hy, x - c * hx + s * hy, x + c * hx + s * hy)
    cy = (y + s * hx + c * hy, y - s * hx + c * hy, y - s * hx - c * hy, y + s * hx - c * hy)
    return cx, cy


@njit(cache=True, inline="always")
def _box_columns(poses, a, b, length, width, visible, x0, y0, ex, ey, ll, owners):  # noqa: ANN001, ANN202  # fmt: skip
    """The four edges of each visible car ``a <= i < b`` as columns (owner: ``i - a``); returns how many."""
    k = 0
    for i in range(a, b):
        if not visible[i]:
            continue
        cx, cy = _box_corners(poses[i, 0], poses[i, 1], poses[i, 2], length / 2.0, width / 2.0)
        for e in range(4):
            f = (e + 1) % 4
            x0[k], y0[k] = cx[e], cy[e]
            ex[k], ey[k] = cx[f] - cx[e], cy[f] - cy[e]
            ll[k] = ex[k] * ex[k] + ey[k] * ey[k]
            owners[k] = i - a
            k += 1
    return k


@njit(cache=True)
def _box_segments(poses, length, width, visible):  # noqa: ANN001, ANN202  # fmt: skip
    n = poses.shape[0]
    segs = np.empty((4 * n, 4))
    owners = np.empty(4 * n, dtype=np.int64)
    k = 0
    for i in range(n):
        if not visible[i]:
            continue
        cx, cy = _box_corners(poses[i, 0], poses[i, 1], poses[i, 2], length / 2.0, width / 2.0)
        for e in range(4):
            f = (e + 1) % 4
            segs[k, 0], segs[k, 1], segs[k, 2], segs[k, 3] = cx[e], cy[e], cx[f], cy[f]
            owners[k] = i
            k += 1
    return segs[:k], owners[:k]


@njit(cache=True, error_model="numpy")
def _sense_races(poses, active, segments, seg_lo, seg_hi, length, width, obstacle_range, car_range, n):  # noqa: ANN001, ANN202, E501  # fmt: skip
    """Both sensors of every race of ``n`` cars: race r's cars see ``segments[seg_lo[r]:seg_hi[r]]`` and race r's cars only.

    Rows of parked cars (``active`` false) are 1. The distances are those of
    :func:`cast_rays` (the same floats), divided by the range into float32. The rays are
    :data:`OBSTACLE_RAY_ANGLES` and :data:`CAR_RAY_ANGLES` (compiled in as constants).
    """
    obstacle_angles, car_angles = OBSTACLE_RAY_ANGLES, CAR_RAY_ANGLES
    r_obs, r_car = obstacle_angles.shape[0], car_angles.shape[0]
    out = np.ones((poses.shape[0], r_obs + r_car), dtype=np.float32)
    m = max(4 * n, 1)
    for r in range(seg_lo.shape[0]):
        m = max(m, seg_hi[r] - seg_lo[r])
    x0, y0, ex, ey, ll, d2 = np.empty(m), np.empty(m), np.empty(m), np.empty(m), np.empty(m), np.empty(m)
    near, owners = np.empty((6, m)), np.full(m, -1, dtype=np.int64)
    best = np.empty(max(r_obs, r_car))
    for r in range(seg_lo.shape[0]):
        a, b = r * n, (r + 1) * n
        m_static = seg_hi[r] - seg_lo[r]
        _columns(segments, seg_lo[r], seg_hi[r], x0, y0, ex, ey, ll)
        owners[:m_static] = -1
        for c in range(a, b):  # the obstacle sensor: the race's walls and buildings
            if active[c]:
                _cast_car(c - a, poses[c, 0], poses[c, 1], poses[c, 2], obstacle_angles, x0, y0, ex, ey, ll, owners, m_static, obstacle_range, near, d2, best)  # noqa: E501  # fmt: skip
                for j in range(r_obs):
                    out[c, j] = best[j] / obstacle_range
        k = _box_columns(poses, a, b, length, width, active, x0, y0, ex, ey, ll, owners)
        for c in range(a, b):  # the car sensor: the race's other cars
            if active[c]:
                _cast_car(c - a, poses[c, 0], poses[c, 1], poses[c, 2], car_angles, x0, y0, ex, ey, ll, owners, k, car_range, near, d2, best)  # noqa: E501  # fmt: skip
                for j in range(r_car):
                    out[c, r_obs + j] = best[j] / car_range
    return out


sense_races = _sense_races
"""Both sensors of every car of several races, as compiled (for callers in numba; :func:`lidar_races` checks its inputs)."""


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
    """Both sensors of every car, normalised, in one compiled call (:func:`lidar_races` of one race).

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
    segments = _segments(static_segments)
    seg_lo, seg_hi = one_race(len(segments))
    out = _sense_races(*_inputs(poses, active), segments, seg_lo, seg_hi, float(car_length), float(car_width), float(obstacle_range), float(car_range), len(poses))  # noqa: E501  # fmt: skip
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
    seg_lo, seg_hi = np.asarray(seg_lo, dtype=np.int64), np.asarray(seg_hi, dtype=np.int64)
    return _sense_races(*_inputs(poses, active), _segments(segments), seg_lo, seg_hi, float(car_length), float(car_width), float(obstacle_range), float(car_range), int(n))  # noqa: E501  # fmt: skip


def _inputs(poses: np.ndarray, active: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``poses`` as float64 (N, >= 3), uncopied when it is already (the kernel reads columns 0-2), and ``active`` as bool."""
    poses = np.asarray(poses, dtype=np.float64)
    if poses.ndim != 2 or poses.shape[1] < 3:
        raise ValueError(f"poses must have shape (N, 3) (x, y, heading), got shape {poses.shape}")
    active = np.asarray(active, dtype=np.bool_)
    if active.shape != (len(poses),):
        raise ValueError(f"active must have shape ({len(poses)},), one flag per pose, got shape {active.shape}")
    return poses, active


def _segments(segments: np.ndarray) -> np.ndarray:
    """Segments as contiguous float64 rows ``x0, y0, x1, y1``."""
    return np.ascontiguousarray(segments, dtype=np.float64).reshape(-1, 4)


_ONE_RACE: dict[int, tuple[np.ndarray, np.ndarray]] = {}


def one_race(n_segments: int) -> tuple[np.ndarray, np.ndarray]:
    """``seg_lo, seg_hi`` of one race of ``n_segments`` segments (cached: the same track every step; never written)."""
    if n_segments not in _ONE_RACE:
        _ONE_RACE[n_segments] = (np.zeros(1, dtype=np.int64), np.full(1, n_segments, dtype=np.int64))
    return _ONE_RACE[n_segments]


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
