"""The one evaluation loop every agent and every single-agent env share."""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from benchmarks import envs
from benchmarks.agents import Agent


def episode_seed(seed: int, episode: int) -> int:
    """The reset seed of episode ``episode`` in a run seeded ``seed``.

    Derived with ``numpy.random.SeedSequence((seed, episode))``, so episodes are
    independent streams and any one can be replayed alone.
    """
    return int(np.random.SeedSequence((seed, episode)).generate_state(1)[0])


def evaluate(
    env_id: str,
    agent: Agent,
    episodes: int,
    seed: int,
    *,
    env_kwargs: Mapping[str, Any] | None = None,
    deterministic: bool = True,
    on_step: Callable[[Any], None] | None = None,
    torch_threads: int | None = 1,
) -> list[dict[str, Any]]:
    """Run ``agent`` for ``episodes`` episodes of ``env_id`` and return one record each.

    If the env has a ``bind_agent(agent)`` method (e.g. a race whose opponents are
    copies of the agent under test), it is called once before the first episode.

    Episode ``i`` is reset with :func:`episode_seed(seed, i) <episode_seed>`, so the
    same call gives the same records.

    Args:
        env_id: a registered env ID, e.g. ``"nearaccident/Intersection-v0"``.
        agent: anything with an SB3-shaped ``predict``.
        episodes: number of episodes.
        seed: run seed.
        env_kwargs: passed to ``gymnasium.make``.
        deterministic: passed to ``predict``.
        on_step: called with the env after every step (used to record video).
        torch_threads: torch's intra-op thread count while evaluating, restored after;
            ``None`` leaves it alone. One thread is the default because a policy's
            small per-step forward passes only lose to thread hand-offs (measured on
            2026-12-17: one self-play race of the published ``sac`` took 149 s
            with torch's default threads on a loaded 2-core machine, 13 s with one).

    Returns:
        One dict per episode with ``episode``, ``episode_seed``, ``outcome``,
        ``steps``, ``return``, then the env's ``info["episode_metrics"]`` of the last
        step, then the agent's ``episode_metrics()`` if it has one.
    """
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes!r}")
    if torch_threads is not None and (not isinstance(torch_threads, int) or torch_threads < 1):
        raise ValueError(f"torch_threads must be a positive int or None, got {torch_threads!r}")
    torch = sys.modules.get("torch")  # only an agent that uses torch has imported it
    previous_threads = torch.get_num_threads() if torch is not None and torch_threads is not None else None
    if previous_threads is not None:
        torch.set_num_threads(torch_threads)
    env = envs.make(env_id, **dict(env_kwargs or {}))
    if hasattr(env.unwrapped, "bind_agent"):
        # Multi-car envs whose other cars are driven by the agent under test (self-play).
        env.unwrapped.bind_agent(agent)
    records: list[dict[str, Any]] = []
    try:
        for i in range(episodes):
            ep_seed = episode_seed(seed, i)
            obs, info = env.reset(seed=ep_seed)
            if hasattr(agent, "reset"):
                agent.reset()
            state = None
            episode_start = np.ones((1,), dtype=bool)
            total, steps = 0.0, 0
            terminated = truncated = False
            while not (terminated or truncated):
                action, state = agent.predict(
                    obs, state=state, episode_start=episode_start, deterministic=deterministic
                )
                episode_start = np.zeros((1,), dtype=bool)
                obs, reward, terminated, truncated, info = env.step(action)
                total += float(reward)
                steps += 1
                if on_step is not None:
                    on_step(env)
            record: dict[str, Any] = {
                "episode": i,
                "episode_seed": ep_seed,
                "outcome": info.get("outcome") or ("timeout" if truncated else "terminated"),
                "steps": steps,
                "return": total,
            }
            record.update(info.get("episode_metrics", {}))
            if hasattr(agent, "episode_metrics"):
                record.update(agent.episode_metrics())
            records.append(record)
    finally:
        env.close()
        if previous_threads is not None:
            torch.set_num_threads(previous_threads)
    return records


def summarize(records: list[dict[str, Any]], outcomes: tuple[str, ...] | None = None) -> dict[str, float]:
    """Outcome rates and the mean of every numeric column of ``records``.

    Args:
        records: episode records from :func:`evaluate`.
        outcomes: outcomes that always get a rate, even when it is 0
            (e.g. the env's ``OUTCOMES``); others seen in ``records`` are added.
    """
    n = len(records)
    summary: dict[str, float] = {"episodes": float(n)}
    seen = {str(r["outcome"]) for r in records}
    outcomes = tuple(outcomes or ()) + tuple(sorted(seen - set(outcomes or ())))
    for outcome in outcomes:
        summary[f"{outcome}_rate"] = sum(str(r["outcome"]) == outcome for r in records) / n
    keys = [k for k in records[0] if k not in ("episode", "episode_seed", "outcome")]
    for key in keys:
        values = [r.get(key) for r in records]
        numeric = [float(v) for v in values if isinstance(v, int | float) and not isinstance(v, bool)]
        numeric = [v for v in numeric if not math.isnan(v)]
        if numeric:
            summary[f"mean_{key}"] = float(np.mean(numeric))
    return summary
