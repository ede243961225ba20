"""What a car observes: 34 lidar rays and 10 values of its motion and place on the track.

The table of the 44 values is in :class:`racing.env.RacingEnv`'s docstring (the
spec). :class:`Observer` computes them for every car at once: the rays with
:func:`racing.sensors.lidar` (or the pymunk reference, :func:`racing.sensors.pymunk_lidar`),
values 34-43 with one numba kernel. Units are SI up to here; this is the one place
where they are scaled.
"""

from __future__ import annotations

import math

import numpy as np
import pymunk
from gymnasium import spaces
from numba import njit

from racing.config import RaceConfig
from racing.physics import CAR_MASK, OBSTACLE_MASK, CarParams, World
from racing.sensors import lidar, pymunk_lidar
from racing.track import Track, heading_at

OBS_SIZE = 44
N_RAYS = 34
SPEED_SCALE = 40.0  # [m/s]
YAW_SCALE = 4.0  # [rad/s]
LOOKAHEAD = 40.0  # [m] of centreline for the upcoming-turn value
VECTOR_BOUND = np.array([1.5, 1.5, 2.0, 1.0, 1.0, 1.0, 1.0, 1.0, 3.0, 2.0], dtype=np.float32)
"""Bounds of values 34-43 (each clipped to +-bound)."""


def observation_space() -> spaces.Box:
    """``Box(44,) float32``: rays in [0, 1], values 34-43 within +-:data:`VECTOR_BOUND`."""
    low = np.zeros(OBS_SIZE, dtype=np.float32)
    high = np.ones(OBS_SIZE, dtype=np.float32)
    low[N_RAYS:], high[N_RAYS:] = -VECTOR_BOUND, VECTOR_BOUND
    return spaces.Box(low, high, dtype=np.float32)


@njit(cache=True)
def _vector_obs(state, proj, s_at, headings, length, lookahead, start_xy, start_heading, pos_scale, bound):  # noqa: ANN001, ANN202
    """Observation values 34-43 of every car (see :class:`racing.env.RacingEnv`), clipped to +-bound."""
    n = state.shape[0]
    turn = heading_at(s_at, headings, length, proj[:, 0] + lookahead) - heading_at(
        s_at, headings, length, proj[:, 0].copy()
    )
    out = np.empty((n, 10), dtype=np.float32)
    cs, ss = math.cos(start_heading), math.sin(start_heading)
    for i in range(n):
        h = state[i, 2]
        c, s = math.cos(h), math.sin(h)
        vx, vy = state[i, 3], state[i, 4]
        dx, dy = state[i, 0] - start_xy[0], state[i, 1] - start_xy[1]
        err = (h - proj[i, 2] + math.pi) % (2 * math.pi) - math.pi
        values = (
            (vx * c + vy * s) / SPEED_SCALE,
            (-vx * s + vy * c) / SPEED_SCALE,
            state[i, 5] / YAW_SCALE,
            math.sin(h - start_heading),
            math.cos(h - start_heading),
            (dx * cs + dy * ss) / pos_scale,
            (-dx * ss + dy * cs) / pos_scale,
            err / math.pi,
            proj[i, 1] / proj[i, 3],
            turn[i] / (math.pi / 2),
        )
        for k in range(10):
            out[i, k] = min(max(values[k], -bound[k]), bound[k])
    return out


class Observer:
    """The observations of every car of a race on ``track``.

    Args:
        track: the track (its walls for the rays, its start line as the frame of values 37-40).
        config: the race's settings (ray ranges, noise, lidar backend).
        car: the cars' size (the rays skip a car's own box).
    """

    def __init__(self, track: Track, config: RaceConfig, car: CarParams) -> None:
        self.track, self.config, self.car = track, config, car
        self.space = observation_space()
        self._bound = self.space.high[N_RAYS:]
        self._static_segments = track.static_segments()[0]
        start = track.pose_at(0.0)
        self._start_xy = start[:2].copy()
        self._start_heading = float(start[2])
        self._pos_scale = float(np.ceil(np.max(np.linalg.norm(track.centreline - self._start_xy, axis=1)) + 20.0))
        self._obstacle_filter = pymunk.ShapeFilter(mask=OBSTACLE_MASK)
        self._car_filters = [pymunk.ShapeFilter(group=i + 1, mask=CAR_MASK) for i in range(config.num_agents)]

    def observe(self, world: World, state: np.ndarray, proj: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Shape (N, 44) float32, one row per car (parked cars included).

        Args:
            world: the race's world (the pymunk backend queries its space).
            state: :meth:`racing.physics.World.state`.
            proj: :meth:`racing.track.Track.project` of the cars' positions.
            rng: the env's ``np_random`` (ray noise).
        """
        cfg = self.config
        if cfg.lidar_backend == "numba":
            rays = lidar(
                state[:, :3],
                self._static_segments,
                self.car.length,
                self.car.width,
                world.active,
                cfg.obstacle_range,
                cfg.car_range,
                rng,
                cfg.ray_noise_std,
            )
        else:
            rays = pymunk_lidar(
                world.space,
                state[:, :3],
                world.active,
                cfg.obstacle_range,
                cfg.car_range,
                self._obstacle_filter,
                self._car_filters,
            )
            if cfg.ray_noise_std > 0.0:
                rays = np.clip(rays + rng.normal(0.0, cfg.ray_noise_std, rays.shape), 0.0, 1.0).astype(np.float32)
        t = self.track
        vec = _vector_obs(
            state,
            proj,
            t.s,
            t.headings,
            t.length,
            LOOKAHEAD,
            self._start_xy,
            self._start_heading,
            self._pos_scale,
            self._bound,
        )
        return np.concatenate([rays, vec], axis=1)


__all__ = [
    "LOOKAHEAD",
    "N_RAYS",
    "OBS_SIZE",
    "SPEED_SCALE",
    "VECTOR_BOUND",
    "YAW_SCALE",
    "Observer",
    "observation_space",
]
