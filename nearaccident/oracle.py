"""The oracle: a minimum-time, collision-free throttle planner over the env's exact model.

The ado's constant speed is in the observation, so the whole future of an episode
is a function of the ego's throttle plan. This planner simulates that future with the
env's own equations, vectorised over many candidate plans:

- highway-env kinematics at ``simulation_frequency`` (40 Hz) substeps of ``h``:
  ``x += v h``, then ``v = clip(v + throttle_accel * u * h, v_min, v_max)``, the ado
  at constant speed (``kinematics.Vehicle.step`` with zero steering, then the env's
  speed clamp);
- highway-env's collision test after every substep (``Road.step`` ->
  ``handle_collisions`` -> ``utils.are_polygons_intersecting``): two axis-aligned
  5 m x 2 m rectangles, the ego's one extended by one substep of *relative*
  displacement. In crossing-centred coordinates (``e`` the ego's and ``a`` the ado's
  signed distance past the centre) it flags a collision iff
  ``-R - v_ado h <= a <= R`` and ``-R - v_ego h <= e <= R`` with
  ``R = (length + width) / 2 = 3.5`` m. The planner inflates ``R`` by
  ``safety_margin`` (5 cm) so float32 rounding of the observation can never matter.
  highway-env's round pre-check only removes collisions, so this test is conservative.

Candidate plans are "throttle ``u`` for ``k`` policy steps, then full throttle", for
``u`` on a grid over [-1, 1] and every ``k``. Full throttle maximises the ego's
position at every instant, so if it is collision-free it is time-optimal; otherwise
the ado must pass first, and brake-then-full-throttle is the time-optimal shape for
reaching the zone just as the ado leaves it. The plan is made once per episode and
re-made only if an observation departs from its prediction.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from nearaccident.env import SCENARIO_DEFAULTS
from nearaccident.experts import unpack
from nearaccident.scenario import CAR_HALF_EXTENT as HALF_EXTENT


@dataclass(frozen=True)
class PlannerConfig:
    """Env constants and search grid of the oracle.

    Attributes:
        crossing_pos: crossing centre, seed frame [m].
        success_pos: success when ego_pos exceeds it [m].
        throttle_accel: acceleration per unit throttle [m/s^2].
        speed_range: ego speed clamp [m/s].
        max_steps: policy steps per episode.
        substeps: simulation substeps per policy step.
        dt: policy step [s].
        safety_margin: inflation of the collision half-extent [m].
        throttle_grid: number of first-phase throttle levels on [-1, 1].
    """

    crossing_pos: float = float(SCENARIO_DEFAULTS["crossing_pos"])
    success_pos: float = float(SCENARIO_DEFAULTS["success_pos"])
    throttle_accel: float = float(SCENARIO_DEFAULTS["throttle_accel"])
    speed_range: tuple[float, float] = tuple(map(float, SCENARIO_DEFAULTS["ego_speed_range"]))
    max_steps: int = int(SCENARIO_DEFAULTS["max_steps"])
    substeps: int = int(SCENARIO_DEFAULTS["simulation_frequency"] // SCENARIO_DEFAULTS["policy_frequency"])
    dt: float = 1.0 / SCENARIO_DEFAULTS["policy_frequency"]
    safety_margin: float = 0.05
    throttle_grid: int = 41

    @classmethod
    def from_config(cls, config: dict[str, Any] | None = None, **overrides: Any) -> PlannerConfig:
        """Planner constants from an env config (missing keys take the env defaults)."""
        cfg = {**SCENARIO_DEFAULTS, **(config or {})}
        return cls(
            crossing_pos=float(cfg["crossing_pos"]),
            success_pos=float(cfg["success_pos"]),
            throttle_accel=float(cfg["throttle_accel"]),
            speed_range=(float(cfg["ego_speed_range"][0]), float(cfg["ego_speed_range"][1])),
            max_steps=int(cfg["max_steps"]),
            substeps=int(cfg["simulation_frequency"] // cfg["policy_frequency"]),
            dt=1.0 / cfg["policy_frequency"],
            **overrides,
        )


@dataclass(frozen=True)
class Plan:
    """A throttle plan and its predicted outcome.

    Attributes:
        throttles: throttle of each remaining policy step, shape ``(n,)``.
        steps: policy steps to success (``None`` if no candidate plan succeeds).
        collision_free: whether the plan avoids the (inflated) collision test.
    """

    throttles: np.ndarray
    steps: int | None
    collision_free: bool


def rollout(
    throttles: np.ndarray, ego_pos: float, ego_speed: float, ado_pos: float, ado_speed: float, cfg: PlannerConfig
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Simulate candidate plans ``throttles`` (``(n_plans, n_steps)``) exactly.

    Returns:
        ``(success_step, collided, ego_states)``: the 1-based policy step of success
        (0 if none within the plan), whether the plan collides before succeeding,
        and ``(n_steps, n_plans, 2)`` ego ``[pos, speed]`` after each policy step.
    """
    n, steps = throttles.shape
    h = cfg.dt / cfg.substeps
    r = HALF_EXTENT + cfg.safety_margin
    lo, hi = cfg.speed_range
    e = np.full(n, ego_pos - cfg.crossing_pos)
    v = np.full(n, ego_speed)
    a = cfg.crossing_pos - ado_pos  # the ado's distance past the centre (same for all plans)
    done = np.zeros(n, dtype=bool)
    collided = np.zeros(n, dtype=bool)
    success = np.zeros(n, dtype=np.int64)
    states = np.zeros((steps, n, 2))
    target = cfg.success_pos - cfg.crossing_pos
    for t in range(steps):
        acc = cfg.throttle_accel * np.clip(throttles[:, t], -1.0, 1.0)
        for _ in range(cfg.substeps):
            e = e + v * h
            v = np.clip(v + acc * h, lo, hi)
            a = a + ado_speed * h
            if -r - ado_speed * h <= a <= r:
                hit = (e >= -r - v * h) & (e <= r) & ~done
                collided |= hit
                done |= hit
        states[t, :, 0] = e + cfg.crossing_pos
        states[t, :, 1] = v
        won = (e > target) & ~done
        success[won] = t + 1
        done |= won
        if done.all():
            states[t + 1 :] = states[t]
            break
    return success, collided, states


def plan(
    ego_pos: float, ego_speed: float, ado_pos: float, ado_speed: float, cfg: PlannerConfig, steps_left: int
) -> Plan:
    """The minimum-time collision-free plan from a state, over the candidate family.

    Args:
        ego_pos, ego_speed, ado_pos, ado_speed: the state in SI units, seed frame.
        cfg: planner constants.
        steps_left: policy steps before the episode times out.
    """
    steps_left = max(int(steps_left), 1)
    # The ado must pass first: how long until it has left the zone, in policy steps.
    r = HALF_EXTENT + cfg.safety_margin
    clear_s = max(0.0, (r + 1.0 - (cfg.crossing_pos - ado_pos)) / max(ado_speed, 1e-6))
    k_max = min(steps_left, int(np.ceil(clear_s / cfg.dt)) + 2)
    throttles, steps, _ = search(
        lambda u: rollout(u, ego_pos, ego_speed, ado_pos, ado_speed, cfg), steps_left, k_max, cfg.throttle_grid
    )
    return Plan(throttles, steps, steps is not None)


def search(
    simulate: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]], steps: int, k_max: int, grid: int
) -> tuple[np.ndarray, int | None, np.ndarray | None]:
    """The one plan search of every near-accident oracle: the fastest collision-free candidate plan.

    Candidates are full throttle, then "throttle ``u`` for ``k`` steps, then full throttle" for
    ``u`` on ``grid`` levels over [-1, 1) and ``k`` in 1..``k_max``; among equally fast plans it
    prefers the one that brakes least (largest ``u``, then shortest ``k``).

    Args:
        simulate: ``simulate(throttles (n, steps)) -> (success_step, collided, states (steps, n, ...))``,
            the scenario's exact rollout with its collision test.
        steps: policy steps left in the episode.
        k_max: the longest first phase tried.
        grid: throttle levels on [-1, 1] (the last, full throttle, is the first candidate).

    Returns:
        ``(throttles, success_step, states)``: the plan, its 1-based step of success and its
        predicted states; when no candidate succeeds, full braking with ``None`` and ``None``.
    """
    full = np.ones((1, steps))
    success, collided, states = simulate(full)
    if success[0] and not collided[0]:
        return full[0], int(success[0]), states[:, 0]
    levels = np.linspace(-1.0, 1.0, grid)[:-1]  # u = 1 is full throttle, done above
    uu, kk = (x.ravel() for x in np.meshgrid(levels, np.arange(1, k_max + 1), indexing="ij"))
    throttles = np.where(np.arange(steps)[None, :] < kk[:, None], uu[:, None], 1.0)
    success, collided, states = simulate(throttles)
    ok = (success > 0) & ~collided
    if not ok.any():
        # No candidate succeeds in time: brake fully and wait (never enter the zone if avoidable).
        return np.full(steps, -1.0), None, None
    score = np.where(ok, success, np.iinfo(np.int64).max)
    best = np.flatnonzero(score == score.min())
    best = best[np.lexsort((kk[best], -uu[best]))][0]
    return throttles[best], int(success[best]), states[:, best]


class Oracle:
    """Agent that executes the planner's minimum-time collision-free plan.

    It plans from the first observation of an episode, predicts each next
    observation, and re-plans whenever the observation departs from the prediction
    by more than ``tolerance`` [m, m/s] (e.g. when started mid-episode).

    Args:
        config: the config of the env it drives in (``None``: the seed scenario's);
            :meth:`bind_config` replaces it, as ``evaluate`` does through the env.
        tolerance: re-planning threshold [m, m/s].
    """

    def __init__(self, config: dict[str, Any] | None = None, tolerance: float = 1e-3) -> None:
        self.tolerance = tolerance
        self.replans = 0
        self.bind_config(config)

    def bind_config(self, config: dict[str, Any] | None) -> None:
        """Plan over the model of env config ``config`` from now on (forgets the current plan)."""
        self.cfg = PlannerConfig.from_config(config)
        self.reset()

    def reset(self) -> None:
        """Forget the current plan (called at each episode start)."""
        self._plan: np.ndarray | None = None
        self._states: np.ndarray | None = None
        self._i = 0
        self._t = 0

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Return the planned throttle for this step as a ``(1,)`` float32 array."""
        ego_pos, ego_speed, ado_pos, ado_speed = unpack(observation)  # the seed's one observation decoding
        if episode_start is not None and bool(np.asarray(episode_start).reshape(-1)[0]):
            self.reset()
        if self._plan is None or self._i >= len(self._plan) or not self._on_track(ego_pos, ego_speed):
            steps_left = self.cfg.max_steps - self._t
            p = plan(ego_pos, ego_speed, ado_pos, ado_speed, self.cfg, steps_left)
            _, _, states = rollout(p.throttles[None, :], ego_pos, ego_speed, ado_pos, ado_speed, self.cfg)
            self._plan, self._states, self._i = p.throttles, states[:, 0, :], 0
            self.replans += 1
        u = float(self._plan[self._i])
        self._i += 1
        self._t += 1
        return np.array([u], dtype=np.float32), state

    def _on_track(self, ego_pos: float, ego_speed: float) -> bool:
        if self._i == 0:
            return True
        expected = self._states[self._i - 1]
        return abs(expected[0] - ego_pos) <= self.tolerance and abs(expected[1] - ego_speed) <= self.tolerance
