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

Integration is highway-env's ``Vehicle.step`` on a straight lane: ``a += v h``, then
``v += accel h``, then the env clamps ``v >= 0``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

BEHAVIOURS: tuple[str, ...] = ("run", "yield", "absent")


@dataclass(frozen=True)
class AdoParams:
    """One episode's drawn ado.

    Attributes:
        behaviour: one of :data:`BEHAVIOURS`.
        start: initial ``a`` [m] (negative: before the crossing).
        speed: initial speed [m/s].
        stop_at: ``a`` where a yielding ado's centre stops [m].
        yield_decel: deceleration at which a yielding ado starts braking [m/s^2].
    """

    behaviour: str
    start: float
    speed: float
    stop_at: float
    yield_decel: float


def acceleration(p: AdoParams, a: float, v: float) -> float:
    """The ado's acceleration [m/s^2] at state ``(a, v)``."""
    if p.behaviour != "yield" or v <= 0.0:
        return 0.0
    to_stop = p.stop_at - a
    if to_stop <= v * v / (2.0 * p.yield_decel):
        return -max(v * v / (2.0 * max(to_stop, 0.05)), p.yield_decel)
    return 0.0


def simulate(p: AdoParams, a: float, v: float, h: float, substeps: int) -> np.ndarray:
    """The ado's ``a`` after each of ``substeps`` substeps of ``h`` [s], from state ``(a, v)``.

    Returns:
        ``(substeps, 2)`` array of ``(a, v)`` after each substep.
    """
    out = np.empty((substeps, 2))
    for i in range(substeps):
        acc = acceleration(p, a, v)
        a = a + v * h
        v = max(v + acc * h, 0.0)
        out[i] = a, v
    return out
