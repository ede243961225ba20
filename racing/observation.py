"""What a car observes: 34 lidar rays and 10 values of its motion and of the road.

Two versions, the same size and layout (``RaceConfig.observation``; env IDs ``-v0``
and ``-v1``):

- **v0** (the published models'): values 37-40 are the car's heading and position
  in the start line's frame. They locate the car on one particular track.
- **v1** (track-agnostic): values 37-40 are the curvature of the road ahead instead;
  nothing in it says where on which track the car is, so a policy cannot memorise a
  track with it. The other 40 values are v0's, computed the same way.

| index | v0 | v1 | unit | range |
|---|---|---|---|---|
| 0-33 | rays (table in :class:`racing.env.RacingEnv`) | the same | / range | [0, 1] |
| 34 | forward speed in the car frame | the same | / 40 m/s | [-1.5, 1.5] |
| 35 | lateral speed in the car frame (left +) | the same | / 40 m/s | [-1.5, 1.5] |
| 36 | yaw rate (left +) | the same | / 4 rad/s | [-2, 2] |
| 37 | sin of the heading relative to the start line's direction | centreline curvature 10 m ahead (left +) | x 20 m | v0 [-1, 1], v1 [-2, 2] |
| 38 | cos of that heading | curvature 25 m ahead | x 20 m | v0 [-1, 1], v1 [-2, 2] |
| 39 | position along the start line's direction | curvature 45 m ahead | v0 / track extent, v1 x 20 m | v0 [-1, 1], v1 [-2, 2] |
| 40 | position across it (left +) | curvature 70 m ahead | v0 / track extent, v1 x 20 m | v0 [-1, 1], v1 [-2, 2] |
| 41 | heading error to the centreline tangent (left +) | the same | / pi | [-1, 1] |
| 42 | lateral offset from the centreline (left, infield side +) | the same | / half width | [-3, 3] |
| 43 | centreline heading change over the next 40 m (left +) | the same | / (pi / 2) | [-2, 2] |

The v1 curvature at ``d`` metres ahead (of the car's projection onto the
centreline) is the centreline's heading change over ``[d - 10, d + 10]`` m, which is
its mean curvature there times :data:`CURVATURE_WINDOW` (20 m): a 20 m-radius
left-hander reads 1, a straight 0, a right-hander negative. The heading is
interpolated linearly between the centreline segments' midpoints, so the values
change smoothly as the car moves.

:class:`Observer` computes them for every car at once: the rays with
:func:`racing.sensors.lidar` (or the pymunk reference, :func:`racing.sensors.pymunk_lidar`),
values 34-43 with numba kernels. Units are SI up to here; this is the one place
where they are scaled.
"""

from __future__ import annotations

import math

import numpy as np
import pymunk
from gymnasium import spaces
from numba import njit

from racing.catalogue import OBSERVATIONS
from racing.config import RaceConfig
from racing.physics import CAR_MASK, OBSTACLE_MASK, CarParams, World
from racing.sensors import one_race, pymunk_lidar, sense_races
from racing.track import Track, heading_at, smooth_heading_at

OBS_SIZE = 44
N_RAYS = 34
SPEED_SCALE = 40.0  # [m/s]
YAW_SCALE = 4.0  # [rad/s]
LOOKAHEAD = 40.0  # [m] of centreline for the upcoming-turn value
VECTOR_BOUND = np.array([1.5, 1.5, 2.0, 1.0, 1.0, 1.0, 1.0, 1.0, 3.0, 2.0], dtype=np.float32)
"""Bounds of values 34-43 of observation v0 (each clipped to +-bound)."""
ROAD_AHEAD = np.array([10.0, 25.0, 45.0, 70.0])
"""[m] ahead of the car where observation v1 reads the centreline's curvature (values 37-40)."""
CURVATURE_WINDOW = 20.0
"""[m] stretch of centreline over which each v1 curvature is averaged; also its scale."""
V1_VECTOR_BOUND = np.array([1.5, 1.5, 2.0, 2.0, 2.0, 2.0, 2.0, 1.0, 3.0, 2.0], dtype=np.float32)
"""Bounds of values 34-43 of observation v1 (a 10 m radius reads 2)."""
_ROAD = slice(3, 7)  # values 37-40 within the vector part


def observation_space(version: str = "v0") -> spaces.Box:
    """``Box(44,) float32``: rays in [0, 1], values 34-43 within +-:data:`VECTOR_BOUND` (v1: :data:`V1_VECTOR_BOUND`)."""
    low = np.zeros(OBS_SIZE, dtype=np.float32)
    high = np.ones(OBS_SIZE, dtype=np.float32)
    bound = V1_VECTOR_BOUND if version == "v1" else VECTOR_BOUND
    low[N_RAYS:], high[N_RAYS:] = -bound, bound
    return spaces.Box(low, high, dtype=np.float32)


def road_ahead(track: Track, s: np.ndarray, distances: np.ndarray = ROAD_AHEAD) -> np.ndarray:
    """Observation v1's values 37-40: the centreline's heading change over ``[d - 10, d + 10]`` m ahead of ``s``.

    Args:
        track: the track.
        s: the cars' arc lengths, shape (N,) [m].
        distances: how far ahead [m], shape (K,).

    Returns:
        Shape (N, K) [rad]: mean curvature over the window times :data:`CURVATURE_WINDOW`, unclipped.
    """
    s_mid, total = track.heading_nodes()
    bound = np.full(len(distances), np.inf)
    s = np.ascontiguousarray(s, dtype=np.float64)
    return _road_ahead(s_mid, track.headings, track.length, total, s, distances, CURVATURE_WINDOW, bound)


@njit(cache=True)
def _road_ahead(s_mid, headings, length, total, s, distances, window, bound):  # noqa: ANN001, ANN202
    """Heading change over ``window`` centred ``distances`` ahead of each ``s``, clipped to +-bound, shape (N, K)."""
    n, k = s.shape[0], distances.shape[0]
    ahead = np.empty(2 * n * k)
    for i in range(n):
        for j in range(k):
            ahead[2 * (i * k + j)] = s[i] + distances[j] + window / 2
            ahead[2 * (i * k + j) + 1] = s[i] + distances[j] - window / 2
    h = smooth_heading_at(s_mid, headings, length, total, ahead)
    out = np.empty((n, k))
    for i in range(n):
        for j in range(k):
            v = h[2 * (i * k + j)] - h[2 * (i * k + j) + 1]
            out[i, j] = min(max(v, -bound[j]), bound[j])
    return out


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


@njit(cache=True)
def _observe_races(state, proj, active, segments, seg_lo, seg_hi, car_length, car_width, obstacle_range, car_range, n, s_at, headings, length, lookahead, start_xy, start_heading, pos_scale, bound, v1, s_mid, total, road_bound):  # noqa: ANN001, ANN202, E501  # fmt: skip
    """Every car's whole observation (shape (R n, 44) float32) of ``R`` races of ``n`` cars on one track, in one call.

    The rays are :func:`racing.sensors.lidar_races`' (without noise), values 34-43 :func:`_vector_obs`'
    (``v1``: 37-40 replaced by :func:`_road_ahead`), the same floats as those calls made one by one.
    """
    rays = sense_races(state, active, segments, seg_lo, seg_hi, car_length, car_width, obstacle_range, car_range, n)
    vec = _vector_obs(state, proj, s_at, headings, length, lookahead, start_xy, start_heading, pos_scale, bound)
    if v1:
        road = _road_ahead(s_mid, headings, length, total, proj[:, 0].copy(), ROAD_AHEAD, CURVATURE_WINDOW, road_bound)
        for i in range(vec.shape[0]):
            for k in range(road.shape[1]):
                vec[i, _ROAD.start + k] = road[i, k]
    out = np.empty((rays.shape[0], OBS_SIZE), dtype=np.float32)
    out[:, :N_RAYS] = rays
    out[:, N_RAYS:] = vec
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
        self.version = getattr(config, "observation", OBSERVATIONS[0])
        self.space = observation_space(self.version)
        self._bound = self.space.high[N_RAYS:]
        self._road_bound = self._bound[_ROAD].astype(np.float64)
        self._heading_nodes = track.heading_nodes()
        self._static_segments = track.static_segments()[0]
        self._segments = np.ascontiguousarray(self._static_segments, dtype=np.float64).reshape(-1, 4)
        self._one_race = one_race(len(self._segments))
        start = track.pose_at(0.0)
        self._start_xy = start[:2].copy()
        self._start_heading = float(start[2])
        self._pos_scale = float(np.ceil(np.max(np.linalg.norm(track.centreline - self._start_xy, axis=1)) + 20.0))
        self._vector_args = (track.s, track.headings, track.length, LOOKAHEAD, self._start_xy, self._start_heading, self._pos_scale, self._bound)  # fmt: skip  # noqa: E501
        self._obstacle_filter = pymunk.ShapeFilter(mask=OBSTACLE_MASK)
        self._car_filters = [pymunk.ShapeFilter(group=i + 1, mask=CAR_MASK) for i in range(config.num_agents)]

    def vector(self, state: np.ndarray, proj: np.ndarray) -> np.ndarray:
        """Values 34-43 of every car's observation (of the config's version), shape (N, 10) float32.

        Args:
            state: the cars' :meth:`racing.physics.World.state`, in this track's coordinates.
            proj: :meth:`racing.track.Track.project` of their positions.
        """
        t = self.track
        vec = _vector_obs(state, proj, *self._vector_args)
        if self.version == "v1":
            s_mid, total = self._heading_nodes
            vec[:, _ROAD] = _road_ahead(
                s_mid, t.headings, t.length, total, proj[:, 0].copy(), ROAD_AHEAD, CURVATURE_WINDOW, self._road_bound
            )
        return vec

    def observe(self, world: World, state: np.ndarray, proj: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Shape (N, 44) float32, one row per car (parked cars included), of the config's observation version.

        Args:
            world: the race's world (the pymunk backend queries its space).
            state: :meth:`racing.physics.World.state`.
            proj: :meth:`racing.track.Track.project` of the cars' positions.
            rng: the env's ``np_random`` (ray noise).
        """
        cfg = self.config
        if cfg.lidar_backend == "numba":
            obs = self.observe_races(state, proj, world.active, *self._one_race, cfg.num_agents)
            if cfg.ray_noise_std > 0.0:  # as racing.sensors.lidar adds it
                noise = rng.normal(0.0, cfg.ray_noise_std, size=(len(obs), N_RAYS))
                obs[:, :N_RAYS] = np.clip(obs[:, :N_RAYS] + noise, 0.0, 1.0)
            return obs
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
        vec = self.vector(state, proj)
        return np.concatenate([rays, vec], axis=1)

    def observe_races(
        self, state: np.ndarray, proj: np.ndarray, active: np.ndarray, seg_lo: np.ndarray, seg_hi: np.ndarray, n: int
    ) -> np.ndarray:
        """The numba backend's observations (without ray noise) of races of ``n`` cars on this track, in one compiled call.

        Args:
            state: shape (R n, 6), :meth:`racing.physics.World.state` of every race's cars.
            proj: shape (R n, 4), :meth:`racing.track.Track.project` of their positions.
            active: shape (R n,) bool (parked cars see nothing and are not seen).
            seg_lo, seg_hi: shape (R,) int64, each race's rows of this track's wall segments
                (``0`` and their count, for races that share one copy).
            n: cars per race.

        Returns:
            Shape (R n, 44) float32: :func:`racing.sensors.lidar_races`' rays and :meth:`vector`.
        """
        cfg, car = self.config, self.car
        s_mid, total = self._heading_nodes
        return _observe_races(
            state, proj, active, self._segments, seg_lo, seg_hi, car.length, car.width, cfg.obstacle_range,
            cfg.car_range, n, *self._vector_args, self.version == "v1", s_mid, total, self._road_bound,
        )  # fmt: skip


__all__ = [
    "CURVATURE_WINDOW",
    "LOOKAHEAD",
    "N_RAYS",
    "OBS_SIZE",
    "ROAD_AHEAD",
    "SPEED_SCALE",
    "V1_VECTOR_BOUND",
    "VECTOR_BOUND",
    "YAW_SCALE",
    "Observer",
    "observation_space",
    "road_ahead",
]
