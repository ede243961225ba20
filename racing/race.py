"""The state of a race and its events: laps, checkpoints, timers, pits, positions, overtakes.

:class:`RaceState` holds what the physics does not: per car, the checkpoints passed
this lap, laps and lap times, whether its race has started or finished, spin and
stuck timers, pit resets and the race order. It turns the world's trigger-zone
events into laps and checkpoint rewards (:meth:`RaceState.process_events`), its
timers into pit resets (:meth:`RaceState.advance`) and the cars' arc lengths into
positions and overtakes (:meth:`RaceState.update_order`). The rules are those of
:class:`racing.env.RacingEnv`'s docstring.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from racing.config import RaceConfig, check_order
from racing.physics import Contact, World
from racing.rewards import MAX_PROGRESS_SPEED, RewardConfig, add_progress
from racing.track import Track, project_points

_OUTER, _INNER, _BUILDING = int(Contact.OUTER_BORDER), int(Contact.INNER_BORDER), int(Contact.BUILDING)


@njit(cache=True)
def _timers(state, active, infield_count, in_infield, contact_active, spin, stuck, infield_time, infield_reward, dt, spin_rate, spin_time, stuck_speed, stuck_time, infield_w, infield_rate):  # noqa: ANN001, ANN202  # fmt: skip
    """Infield reward and time, spin and stuck timers (updated in place); returns (in_infield, to_reset)."""
    n = state.shape[0]
    inside_now = np.zeros(n, dtype=np.bool_)
    to_reset = np.zeros(n, dtype=np.bool_)
    for i in range(n):
        inside = infield_count[i] > 0
        if inside and not in_infield[i]:
            infield_reward[i] += infield_w
        elif in_infield[i] and not inside:
            infield_reward[i] -= infield_w
        if inside:
            infield_reward[i] += infield_rate * dt
            infield_time[i] += dt
        inside_now[i] = inside
        spin[i] = spin[i] + dt if abs(state[i, 5]) > spin_rate else 0.0
        touching = contact_active[i, _OUTER] > 0 or contact_active[i, _INNER] > 0 or contact_active[i, _BUILDING] > 0
        slow = math.hypot(state[i, 3], state[i, 4]) < stuck_speed
        stuck[i] = stuck[i] + dt if (slow and touching) else 0.0
        to_reset[i] = active[i] and (spin[i] >= spin_time or stuck[i] >= stuck_time)
    return inside_now, to_reset


@njit(cache=True)
def _race_order(s, laps, started, passed, finished, finish_rank, length, n_laps, ahead, active, was_reset, overtakes):  # noqa: ANN001, ANN202  # fmt: skip
    """Race distance [m] and position of every car; counts overtakes in place.

    A car's race distance is laps x length plus its arc length (negative before the
    line until the lap's first checkpoint). Car i overtakes j when its distance gets
    2 m ahead of j's (the hysteresis keeps side-by-side cars from counting every
    step). Positions lost by a car reset to the pit, finished or parked are not
    overtakes for the others.
    """
    n = s.shape[0]
    dist = np.empty(n)
    for i in range(n):
        if finished[i]:
            dist[i] = (n_laps + 1) * length - finish_rank[i]
        else:
            pos = s[i] if (started[i] and passed[i] > 0) else (s[i] - length if s[i] > length / 2 else s[i])
            dist[i] = laps[i] * length + pos
    ranks = np.ones(n, dtype=np.int64)
    for i in range(n):
        for j in range(n):
            if i == j:
                continue
            if dist[j] > dist[i]:
                ranks[i] += 1
            gap = dist[i] - dist[j]
            now = True if gap > 2.0 else (False if gap < -2.0 else ahead[i, j])
            if now and not ahead[i, j] and active[i] and active[j] and not finished[j] and not was_reset[j]:
                overtakes[i] += 1
            ahead[i, j] = now
    return dist, ranks


@njit(cache=True)
def race_orders(s, laps, started, passed, finished, finish_rank, lengths, n_laps, ahead, active, was_reset, overtakes, dist, ranks, n):  # noqa: ANN001, ANN201, E501  # fmt: skip
    """:func:`_race_order` of ``len(lengths)`` races of ``n`` cars each, into ``dist`` and ``ranks`` (car ``r n + i`` is car i of race r).

    ``ahead`` has shape (R, n, n); every other array is of one value per car of every race.
    """
    for r in range(lengths.shape[0]):
        a, b = r * n, (r + 1) * n
        d, k = _race_order(s[a:b], laps[a:b], started[a:b], passed[a:b], finished[a:b], finish_rank[a:b], lengths[r], n_laps, ahead[r], active[a:b], was_reset[a:b], overtakes[a:b])  # noqa: E501  # fmt: skip
        dist[a:b] = d
        ranks[a:b] = k


timers = _timers
"""The infield, spin and stuck timers of every car (:meth:`RaceState.advance`), for a batch of races' cars at once."""


@njit(cache=True)
def _advance(state, prev_s, centreline, s_at, lengths, headings, half_width, active, progress, per_m, limit, infield_count, in_infield, contact_active, spin, stuck, infield_time, infield_reward, dt, spin_rate, spin_time, stuck_speed, stuck_time, infield_w, infield_rate):  # noqa: ANN001, ANN202, E501  # fmt: skip
    """:meth:`RaceState.advance` in one compiled call: projection, progress term, timers; returns (proj, to_reset, resets)."""
    proj = project_points(np.ascontiguousarray(state[:, :2]), centreline, s_at, lengths[0], headings, half_width)
    if per_m != 0.0:
        add_progress(progress, proj[:, 0].copy(), prev_s, lengths, active, per_m, limit)
    inside, to_reset = _timers(state, active, infield_count, in_infield, contact_active, spin, stuck, infield_time, infield_reward, dt, spin_rate, spin_time, stuck_speed, stuck_time, infield_w, infield_rate)  # noqa: E501  # fmt: skip
    in_infield[:] = inside
    return proj, to_reset, int(to_reset.sum())


def advance(
    state: np.ndarray,
    prev_s: np.ndarray,
    track: Track,
    lengths: np.ndarray,
    world: Any,
    timed: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    terms: dict[str, np.ndarray],
    config: RaceConfig,
    weights: RewardConfig,
    dt: float,
) -> tuple[np.ndarray, np.ndarray, int]:
    """After one control step, in one compiled call: projection, progress term, infield term and time, spin and stuck timers.

    For the cars of one race, or of several races on the same ``track``.

    Args:
        state: the world's :meth:`racing.physics.World.state` after the step.
        prev_s: the cars' arc lengths before the step (the progress term's start).
        track: the track they all race on.
        lengths: its length [m], one per car.
        world: the world (``active``, ``infield_count``, ``contact_active``).
        timed: the cars' ``in_infield``, ``spin``, ``stuck`` and ``infield_time`` arrays, updated in place.
        terms: the step's reward rows (``progress`` and ``infield`` are added to in place).
        config, weights: the race's settings and reward weights.
        dt: the control step [s].

    Returns:
        ``(proj, to_reset, resets)``: :meth:`racing.track.Track.project` of the cars' positions,
        which cars go to the pit (spun out or stuck) and how many.
    """
    in_infield, spin, stuck, infield_time = timed
    return _advance(
        state, prev_s, track.centreline, track.s, lengths, track.headings, track.half_width, world.active,
        terms["progress"], weights.progress_per_m, MAX_PROGRESS_SPEED * dt, world.infield_count, in_infield,
        world.contact_active, spin, stuck, infield_time, terms["infield"], dt, config.spin_yaw_rate, config.spin_time,
        config.stuck_speed, config.stuck_time, weights.infield, weights.infield_per_s,
    )  # fmt: skip


def draw_start(
    track: Track, n: int, start_jitter: float, rng: np.random.Generator, options: dict[str, Any]
) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
    """A race's start (see :meth:`racing.env.RacingEnv.reset`): grid order, pit order and each car's pose.

    Draws from ``rng`` in this order: the grid permutation, the pit permutation (with
    ``options["pit_order"] == "random"``), then each car's jitter (``start_jitter > 0``).
    """
    n_grid, n_pit = len(track.grid_slots), len(track.pit_slots)
    order = rng.permutation(n_grid)[:n]
    if "grid_order" in options:
        order = check_order("grid_order", options["grid_order"], n, n_grid)
    pits = options.get("pit_order")
    if isinstance(pits, str) and pits == "random":
        pits = rng.permutation(n_pit)[:n]
    pit_order = np.arange(n) if pits is None else check_order("pit_order", pits, n, n_pit)
    poses = []
    for i in range(n):
        pose = track.grid_slots[order[i]].copy()
        if start_jitter > 0:
            along, across = rng.uniform(-start_jitter, start_jitter, 2)
            c, s_ = np.cos(pose[2]), np.sin(pose[2])
            pose[:2] += (along * c - across * s_, along * s_ + across * c)
        poses.append(pose)
    return order, pit_order, poses


class RaceState:
    """The bookkeeping of one race of ``config.num_agents`` cars on ``track``.

    Attributes (arrays of one value per car):
        laps: laps completed.
        passed: checkpoints passed in order this lap.
        started: whether its race has started (it crossed the start line).
        lap_start: when its current lap started [s].
        lap_times: its completed laps' times [s].
        finished: whether it completed its laps.
        race_time: time at which it finished [s] (NaN until then).
        finish_rank: its finishing position (0 until finished).
        resets: spin-out or stuck resets to the pit.
        overtakes: overtakes made.
        infield_time: seconds spent in the infield.
        returns: undiscounted return so far.
        dist: race distance [m] (see :func:`_race_order`).
        ranks: current position (1 = leading).

    Args:
        track: the track.
        config: the race's settings.
        weights: the reward weights.
        arrays: optional preallocated arrays, by name (``laps``, ``passed``, ``started``,
            ``lap_start``, ``finished``, ``race_time``, ``finish_rank``, ``resets``,
            ``overtakes``, ``infield_time``, ``returns``, ``spin``, ``stuck``,
            ``in_infield``, ``ahead``, ``dist``, ``ranks``): the state is written into them
            and kept there, so that they can be views of one batch of races
            (:mod:`racing.shared_space`) stepped by :func:`race_orders` and :func:`timers`.
    """

    def __init__(
        self, track: Track, config: RaceConfig, weights: RewardConfig, arrays: dict[str, np.ndarray] | None = None
    ) -> None:
        n = config.num_agents
        self.track, self.config, self.weights = track, config, weights
        self.n_between = len(track.checkpoints) - 1  # checkpoints between two line crossings

        def own(name: str, value: np.ndarray) -> np.ndarray:
            """``value``, or written into the caller's ``arrays[name]`` (a view of a batch of races) and that returned."""
            if arrays is None:
                return value
            arrays[name][...] = value
            return arrays[name]

        self.laps = own("laps", np.zeros(n, dtype=np.int64))
        self.passed = own("passed", np.zeros(n, dtype=np.int64))
        self.started = own("started", np.zeros(n, dtype=bool))
        self.lap_start = own("lap_start", np.zeros(n))
        self.lap_times: list[list[float]] = [[] for _ in range(n)]
        self.finished = own("finished", np.zeros(n, dtype=bool))
        self.race_time = own("race_time", np.full(n, np.nan))
        self.finish_rank = own("finish_rank", np.zeros(n, dtype=np.int64))
        self.resets = own("resets", np.zeros(n, dtype=np.int64))
        self.overtakes = own("overtakes", np.zeros(n, dtype=np.int64))
        self.infield_time = own("infield_time", np.zeros(n))
        self.returns = own("returns", np.zeros(n))
        self._spin = own("spin", np.zeros(n))
        self._stuck = own("stuck", np.zeros(n))
        self._inside: list[dict[int, tuple[float, int, tuple[Any, ...], str]]] = [{} for _ in range(n)]
        self._in_infield = own("in_infield", np.zeros(n, dtype=bool))
        self._ahead = own("ahead", np.zeros((n, n), dtype=np.bool_))
        self.dist = own("dist", np.zeros(n))
        self.ranks = own("ranks", np.ones(n, dtype=np.int64))
        self._lengths = np.full(n, track.length)  # the progress term's track length, per car

    def start_order(self, s: np.ndarray, active: np.ndarray) -> None:
        """Take the grid order from the cars' arc lengths ``s``: no overtakes counted."""
        n = self.config.num_agents
        self.update_order(s, active, np.zeros(n, dtype=np.bool_))
        self._ahead[...] = self.dist[:, None] > self.dist[None, :]
        self.overtakes[:] = 0

    # ------------------------------------------------------------------ events
    def _snapshot(self, i: int) -> tuple[Any, ...]:
        return (
            int(self.passed[i]),
            int(self.laps[i]),
            bool(self.started[i]),
            float(self.lap_start[i]),
            len(self.lap_times[i]),
            bool(self.finished[i]),
        )

    def _restore(self, i: int, snap: tuple[Any, ...]) -> None:
        self.passed[i], self.laps[i], self.started[i], self.lap_start[i], n_laps, self.finished[i] = snap
        del self.lap_times[i][n_laps:]

    def process_events(self, events: list[tuple[Any, ...]], terms: dict[str, np.ndarray]) -> None:
        """Laps, checkpoints and their rewards (into ``terms``) from the world's trigger-zone events."""
        rw, track = self.weights, self.track
        for event in events:
            if event[0] == "cp_enter":
                _, i, k, t, v_along, v_forward, cos_angle, lead = event
                if self.finished[i]:
                    continue
                snap = self._snapshot(i)
                entry_side = -1 if v_along >= 0 else 1
                if cos_angle <= 0.0 or v_forward < 0.0:
                    r, term = rw.wrong_way, "checkpoint"
                elif k == 0:
                    t_cross = t - max(lead, 0.0) / max(v_along, 0.1)
                    term = "lap"
                    if not self.started[i]:
                        r = 0.0
                        self.started[i] = True
                    else:
                        lap_time = max(t_cross - self.lap_start[i], 1e-3)
                        frac = self.passed[i] / self.n_between
                        r = rw.lap * frac * min(2.0, track.lap_time_ref / lap_time)
                        if self.passed[i] == self.n_between:
                            self.laps[i] += 1
                            self.lap_times[i].append(float(lap_time))
                            if self.laps[i] >= self.config.laps:
                                self.finished[i] = True
                                self.race_time[i] = t_cross
                                self.finish_rank[i] = int(self.finished.sum())
                    self.lap_start[i] = t_cross
                    self.passed[i] = 0
                elif self.started[i] and k == self.passed[i] + 1:
                    self.passed[i] += 1
                    r, term = rw.checkpoint * min(max(v_along / track.speed_ref, 0.0), 2.0), "checkpoint"
                else:
                    r, term = 0.0, "checkpoint"
                terms[term][i] += r
                self._inside[i][k] = (r, entry_side, snap, term)
            else:
                _, i, k, t, side = event
                entry = self._inside[i].pop(k, None)
                if entry is None or self.finished[i]:
                    continue
                r, entry_side, snap, term = entry
                exit_side = 1 if side >= 0 else -1
                if exit_side == entry_side:  # left through the side it came in: undo the entry
                    terms[term][i] -= r
                    self._restore(i, snap)

    def to_pit(self, i: int, world: World, pose: np.ndarray) -> None:
        """Reset car ``i`` to ``pose`` (its pit slot): its current lap restarts."""
        world.place(i, pose)
        self.resets[i] += 1
        self.started[i] = False
        self.passed[i] = 0
        self._inside[i].clear()
        self._spin[i] = self._stuck[i] = 0.0

    # ------------------------------------------------------------------ timers and order
    def advance(
        self, state: np.ndarray, world: World, prev_s: np.ndarray, terms: dict[str, np.ndarray], dt: float
    ) -> tuple[np.ndarray, np.ndarray, int]:
        """After one step: the cars' projection, the progress and infield terms, the spin and stuck timers (:func:`advance`)."""
        timed = (self._in_infield, self._spin, self._stuck, self.infield_time)
        return advance(state, prev_s, self.track, self._lengths, world, timed, terms, self.config, self.weights, dt)

    def update_order(self, s: np.ndarray, active: np.ndarray, was_reset: np.ndarray) -> None:
        """Race distances, positions and overtakes from the cars' arc lengths ``s`` (see :func:`_race_order`)."""
        self.dist[...], self.ranks[...] = _race_order(
            s,
            self.laps,
            self.started,
            self.passed,
            self.finished,
            self.finish_rank,
            self.track.length,
            self.config.laps,
            self._ahead,
            active,
            was_reset,
            self.overtakes,
        )
