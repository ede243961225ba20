"""Races on a new generated track at every reset: ``racing/Procedural-v1`` and ``racing/Procedural-v2``.

:class:`ProceduralRacingEnv` is :class:`racing.env.RacingEnv` with one change: each
``reset`` draws a track seed from ``track_seeds`` with the env's ``np_random`` and
races on :func:`racing.trackgen.generate_track` of it. :class:`ProceduralGymEnv` is
the Gymnasium view (:class:`racing.gym_env.RacingGymEnv`) over it, registered as
``racing/Procedural-v1`` (``shapes="basic"``) and ``racing/Procedural-v2``
(``shapes="full"``: hairpins, back-to-back hairpins, chicanes; see
:func:`racing.trackgen.generate_track`). The observation is v1 (track-agnostic) by default.

The track seeds are split once, in :mod:`racing.trackgen`: training draws from
:data:`racing.trackgen.TRAIN_TRACK_SEEDS`, evaluation from
:data:`racing.trackgen.HELDOUT_TRACK_SEEDS` (``track_seeds="heldout"``).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from gymnasium.utils import seeding

from benchmarks.errors import ConfigError
from racing.catalogue import PROCEDURAL_SHAPES
from racing.env import RacingEnv
from racing.gym_env import RacingGymEnv
from racing.trackgen import (
    HELDOUT_TRACK_SEEDS,
    LARGE_HELDOUT_TRACK_SEEDS,
    TRAIN_TRACK_SEEDS,
    TrackParams,
    check_shapes,
    generate_track,
)

SEED_SETS: dict[str, range] = {
    "train": TRAIN_TRACK_SEEDS,
    "heldout": HELDOUT_TRACK_SEEDS,
    "heldout-100": LARGE_HELDOUT_TRACK_SEEDS,
}


def _seed_range(track_seeds: str | range) -> range:
    if isinstance(track_seeds, range) and len(track_seeds) > 0:
        return track_seeds
    if isinstance(track_seeds, str) and track_seeds in SEED_SETS:
        return SEED_SETS[track_seeds]
    raise ConfigError(f"track_seeds must be one of {list(SEED_SETS)} or a non-empty range, got {track_seeds!r}")


class ProceduralRacingEnv(RacingEnv):
    """:class:`racing.env.RacingEnv` on a new generated track at every reset.

    Args:
        track_seeds: ``"train"`` (default), ``"heldout"`` or a ``range`` of track seeds
            that ``reset`` draws from.
        track_seed: race on this one track at every reset instead (the option that
            fixes a track; ``reset(options={"track_seed": n})`` does it for one reset).
            It must be one of ``track_seeds``: a training env refuses a held-out
            track, a held-out one a training track (:class:`ConfigError`).
        track_params: :class:`racing.trackgen.TrackParams` overrides.
        shapes: the generator's shape set, ``"basic"`` (default) or ``"full"``.
        **kwargs: :class:`racing.config.RaceConfig` keywords except ``track``;
            ``observation`` defaults to ``"v1"``.

    Attributes:
        track_sampler: ``None`` (default: ``reset`` draws the track seed from ``np_random``),
            or a callable returning the next track seed, which must be one of ``track_seeds``
            (a curriculum's level sampler, :class:`racing.dagger.LevelSampler`). A fixed
            ``track_seed`` or ``options["track_seed"]`` still wins. One env per race only:
            the shared space (:mod:`racing.shared_space`) draws its own.
    """

    track_sampler: Callable[[], int] | None = None

    def __init__(
        self,
        track_seeds: str | range = "train",
        track_seed: int | None = None,
        track_params: dict[str, Any] | None = None,
        shapes: str = "basic",
        **kwargs: Any,
    ) -> None:
        if "track" in kwargs:
            raise ConfigError("ProceduralRacingEnv draws its own tracks; pass track_seed=N to fix one, not track=")
        self.track_seeds = _seed_range(track_seeds)
        self.shapes = check_shapes(shapes)
        self.track_params = dict(track_params or {})
        TrackParams.from_kwargs(self.track_params)
        self.fixed_track_seed = None if track_seed is None else self._check_seed(track_seed)
        kwargs.setdefault("observation", "v1")
        self.track_seed = self.track_seeds[0] if track_seed is None else int(track_seed)
        super().__init__(track=generate_track(self.track_seed, self.shapes, **self.track_params), **kwargs)

    def _check_seed(self, seed: Any) -> int:
        """A fixed track seed must be one of ``track_seeds``: evaluation never races a training track, nor training a held-out one."""
        if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed not in self.track_seeds:
            names = [k for k, r in SEED_SETS.items() if r == self.track_seeds]
            where = f"track_seeds={names[0]!r} ({self.track_seeds})" if names else f"track_seeds={self.track_seeds}"
            raise ConfigError(
                f"track seed {seed!r} is not in this env's {where}; training seeds are {TRAIN_TRACK_SEEDS}, "
                f"held-out seeds {HELDOUT_TRACK_SEEDS} (pass track_seeds='heldout' to evaluate on one)"
            )
        return int(seed)

    def _use_track(self, seed: int) -> None:
        """Race on generated track ``seed`` from the next reset on."""
        if seed == self.track_seed and self.track.name == f"gen-{seed}":
            return
        self.track_seed = seed
        self.set_track(generate_track(seed, self.shapes, **self.track_params))

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[dict, dict]:
        """Draw a track (``options["track_seed"]`` or ``track_seed`` fixes it, else ``track_sampler``), then race on it.

        The track seed comes from ``self.np_random`` (seeded by ``seed``), before the
        grid order: the same seed gives the same track and the same start.
        """
        if seed is not None:
            self.np_random, self.np_random_seed = seeding.np_random(seed)
        options = dict(options or {})
        chosen = options.pop("track_seed", None)
        chosen = self.fixed_track_seed if chosen is None else self._check_seed(chosen)
        if chosen is None and self.track_sampler is not None:
            chosen = self._check_seed(self.track_sampler())
        if chosen is None:
            chosen = self.track_seeds[int(self.np_random.integers(len(self.track_seeds)))]
        self._use_track(int(chosen))
        obs, infos = super().reset(seed=None, options=options)
        for info in infos.values():
            info["track_seed"] = self.track_seed
        return obs, infos


class ProceduralGymEnv(RacingGymEnv):
    """``racing/Procedural-v1``: one car of a race on a new generated track at every reset.

    ## Description

    The Gymnasium view of :class:`racing.gym_env.RacingGymEnv` (car 0 is yours, the
    others are driven by ``opponents``) over :class:`ProceduralRacingEnv`: every
    ``reset`` races on :func:`racing.trackgen.generate_track` of a track seed drawn
    from ``track_seeds`` with the env's ``np_random``. Every generated track has the
    shipped tracks' parts (width, pit lane, grid, checkpoints, inner walls, buildings).

    ## Action Space

    ``Box(-1, 1, (2,), float32)``: car 0's ``[steer, throttle]`` (see :class:`racing.env.RacingEnv`).

    ## Observation Space

    ``Box(44,) float32``, observation v1 (table in :mod:`racing.observation`): the
    rays, the car's motion, its place relative to the centreline and the road's
    curvature 10, 25, 45 and 70 m ahead; nothing locates it on a particular track.

    ## Rewards

    As :class:`racing.env.RacingEnv`: car 0's reward; ``info["rewards"]`` holds its terms by name.
    The lap reward's reference lap time is the track's length / 19 m/s.

    ## Starting State

    A track seed (unless fixed), then a random permutation of the grid slots, from
    ``np_random``: the same ``reset`` seed gives the same track and start. The reset
    info carries ``track_seed``.

    ## Episode End

    - Termination, outcome ``"finished"``: car 0 completes its laps.
    - Truncation, outcome ``"timeout"``: ``max_steps`` control steps.

    ## Arguments

    | key | default | meaning |
    |---|---|---|
    | track_seeds | "train" | ``"train"`` (:data:`racing.trackgen.TRAIN_TRACK_SEEDS`), ``"heldout"`` (:data:`racing.trackgen.HELDOUT_TRACK_SEEDS`), ``"heldout-100"`` (:data:`racing.trackgen.LARGE_HELDOUT_TRACK_SEEDS`) or a ``range`` |
    | track_seed | None | race on this one track at every reset (``reset(options={"track_seed": n})`` fixes it for one reset); it must be one of ``track_seeds`` |
    | track_params | {} | overrides of :class:`racing.trackgen.TrackParams` |
    | shapes | "basic" (v1), "full" (v2) | the generator's shape set (:data:`racing.trackgen.SHAPES`) |
    | opponents | "heuristic" | as :class:`racing.gym_env.RacingGymEnv` |

    and every keyword of :class:`racing.config.RaceConfig` except ``track``
    (``observation`` defaults to ``"v1"``).

    ## Version History

    - v1: initial release (observation v1; there is no v0 of this env).
    - v2: the generator's full shape set (``shapes="full"``): hairpins up to 180 degrees at
      16-20 m, back-to-back hairpins, chicanes and long straights into a hairpin.

    Example:
        >>> import gymnasium as gym, racing
        >>> env = gym.make("racing/Procedural-v1", track_seeds="heldout")
        >>> obs, info = env.reset(seed=0)
        >>> info["track_seed"] in range(0, 1000)
        True
    """

    def __init__(
        self,
        opponents: Any = "heuristic",
        render_mode: str | None = None,
        track_seeds: str | range = "train",
        track_seed: int | None = None,
        track_params: dict[str, Any] | None = None,
        shapes: str = "basic",
        **kwargs: Any,
    ) -> None:
        if "track" in kwargs:
            raise ConfigError("racing/Procedural-v1 draws its own tracks; pass track_seed=N to fix one, not track=")
        kwargs.setdefault("observation", "v1")
        self._track_kwargs = {
            "track_seeds": track_seeds,
            "track_seed": track_seed,
            "track_params": track_params,
            "shapes": check_shapes(shapes),
        }
        super().__init__(opponents=opponents, render_mode=render_mode, **kwargs)

    def _make_race(self, **kwargs: Any) -> ProceduralRacingEnv:
        return ProceduralRacingEnv(**self._track_kwargs, **kwargs)

    def _env_id(self) -> str:
        return next(k for k, v in PROCEDURAL_SHAPES.items() if v == self._track_kwargs["shapes"])
