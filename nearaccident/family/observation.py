"""The family's observation layout: one frame, stacked ``history`` times (newest first).

One frame is 7 values; the observation is ``history`` frames (5, as in H-ReIL), newest
first, so its shape is ``(7 * history,)``. Ado fields are in the world frame centred
on the scenario's reference point (the crossing centre; where a turning ego's route
meets the ado's lane; the ego's lane point nearest the intersection centre for a lead
or wrong-way ado), with Gaussian noise; an ado the ego cannot see reads as
``visible = 0`` with zeros in its four fields.

| index in frame | meaning | unit | range |
|---|---|---|---|
| 0 | ego distance along its route before the reference point / 100 (negative past it) | m / 100 | [-(success_distance + 2) / 100, (ego_start_distance + 1) / 100] |
| 1 | ego speed / 20 | (m/s) / 20 | [0, ego max speed / 20] |
| 2 | ado visible (1) or not (0) | - | {0, 1} |
| 3 | ado x - reference x, / 100 | m / 100 | [-2, 2] |
| 4 | ado y - reference y, / 100 | m / 100 | [-2, 2] |
| 5 | ado velocity x / 20 | (m/s) / 20 | [-2, 2] |
| 6 | ado velocity y / 20 | (m/s) / 20 | [-2, 2] |

History is stacked frames, not an estimated acceleration: intent (a yielding ado's
braking) shows as the speed change across frames, and an agent that wants an
acceleration estimate takes it from them (:func:`ado_acceleration`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from nearaccident.env import POS_SCALE, VEL_SCALE

FRAME = ("ego_distance", "ego_speed", "ado_visible", "ado_x", "ado_y", "ado_vx", "ado_vy")
FRAME_SIZE = len(FRAME)
EGO_D, EGO_V, VIS, ADO_X, ADO_Y, ADO_VX, ADO_VY = range(FRAME_SIZE)


def frames(obs: Any) -> np.ndarray:
    """The observation as ``(history, 7)`` frames in SI units (m, m/s), newest first."""
    o = np.asarray(obs, dtype=np.float64).reshape(-1)
    if o.size % FRAME_SIZE:
        raise ValueError(f"expected a family observation of 7 x history values, got shape {np.shape(obs)}")
    f = o.reshape(-1, FRAME_SIZE).copy()
    f[:, [EGO_D, ADO_X, ADO_Y]] *= POS_SCALE
    f[:, [EGO_V, ADO_VX, ADO_VY]] *= VEL_SCALE
    return f


def ado_along(f: np.ndarray, direction: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each frame's ado ``(a, v)`` along its route ``direction``: signed distance past the crossing centre [m], speed [m/s]."""
    return f[:, ADO_X] * direction[0] + f[:, ADO_Y] * direction[1], f[:, ADO_VX] * direction[0] + f[
        :, ADO_VY
    ] * direction[1]


def ado_acceleration(speeds: np.ndarray, visible: np.ndarray, dt: float) -> float:
    """Least-squares slope [m/s^2] of the ado's speed over the visible frames (newest first); 0 if fewer than 3."""
    mask = visible > 0.5
    if mask.sum() < 3:
        return 0.0
    t = -np.arange(len(speeds))[mask] * dt
    v = speeds[mask]
    t = t - t.mean()
    return float(np.dot(t, v - v.mean()) / np.dot(t, t))
