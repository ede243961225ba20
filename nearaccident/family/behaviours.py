"""Ado behaviour models of the near-accident family, on one 1-D coordinate.

An ado drives a straight route through the crossing. Its state is ``(a, v)``: ``a`` the
signed distance past the crossing centre along its route [m] (negative before it),
``v`` its speed [m/s]. A behaviour is a pure function of that state and of the ado's
drawn parameters, so the env (through highway-env's kinematics) and the oracle (through
:func:`simulate`) integrate the same law:

- ``run``: constant speed, never yields (H-ReIL's careless ado).
- ``yield``: constant speed until it must brake at ``yield_decel`` to stop with its
  centre ``stop_distance`` before the crossing centre, then brakes at the constant
  deceleration that stops it there, and waits there for the rest of the episode.
  Until it starts braking it is indistinguishable from ``run``.
- ``absent``: no ado this episode (the ``run`` car of an occluded scenario is present
  with some probability only).
- ``halt``: a lead car that brakes like ``yield`` (at ``yield_decel``, harder than the
  ego can) to stop with its centre at ``stop_at``, waits there until ``resume_t``, then
  accelerates at ``resume_accel`` back to its speed. Until it brakes it is ``run``.
- ``swerve_early`` and ``swerve_late``: a wrong-way car, driving ``lane_offset`` to the
  left of its lane (in the ego's), at constant speed; from ``a = swerve_at`` it moves
  back into its lane over ``swerve_length`` metres (a half-cosine, :func:`lateral`).
  The two differ only in where ``swerve_at`` is drawn from.

A behaviour's acceleration depends on ``(a, v)`` and the ado's clock ``t`` [s] (only
``halt`` reads it); its sideways shift on ``a`` alone. Nothing depends on the ego, so the
oracle predicts an ado exactly.

Integration is highway-env's ``Vehicle.step`` on a straight lane: ``a += v h``, then
``v += accel h``, then the env clamps ``v >= 0``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

BEHAVIOURS: tuple[str, ...] = ("run", "yield", "absent", "halt", "swerve_early", "swerve_late")


@dataclass(frozen=True)
class AdoParams:
    """One episode's drawn ado.

    Attributes:
        behaviour: one of :data:`BEHAVIOURS`.
        start: initial ``a`` [m] (negative: before the crossing).
        speed: initial speed [m/s].
        stop_at: ``a`` where a yielding ado's centre stops [m].
        yield_decel: deceleration at which a yielding (or halting) ado starts braking [m/s^2].
        resume_t: ado clock [s] at which a halted ado drives on (``inf``: never).
        resume_accel: its acceleration back to ``speed`` [m/s^2].
        lane_offset: sideways shift to its left before it swerves [m] (0: in its lane).
        swerve_at: ``a`` where its swerve back into its lane starts [m].
        swerve_length: distance it swerves over [m].
    """

    behaviour: str
    start: float
    speed: float
    stop_at: float
    yield_decel: float
    resume_t: float = math.inf
    resume_accel: float = 0.0
    lane_offset: float = 0.0
    swerve_at: float = math.inf
    swerve_length: float = 1.0


def acceleration(p: AdoParams, a: float, v: float, t: float = 0.0) -> float:
    """The ado's acceleration [m/s^2] at state ``(a, v)`` and clock ``t`` [s]."""
    if p.behaviour == "halt" and t >= p.resume_t:
        return p.resume_accel if v < p.speed else 0.0
    if p.behaviour not in ("yield", "halt") or v <= 0.0:
        return 0.0
    to_stop = p.stop_at - a
    if to_stop <= v * v / (2.0 * p.yield_decel):
        return -max(v * v / (2.0 * max(to_stop, 0.05)), p.yield_decel)
    return 0.0


def lateral(p: AdoParams, a: float | np.ndarray) -> float | np.ndarray:
    """The ado's sideways shift to its left [m] at ``a``: ``lane_offset`` before ``swerve_at``, 0 after the swerve."""
    if p.lane_offset == 0.0:
        return np.zeros_like(a) if isinstance(a, np.ndarray) else 0.0
    if not isinstance(a, np.ndarray):  # one ado pose per substep: the array path's float64 ops, without arrays
        u = min(max((float(a) - p.swerve_at) / p.swerve_length, 0.0), 1.0)
        return float(p.lane_offset * 0.5 * (1.0 + np.cos(np.pi * u)))
    u = np.clip((np.asarray(a, dtype=np.float64) - p.swerve_at) / p.swerve_length, 0.0, 1.0)
    out = p.lane_offset * 0.5 * (1.0 + np.cos(np.pi * u))
    return out if isinstance(a, np.ndarray) else float(out)


def lateral_slope(p: AdoParams, a: float) -> float:
    """d lateral / d a at ``a`` (the heading offset is its arctangent)."""
    if p.lane_offset == 0.0 or not (p.swerve_at < a < p.swerve_at + p.swerve_length):
        return 0.0
    u = (a - p.swerve_at) / p.swerve_length
    return float(-p.lane_offset * 0.5 * np.pi * np.sin(np.pi * u) / p.swerve_length)


def simulate(p: AdoParams, a: float, v: float, h: float, substeps: int, t: float = 0.0) -> np.ndarray:
    """The ado's ``a`` after each of ``substeps`` substeps of ``h`` [s], from state ``(a, v)`` at clock ``t``.

    Returns:
        ``(substeps, 2)`` array of ``(a, v)`` after each substep.
    """
    out = np.empty((substeps, 2))
    for i in range(substeps):
        acc = acceleration(p, a, v, t)
        a = a + v * h
        v = max(v + acc * h, 0.0)
        t += h
        out[i] = a, v
    return out


def stop_time(p: AdoParams, h: float, horizon: float = 60.0) -> float:
    """Clock [s] at which a ``yield`` or ``halt`` ado starting at ``(start, speed)`` comes to rest (``inf``: never)."""
    a, v, t = p.start, p.speed, 0.0
    still = AdoParams(**{**p.__dict__, "resume_t": math.inf})
    while t < horizon:
        acc = acceleration(still, a, v, t)
        a, v, t = a + v * h, max(v + acc * h, 0.0), t + h
        if v == 0.0:
            return t
    return math.inf
