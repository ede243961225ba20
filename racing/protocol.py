"""The racing paper's evaluation protocol (section IV): 5 cars, one model, 20 races of 5 laps.

Every car of a race is driven by the same agent, deterministically; race ``k`` of a
protocol run with seed ``s`` resets with ``SeedSequence((s, k))``, so a row replays
alone. Each race runs until every car has finished or ``max_steps`` is reached.

What it is for: checkpoint selection (:func:`racing.training.select_checkpoint`'s races), the
reproducibility tools and quick looks (``python -m racing.protocol AGENT --model DIR``).
The published protocol figures are the runner's cells (``racing/suites/protocol.yaml``),
whose every episode row carries the same per-race figures (:mod:`racing.metrics`).

Per race (means over the 5 cars unless said otherwise):

| column | meaning |
|---|---|
| ``border_collisions`` | outer + inner border contact begins per car |
| ``car_collisions`` | car-car contact begins per car (a crash of two cars counts for both) |
| ``building_collisions`` | building contact begins per car |
| ``race_time_s`` | time to complete the laps, mean over finishers [s] (NaN if none) |
| ``lap_time_s`` | mean lap time over all completed laps [s] |
| ``laps`` | laps completed per car |
| ``cars_finished`` / ``dnf`` | cars that finished / did not finish (of 5) |
| ``return`` | undiscounted return per car (the env's reward) |
| ``overtakes`` | overtakes in the race, summed over cars (the env's hysteresis count) |
| ``gap_m`` | mean along-track gap to the nearest other car [m], over steps and racing cars (circular, so a lapped car right behind counts as close) |
| ``resets`` | spin-out or stuck resets to the pit per car |

:func:`summarize` gives the per-model table with 95 % t-intervals over races.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from functools import lru_cache
from typing import Any

import numpy as np

from benchmarks.errors import ConfigError
from racing.catalogue import TRACKS, env_id
from racing.metrics import gaps
from racing.physics import Contact

RACES = 20
LAPS = 5
EVAL_SEED_OFFSET = 10_000
"""A model trained with seed ``s`` is raced with protocol seed ``EVAL_SEED_OFFSET + s`` (so its
races are not those of a training seed), as the runner evaluates its cell with run seed
``s + 10_000``. The published rows are the runner's (``racing/suites/protocol.yaml``):
its episode ``k`` resets with ``benchmarks.evaluation.episode_seed(10_000 + s, k)``, the
full 32-bit state of the same ``SeedSequence`` this module takes modulo 2**31, so about
half of :func:`evaluate`'s races are the runner's (docs/results/racing.md, "The protocol").
``race_seed`` in a row is the reset seed of its race, whatever the protocol seed."""
START_JITTER = 0.5
"""[m] grid-position jitter (``RaceConfig.start_jitter``): without it, 5 copies of one
deterministic driver run the same race whatever the seed, up to the slot permutation."""


def _seed(seed: int, race: int) -> int:
    """The reset seed of race ``race`` of a protocol run with ``seed`` (a row's ``race_seed``)."""
    return int(np.random.SeedSequence((seed, race)).generate_state(1)[0] % (2**31))


def _along_track_gap(dist: np.ndarray, racing: np.ndarray, length: float) -> list[float]:
    """For every racing car, the circular along-track distance to the nearest other racing car."""
    return gaps(np.asarray(dist, dtype=np.float64), np.asarray(racing, dtype=np.bool_), float(length)).tolist()


@lru_cache(maxsize=8)
def _loaded_by_name(track: str) -> Any:
    from racing.track import load_track

    return load_track(track)


def _loaded(track: Any) -> Any:
    """A shipped track's name or a JSON path, loaded once per process (a :class:`Track` is immutable); else as given."""
    return _loaded_by_name(track) if isinstance(track, str) else track


def run_race(
    agent: Any,
    track: Any,
    seed: int,
    *,
    laps: int = LAPS,
    max_steps: int = 10_000,
    num_agents: int = 5,
    start_jitter: float = START_JITTER,
    after_reset: Callable[[Any], None] | None = None,
    **env_kwargs: Any,
) -> dict[str, float]:
    """One race with every car driven by ``agent``; returns its row (see the module table).

    ``after_reset(env)``, if given, runs once after the reset and before the first
    step (:mod:`racing.reproducibility` nudges a car's start with it).
    """
    import racing

    env = racing.parallel_env(
        track=_loaded(track),
        laps=laps,
        max_steps=max_steps,
        num_agents=num_agents,
        start_jitter=start_jitter,
        **env_kwargs,
    )
    obs, infos = env.reset(seed=seed)
    if after_reset is not None:
        after_reset(env)
    n = num_agents
    returns = np.zeros(n)
    gap_values: list[float] = []
    steps = 0
    index = {a: i for i, a in enumerate(env.possible_agents)}
    race, active, length = env.race_state, env.world.active, env.track.length
    while env.agents:
        live = env.agents  # the env replaces the list when cars park, never changes it
        batch = np.stack([obs[a] for a in live])  # float32 rows of one observation array
        actions, _ = agent.predict(batch, deterministic=True)
        actions = np.asarray(actions, dtype=np.float32).reshape(len(live), 2)
        obs, rewards, _, _, infos = env.step(dict(zip(live, actions, strict=True)))
        steps += 1
        for a, r in rewards.items():
            returns[index[a]] += r
        # env.racing, without its temporaries: on track, past the line, not finished
        gap_values += gaps(race.dist, active & ~race.finished & race.started, length).tolist()
    begins = env.world.contact_begins
    car, outer, inner, building = (begins[:, c] for c in Contact)
    all_laps = [t for times in env.lap_times for t in times]
    finished = env.finished.copy()
    row = {
        "race_seed": seed,
        "steps": steps,
        "border_collisions": float(np.mean(outer + inner)),
        "outer_border_collisions": float(np.mean(outer)),
        "inner_border_collisions": float(np.mean(inner)),
        "car_collisions": float(np.mean(car)),
        "building_collisions": float(np.mean(building)),
        "race_time_s": float(np.mean(env.race_time[finished])) if finished.any() else float("nan"),
        "lap_time_s": float(np.mean(all_laps)) if all_laps else float("nan"),
        "laps": float(np.mean(env.laps)),
        "cars_finished": float(finished.sum()),
        "dnf": float(n - finished.sum()),
        "return": float(returns.mean()),
        "overtakes": float(np.sum(env.overtakes)),
        "gap_m": float(np.mean(gap_values)) if gap_values else float("nan"),
        "resets": float(np.mean(env.resets)),
    }
    env.close()
    return row


def evaluate(
    agent: Any, track: str = "oval", *, races: int = RACES, laps: int = LAPS, seed: int = 0, **env_kwargs: Any
) -> list[dict[str, float]]:
    """The protocol: ``races`` races of ``laps`` laps, 5 copies of ``agent``; one row per race."""
    return [{"race": k, **run_race(agent, track, _seed(seed, k), laps=laps, **env_kwargs)} for k in range(races)]


def evaluate_tracks(
    agent: Any,
    tracks: Sequence[Any],
    *,
    laps: int = LAPS,
    seed: int = 0,
    agent_for_track: Callable[[Any], Any] | None = None,
    **env_kwargs: Any,
) -> list[dict[str, float]]:
    """The protocol on several tracks: race ``k`` on ``tracks[k]``, reset seed as :func:`evaluate`'s race ``k``.

    With every entry the same track this is :func:`evaluate` (``races=len(tracks)``), row for row.

    Args:
        agent: drives every race; ``None`` when ``agent_for_track`` is given.
        agent_for_track: builds each race's agent from its track instead, for agents that
            read the track (``HeuristicDriver.for_track`` reads its width).

    Raises:
        ConfigError: both or neither of ``agent`` and ``agent_for_track`` are given.
    """
    if (agent is None) == (agent_for_track is None):
        raise ConfigError(
            "evaluate_tracks needs exactly one of agent and agent_for_track, got "
            f"agent={type(agent).__name__} and agent_for_track={agent_for_track!r}"
        )

    def driver(track: Any) -> Any:
        return agent if agent_for_track is None else agent_for_track(track)

    return [
        {"race": k, **run_race(driver(track), track, _seed(seed, k), laps=laps, **env_kwargs)}
        for k, track in enumerate(tracks)
    ]


def summarize(rows: Sequence[dict[str, float]]) -> dict[str, Any]:
    """Mean and 95 % t-interval half-width over races of every column, plus totals.

    ``races_not_finished`` counts races in which at least one car did not finish;
    ``border_collisions_per_lap`` is border contact begins per completed car-lap.
    """
    from benchmarks.stats import t_interval

    out: dict[str, Any] = {"races": len(rows)}
    for key in rows[0]:
        if key in ("race", "race_seed"):
            continue
        out[key], out[f"{key}_ci95"] = t_interval([r[key] for r in rows])
    out["races_not_finished"] = int(sum(r["dnf"] > 0 for r in rows))
    car_laps = sum(r["laps"] for r in rows)
    out["border_collisions_per_lap"] = (
        float(sum(r["border_collisions"] for r in rows) / car_laps) if car_laps else float("nan")
    )
    return out


def main(argv: list[str] | None = None) -> None:
    """``python -m racing.protocol AGENT [--model DIR] [--track oval] [--races 20] [--laps 5] [--seed 0]``."""
    import argparse
    import json

    from benchmarks import agents

    p = argparse.ArgumentParser(description="The racing paper's evaluation protocol.")
    p.add_argument("agent")
    p.add_argument("--model", default=None, help="model directory of a trained agent")
    p.add_argument("--track", default="oval", choices=TRACKS)
    p.add_argument("--races", type=int, default=RACES)
    p.add_argument("--laps", type=int, default=LAPS)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--max-steps", type=int, default=10_000, help="steps before every car still racing is cut (10,000 = 500 s)"
    )
    a = p.parse_args(argv)
    import torch

    torch.set_num_threads(1)  # more threads only contend on a shared 2-core machine (10x slower here)
    agent = agents.make(a.agent, env_id(a.track), model_dir=a.model, seed=a.seed)
    rows = evaluate(agent, a.track, races=a.races, laps=a.laps, seed=a.seed, max_steps=a.max_steps)
    print(json.dumps(summarize(rows), indent=2))


if __name__ == "__main__":
    main()
