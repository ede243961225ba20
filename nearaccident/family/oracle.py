"""The family's oracle: the minimum-time collision-free throttle, planned on the hidden state.

It is the upper bound of a scenario: the price of not knowing is measured against it.
Its only extra input is :meth:`nearaccident.family.env.FamilyEnv.hidden_state` (the
ado's behaviour, parameters and exact state, and the ego's exact state), which
:func:`benchmarks.evaluation.evaluate` hands it through the env's ``bind_agent``.
The ado's future does not depend on the ego, so :func:`nearaccident.family.behaviours.simulate`
predicts it exactly. The plan search is the seed oracle's (:func:`nearaccident.oracle.search`):
candidate plans "throttle ``u`` for ``k`` steps, then full throttle", simulated with the
env's substep kinematics; the fastest collision-free one wins. Planned once per
episode, re-planned if the ego's state departs from the plan's prediction.

The collision test: on the seed's crossing (straight perpendicular paths) it is
highway-env's swept test for axis-aligned 5 m x 2 m cars (``|e| <= R`` and
``|a| <= R``, ``R`` = 3.5 m inflated by ``SAFETY_MARGIN``, each extended by one
substep of its travel). Everywhere else (turns, merges, lead and wrong-way cars) it is
the rectangles themselves, each inflated by ``BOX_MARGIN`` on every side, tested with
separating axes (:func:`nearaccident.family.routes.boxes_overlap`) at every substep,
as highway-env tests the polygons after every substep.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from highway_env.vehicle.kinematics import Vehicle

from benchmarks.errors import ConfigError
from nearaccident.family import behaviours
from nearaccident.family.config import env_config
from nearaccident.family.routes import boxes_overlap, geometry
from nearaccident.oracle import search
from nearaccident.scenario import CAR_HALF_EXTENT as HALF_EXTENT
from nearaccident.scenario import StraightPath

SAFETY_MARGIN = 0.1  # [m]
BOX_MARGIN = 0.25  # [m] on every side of both cars, in the rectangle test
REACH = (
    np.hypot(Vehicle.LENGTH, Vehicle.WIDTH) + 4 * BOX_MARGIN
) + 0.5  # [m] centre distance beyond which boxes cannot meet
THROTTLE_GRID = 41


def _boxes(xy: np.ndarray, heading: np.ndarray, length: float, width: float) -> np.ndarray:
    """``(N, 4, 2)`` corners of ``length`` x ``width`` boxes centred at ``xy`` ``(N, 2)`` with ``heading`` ``(N,)``."""
    c, s = np.cos(heading), np.sin(heading)
    half = np.array([[1, 1], [1, -1], [-1, -1], [-1, 1]], dtype=np.float64) * [length / 2, width / 2]
    x = xy[:, None, 0] + half[None, :, 0] * c[:, None] - half[None, :, 1] * s[:, None]
    y = xy[:, None, 1] + half[None, :, 0] * s[:, None] + half[None, :, 1] * c[:, None]
    return np.stack([x, y], axis=-1)


class FamilyOracle:
    """``oracle``: plans on the hidden state (needs ``bind_hidden_state``, done by ``evaluate``)."""

    def __init__(
        self, env_id: str | None = None, config: dict[str, Any] | None = None, tolerance: float = 1e-3
    ) -> None:
        cfg = config if config is not None else env_config(env_id)
        self.geometry = geometry(cfg)
        self._seed_crossing = self.geometry.straight and self.geometry.kind == "crossing"
        self._ado_path = StraightPath.from_approach(cfg["ado_approach"])
        self.accel = float(cfg["throttle_accel"])
        self.speed_range = (float(cfg["ego_speed_range"][0]), float(cfg["ego_speed_range"][1]))
        self.substeps = int(cfg["simulation_frequency"] // cfg["policy_frequency"])
        self.dt = 1.0 / cfg["policy_frequency"]
        self.max_steps = int(cfg["max_steps"])
        self.success = float(cfg["success_distance"])
        self.tolerance = tolerance
        self._hidden: Callable[[], dict[str, Any]] | None = None
        self.replans = 0
        self.reset()

    def bind_hidden_state(self, hidden_state: Callable[[], dict[str, Any]]) -> None:
        """Receive the env's :meth:`hidden_state` (the oracle's documented channel)."""
        self._hidden = hidden_state

    def reset(self) -> None:
        """Forget the plan (each episode start)."""
        self._plan: np.ndarray | None = None
        self._states: np.ndarray | None = None
        self._i = 0

    def rollout(
        self, throttles: np.ndarray, d: float, v: float, ado: np.ndarray | None, poses: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Simulate plans ``(n, steps)`` from ego ``(d, v)`` against the ado's ``(steps * substeps, 2)`` future.

        Args:
            poses: the ado's ``(steps * substeps, 3)`` future ``(x, y, heading)``: use the
                rectangle test (every scenario but the seed's crossing), see :meth:`ado_poses`.

        Returns:
            ``(success_step, collided, states)``: 1-based step of success (0: none),
            collision flags, and ``(steps, n, 2)`` ego ``(distance, speed)`` after each step.
        """
        n, steps = throttles.shape
        h = self.dt / self.substeps
        r = HALF_EXTENT + SAFETY_MARGIN
        lo, hi = self.speed_range
        e = np.full(n, -d)  # signed distance past the crossing centre
        vv = np.full(n, v)
        done = np.zeros(n, dtype=bool)
        collided = np.zeros(n, dtype=bool)
        success = np.zeros(n, dtype=np.int64)
        states = np.zeros((steps, n, 2))
        reach = self._reach(poses, -d) if poses is not None else None
        for t in range(steps):
            acc = self.accel * np.clip(throttles[:, t], -1.0, 1.0)
            for s in range(self.substeps):
                e = e + vv * h
                vv = np.clip(vv + acc * h, lo, hi)
                j = t * self.substeps + s
                if poses is not None:
                    e_lo, e_hi = reach[j]
                    near = (e >= e_lo) & (e <= e_hi) & ~done
                    if near.any():
                        idx = np.flatnonzero(near)
                        hit = self._boxes_hit(e[idx], poses[j])
                        collided[idx[hit]] = True
                        done[idx[hit]] = True
                elif ado is not None:
                    a, va = ado[j]
                    if -r - va * h <= a <= r:
                        hit = (e >= -r - vv * h) & (e <= r) & ~done
                        collided |= hit
                        done |= hit
            states[t, :, 0], states[t, :, 1] = -e, vv
            won = (e > self.success) & ~done
            success[won] = t + 1
            done |= won
            if done.all():
                states[t + 1 :] = states[t]
                break
        return success, collided, states

    def ado_poses(self, params: behaviours.AdoParams, future: np.ndarray) -> np.ndarray:
        """The ado's ``(x, y, heading)`` along its ``(a, v)`` future, as the env places it."""
        line = self.geometry.line
        a = future[:, 0]
        xy = line.position(a, behaviours.lateral(params, a))
        slope = np.array([behaviours.lateral_slope(params, x) for x in a]) if params.lane_offset else 0.0
        heading = self._ado_path.heading - np.arctan(slope) + np.zeros_like(a)
        return np.column_stack([xy, heading])

    def _reach(self, poses: np.ndarray, e0: float) -> np.ndarray:
        """Per substep, the ego ``e`` interval (from ``e0`` to success) whose centre can lie within ``REACH`` of the ado's.

        Empty intervals are ``(inf, -inf)``.
        """
        geo = self.geometry
        e = np.arange(e0 - 1.0, self.success + 1.0, 0.25)
        xy = geo.route.pose(geo.s_ref + e)[0]  # (K, 2)
        dist = np.abs(poses[:, None, 0] - xy[None, :, 0]) + np.abs(poses[:, None, 1] - xy[None, :, 1])  # (J, K)
        close = dist < REACH * 1.5  # the L1 distance bounds the Euclidean one from above
        anyc = close.any(axis=1)
        first = np.argmax(close, axis=1)
        last = close.shape[1] - 1 - np.argmax(close[:, ::-1], axis=1)
        out = np.column_stack([e[first] - 0.5, e[last] + 0.5])
        out[~anyc] = [np.inf, -np.inf]
        return out

    def _boxes_hit(self, e: np.ndarray, pose: np.ndarray) -> np.ndarray:
        geo = self.geometry
        xy, heading = geo.route.pose(geo.s_ref + e)
        ego = _boxes(xy, heading, Vehicle.LENGTH + 2 * BOX_MARGIN, Vehicle.WIDTH + 2 * BOX_MARGIN)
        ado = _boxes(pose[None, :2], pose[None, 2], Vehicle.LENGTH + 2 * BOX_MARGIN, Vehicle.WIDTH + 2 * BOX_MARGIN)
        return boxes_overlap(ego, ado)[:, 0]

    def plan(self, hidden: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
        """The fastest collision-free plan from ``hidden``, and its predicted ego states."""
        d, v = hidden["ego_state"]
        steps = max(self.max_steps - int(hidden["step"]), 1)
        ado = poses = None
        if hidden["ado_state"] is not None:
            a, va = hidden["ado_state"]
            h = self.dt / self.substeps
            ado = behaviours.simulate(hidden["ado"], a, va, h, steps * self.substeps, hidden.get("ado_clock", 0.0))
            if not self._seed_crossing:
                poses = self.ado_poses(hidden["ado"], ado)
        throttles, _, states = search(lambda u: self.rollout(u, d, v, ado, poses), steps, min(steps, 80), THROTTLE_GRID)
        if states is None:  # nothing succeeds in time: brake fully and wait
            states = self.rollout(throttles[None, :], d, v, ado, poses)[2][:, 0]
        return throttles, states

    def predict(
        self, observation: Any, state: Any = None, episode_start: np.ndarray | None = None, deterministic: bool = True
    ) -> tuple[np.ndarray, Any]:
        """The planned throttle for this step, as a ``(1,)`` float32 array."""
        if self._hidden is None:
            raise ConfigError(
                "the family oracle needs the env's hidden state: evaluate it with benchmarks.evaluation.evaluate "
                "(which calls env.unwrapped.bind_agent), or call oracle.bind_hidden_state(env.unwrapped.hidden_state)"
            )
        if episode_start is not None and bool(np.asarray(episode_start).reshape(-1)[0]):
            self.reset()
        hidden = self._hidden()
        d, v = hidden["ego_state"]
        off = self._plan is None or self._i >= len(self._plan)
        if not off and self._i > 0:
            expected = self._states[self._i - 1]
            off = abs(expected[0] - d) > self.tolerance or abs(expected[1] - v) > self.tolerance
        if off:
            self._plan, self._states = self.plan(hidden)
            self._i = 0
            self.replans += 1
        u = float(self._plan[self._i])
        self._i += 1
        return np.array([u], dtype=np.float32), state
