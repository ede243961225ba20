"""Line of sight from the ego to an ado, blocked by occluder polygons (pure geometry).

An ado is *visible* when the straight segment from the eye (the ego's centre) to at
least one of its four corners crosses no occluder edge. Occluders are convex or
concave polygons given as vertex lists [m, world frame]; only their edges matter, so a
segment lying wholly inside a polygon (an eye inside a building) is not blocked.

Everything is vectorised numpy over segments x edges: one visibility test of 4 corners
against a building's 4 edges is 16 orientation tests, a few microseconds, so occlusion
never dominates a step (``drivebench perf nearaccident`` times every scenario).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def polygon_edges(polygons: Sequence[np.ndarray | Sequence[Sequence[float]]]) -> np.ndarray:
    """All edges of ``polygons`` as an ``(E, 2, 2)`` array ``[[x0, y0], [x1, y1]]``.

    Each polygon is an ``(n, 2)`` vertex list, closed implicitly (last vertex joins the first).
    """
    edges = []
    for poly in polygons:
        p = np.asarray(poly, dtype=np.float64).reshape(-1, 2)
        edges.append(np.stack([p, np.roll(p, -1, axis=0)], axis=1))
    if not edges:
        return np.zeros((0, 2, 2))
    return np.concatenate(edges, axis=0)


def _cross(ax: np.ndarray, ay: np.ndarray, bx: np.ndarray, by: np.ndarray) -> np.ndarray:
    return ax * by - ay * bx


def segments_blocked(eye: np.ndarray, targets: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Whether each segment ``eye -> targets[i]`` properly crosses at least one edge.

    Args:
        eye: ``(2,)`` start point of every segment [m].
        targets: ``(..., 2)`` end points [m].
        edges: ``(E, 2, 2)`` occluder edges from :func:`polygon_edges`.

    Returns:
        Boolean array of shape ``targets.shape[:-1]``. Touching an edge at one point
        (a grazing ray through a vertex) does not block.
    """
    targets = np.asarray(targets, dtype=np.float64)
    shape = targets.shape[:-1]
    if edges.shape[0] == 0:
        return np.zeros(shape, dtype=bool)
    t = targets.reshape(-1, 1, 2)  # (N, 1, 2)
    px, py = eye[0], eye[1]
    rx, ry = t[..., 0] - px, t[..., 1] - py  # segment direction (N, 1)
    q0, q1 = edges[None, :, 0, :], edges[None, :, 1, :]  # (1, E, 2)
    sx, sy = q1[..., 0] - q0[..., 0], q1[..., 1] - q0[..., 1]  # edge direction (1, E)
    qpx, qpy = q0[..., 0] - px, q0[..., 1] - py
    denom = _cross(rx, ry, sx, sy)  # (N, E)
    with np.errstate(divide="ignore", invalid="ignore"):
        u = _cross(qpx, qpy, sx, sy) / denom  # along the segment
        w = _cross(qpx, qpy, rx, ry) / denom  # along the edge
    eps = 1e-12
    hit = (np.abs(denom) > eps) & (u > eps) & (u < 1 - eps) & (w > eps) & (w < 1 - eps)
    return hit.any(axis=-1).reshape(shape)


def box_corners(centre: np.ndarray, heading: float, length: float, width: float) -> np.ndarray:
    """The ``(4, 2)`` corners of a ``length`` x ``width`` box centred at ``centre`` [m], rotated by ``heading`` [rad]."""
    c, s = np.cos(heading), np.sin(heading)
    half = np.array([[1, 1], [1, -1], [-1, -1], [-1, 1]], dtype=np.float64) * [length / 2, width / 2]
    rot = np.array([[c, -s], [s, c]])
    return np.asarray(centre, dtype=np.float64) + half @ rot.T


def box_visible(eye: np.ndarray, corners: np.ndarray, edges: np.ndarray) -> bool:
    """Whether any of a box's ``corners`` (``(4, 2)``) can be seen from ``eye`` past ``edges``.

    The env asks this once per step for one box, so it runs :func:`segments_blocked`'s
    float64 operations, in the same order, on Python floats: 16 orientation tests against
    a 4-edge occluder cost less than numpy's per-call overhead (the tests check that the
    two agree exactly).
    """
    if edges.shape[0] == 0:
        return True
    px, py = float(eye[0]), float(eye[1])
    rows = edges.reshape(-1, 4).tolist()
    eps = 1e-12
    for tx, ty in np.asarray(corners, dtype=np.float64).reshape(-1, 2).tolist():
        rx, ry = tx - px, ty - py
        for x0, y0, x1, y1 in rows:
            sx, sy = x1 - x0, y1 - y0
            qpx, qpy = x0 - px, y0 - py
            denom = rx * sy - ry * sx
            if not abs(denom) > eps:
                continue
            u = (qpx * sy - qpy * sx) / denom
            w = (qpx * ry - qpy * rx) / denom
            if eps < u < 1 - eps and eps < w < 1 - eps:
                break  # this corner is hidden
        else:
            return True  # no edge blocks this corner
    return False


def boxes_visible(eye: np.ndarray, corners: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """:func:`box_visible` for many boxes at once: ``corners`` is ``(N, 4, 2)``, returns ``(N,)``."""
    return ~segments_blocked(eye, corners, edges).all(axis=-1)
