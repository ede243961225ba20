"""A scripted driver that reads only the observation: the racing suite's sanity reference.

It follows the centreline with a pure-pursuit steering law on the heading error and
lateral offset (observation values 41 and 42), picks a corner speed from the turn
ahead (value 43) and the free distance straight ahead (ray 0), and backs off when
the car sensor sees a car close ahead (rays 17-19). It drives every car of a race
at once: ``predict`` takes one observation of shape (44,) or a batch (N, 44).
It reads none of values 37-40, the only ones in which observation v0 and v1 differ,
so it drives both alike, and it drives generated tracks (:mod:`racing.trackgen`) too.

Value 42 is the lateral offset divided by the track's half width, so the driver
needs the track's width: :meth:`HeuristicDriver.for_track` reads it from the track
file (the registry builds it that way for each env ID).
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np

from racing.config import RaceConfig
from racing.observation import LOOKAHEAD, SPEED_SCALE
from racing.physics import CarParams
from racing.track import Track, load_track

_CAR = CarParams()
_MAX_STEER = _CAR.max_steer  # [rad]
_WHEELBASE = 2 * _CAR.axle_offset  # [m]


class HeuristicDriver:
    """Scripted driver: pure pursuit on the centreline, corner speeds from the turn ahead.

    Args:
        lateral_accel: corner-speed budget [m/s^2] (the tyres hold about 11.8).
        max_speed: speed cap on straights [m/s].
        brake_accel: deceleration assumed when braking for what ray 0 sees [m/s^2].
        half_width: the track's half width [m], the scale of observation value 42
            (default: the oval's; use :meth:`for_track` for another track).
    """

    def __init__(
        self,
        lateral_accel: float = 7.0,
        max_speed: float = 36.0,
        brake_accel: float = 8.0,
        half_width: float | None = None,
    ) -> None:
        self.lateral_accel = lateral_accel
        self.max_speed = max_speed
        self.brake_accel = brake_accel
        self.half_width = _default_half_width() if half_width is None else float(half_width)
        defaults = RaceConfig()
        self._obstacle_range = defaults.obstacle_range
        self._car_range = defaults.car_range

    @classmethod
    def for_track(cls, track: str | Track, **kwargs: Any) -> HeuristicDriver:
        """The driver for ``track`` (a name, a path to a track file, or a loaded track)."""
        return cls(half_width=_half_width(track if isinstance(track, Track) else load_track(track)), **kwargs)

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """``[steer, throttle]`` for one observation (44,) or a batch (N, 44)."""
        obs = np.asarray(observation, dtype=np.float64)
        single = obs.ndim == 1
        obs = np.atleast_2d(obs)
        vf = obs[:, 34] * SPEED_SCALE
        heading_error = obs[:, 41] * np.pi
        lateral = obs[:, 42] * self.half_width
        turn = obs[:, 43] * (np.pi / 2)  # heading change over the next LOOKAHEAD m
        # Steering: aim at a point `look` metres ahead on the centreline, plus the curvature feed-forward.
        look = np.maximum(8.0, 0.7 * np.abs(vf))
        aim = -heading_error - np.arctan2(lateral, look)
        curvature = turn / LOOKAHEAD
        steer = (1.6 * aim + np.arctan(_WHEELBASE * curvature)) / _MAX_STEER
        # Speed: what the tyres allow in the turn ahead, and what the free distance ahead allows.
        radius = LOOKAHEAD / np.maximum(np.abs(turn), 1e-3)
        v_target = np.minimum(np.sqrt(self.lateral_accel * radius), self.max_speed)
        free = np.maximum(obs[:, 0] * self._obstacle_range - 6.0, 0.0)
        v_target = np.minimum(v_target, np.sqrt(2.0 * self.brake_accel * free) + 4.0)
        # Another car close ahead: ease off and edge towards the freer side.
        ahead = obs[:, 17:20].min(axis=1) * self._car_range
        close = ahead < 10.0
        v_target = np.where(close, np.minimum(v_target, np.maximum(vf - 3.0, 6.0)), v_target)
        steer = steer + np.where(close, 0.25 * np.sign(obs[:, 18] - obs[:, 19] + 1e-6), 0.0)
        throttle = np.clip(0.6 * (v_target - vf), -1.0, 1.0)
        action = np.stack([np.clip(steer, -1.0, 1.0), throttle], axis=1).astype(np.float32)
        return (action[0] if single else action), state


@functools.cache
def _default_half_width() -> float:
    return _half_width(load_track(RaceConfig().track))


def _half_width(track: Track) -> float:
    """The track's half width [m] (its mean, where it varies along the track)."""
    return float(np.mean(track.half_width))
