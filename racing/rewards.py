"""Reward terms of a race (the racing paper's section III-D), each one configurable.

The env reports every term by name in ``info["rewards"]``; they sum to the reward.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

from benchmarks.errors import ConfigError

REWARD_TERMS: tuple[str, ...] = ("lap", "checkpoint", "collision", "contact", "infield", "reset", "progress")
"""Names of the terms in ``info["rewards"]``."""


@dataclass(frozen=True)
class RewardConfig:
    """Weights of the reward terms. Pass overrides as ``parallel_env(rewards={...})``.

    Attributes:
        lap: crossing the start line pays ``lap x (checkpoints passed / (n - 1)) x
            min(2, lap_time_ref / lap_time)``; the lap counts only with all n - 1
            checkpoints passed in order.
        checkpoint: entering the next checkpoint forward pays
            ``checkpoint x clip(v_along / speed_ref, 0, 2)``, with ``v_along`` the
            velocity along the checkpoint's forward axis [m/s].
        wrong_way: entering any checkpoint with the car at >= 90 degrees to its
            forward axis, or while reversing (negative).
        car_collision: per contact begin with another car (the paper reduced it so
            that agents dare to overtake).
        border_collision: per contact begin with the outer border.
        inner_border_collision: per contact begin with the inner border.
        building_collision: per contact begin with a building.
        contact_per_s: per second in contact with a wall or building.
        car_contact_per_s: per second in contact with another car.
        infield: on entering the infield; paid back on leaving it.
        infield_per_s: per second spent in the infield.
        reset: on a spin-out or stuck reset to the pit.
        progress_per_m: optional dense shaping per metre of centreline progress
            (0 = off, as in the paper).
    """

    lap: float = 10.0
    checkpoint: float = 1.0
    wrong_way: float = -1.0
    car_collision: float = -0.2
    border_collision: float = -1.0
    inner_border_collision: float = -1.0
    building_collision: float = -1.0
    contact_per_s: float = -0.5
    car_contact_per_s: float = -0.1
    infield: float = -1.0
    infield_per_s: float = -0.5
    reset: float = -5.0
    progress_per_m: float = 0.0

    @classmethod
    def from_dict(cls, values: dict[str, Any] | None) -> RewardConfig:
        """Build from overrides, rejecting unknown keys and non-numbers.

        Raises:
            ConfigError: a key is not a field, or a value is not a finite number.
        """
        values = dict(values or {})
        allowed = [f.name for f in fields(cls)]
        unknown = sorted(set(values) - set(allowed))
        if unknown:
            raise ConfigError(f"unknown reward key(s) {unknown}; allowed reward keys: {allowed}")
        for key, value in values.items():
            if not isinstance(value, int | float) or isinstance(value, bool) or value != value:
                raise ConfigError(f"reward {key!r} must be a number, got {value!r}")
        return cls(**{k: float(v) for k, v in values.items()})
