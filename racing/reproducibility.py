"""How far a racing episode reproduces: replay a committed runner row, nudge a start by ulps.

A row of the protocol suite's ``docs/results/racing/protocol/episodes.csv`` is episode
``k`` of a cell of training seed ``s``: the runner raced it with run seed ``10000 + s``
(``benchmarks.runner.cells.EVAL_SEED_OFFSET``), and its ``episode_seed`` is that race's
reset seed. :func:`replay` races it again through the same evaluation loop and compares
every column exactly. :func:`nudge` measures how sensitive a race is to floating-point
noise: it moves one car's start by a few units in the last place (ulps) of its x
coordinate, or the agent's actions, the size of the rounding differences between two
CPUs' maths kernels, and reruns the race (through :func:`racing.protocol.run_race`, whose
race of an ``episode_seed`` is the runner's for a row-independent agent).

    python -m racing.reproducibility replay heuristic --seed 0 --episodes 0
    python -m racing.reproducibility replay sac --model docs/results/racing/models/sac_s0 --seed 0 --episodes 0
    python -m racing.reproducibility nudge sac --model docs/results/racing/models/sac_s0 --seed 0 --episodes 0 1 2 --what action

The findings are on docs/results/racing-reproducibility.md.
"""

from __future__ import annotations

import csv
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.errors import ConfigError

EPISODES = Path(__file__).resolve().parents[1] / "docs" / "results" / "racing" / "protocol" / "episodes.csv"
"""The committed episode rows of the racing protocol suite (``racing/suites/protocol.yaml``)."""
RUN_SEED_OFFSET = 10_000
"""A cell of training seed ``s`` is evaluated with run seed ``s + RUN_SEED_OFFSET`` (the runner's ``EVAL_SEED_OFFSET``)."""
PROTOCOL_ENV_KWARGS = {"opponents": "self", "laps": 5, "start_jitter": 0.5}
"""The protocol cells' ``env_kwargs`` (``racing/suites/protocol.yaml``; a test checks they agree)."""

COMMITTED_TORCH_CPU_CAPABILITY = "AVX512"
"""torch's CPU kernel level on the machine that raced :data:`EPISODES` (an AMD EPYC whose torch picks AVX-512
kernels). A learned policy's rows replay bit for bit only at this level (docs/results/racing-reproducibility.md)."""


def on_committed_machine() -> bool:
    """Whether torch here picks the kernels of the machine that raced the committed rows."""
    import torch

    return torch.backends.cpu.get_cpu_capability() == COMMITTED_TORCH_CPU_CAPABILITY


def committed_row(
    agent: str, seed: int, episode: int, env: str = "racing/Oval-v0", path: str | Path = EPISODES
) -> dict[str, float]:
    """The committed row of (``env``, ``agent``, ``seed``, ``episode``), its numeric columns as floats.

    Raises:
        ConfigError: no such row in ``path``.
    """
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            if (row["env"], row["agent"], int(row["seed"]), int(row["episode"])) == (env, agent, seed, episode):
                return {k: _float(v) for k, v in row.items() if k not in ("env", "agent", "seed", "outcome")}
    raise ConfigError(
        f"no row env={env!r} agent={agent!r} seed={seed} episode={episode} in {path}; see its rows for what exists"
    )


def _float(value: str) -> float:
    return float(value) if value != "" else math.nan


def make_agent(agent: str, track: str = "oval", model: str | Path | None = None, seed: int = 0) -> Any:
    """The agent as ``drivebench eval --agent AGENT --model DIR`` builds it, inference on one torch thread."""
    import torch

    import racing
    from benchmarks import agents

    torch.set_num_threads(1)
    return agents.make(agent, racing.env_id(track), model_dir=model, seed=seed)


def replay(agent: Any, row: dict[str, float], seed: int, env: str = "racing/Oval-v0") -> dict[str, float]:
    """Race a committed ``row`` (episode ``row["episode"]`` of training seed ``seed``) again as the runner did; the new row."""
    from benchmarks.evaluation import evaluate

    episode = int(row["episode"])
    records = evaluate(env, agent, episode + 1, RUN_SEED_OFFSET + seed, env_kwargs=PROTOCOL_ENV_KWARGS)
    new = {k: float(v) for k, v in records[episode].items() if k != "outcome"}
    if new["episode_seed"] != row["episode_seed"]:
        raise ConfigError(
            f"episode {episode} of seed {seed} resets with {new['episode_seed']:.0f}, the row with {row['episode_seed']:.0f}"
        )
    return new


def race(agent: Any, row: dict[str, float], track: str = "oval", after_reset: Any = None) -> dict[str, float]:
    """The protocol race of a row's ``episode_seed`` (:func:`racing.protocol.run_race`), nudged by ``after_reset``."""
    from racing.protocol import run_race

    return run_race(agent, track, int(row["episode_seed"]), after_reset=after_reset)


def differences(new: dict[str, float], old: dict[str, float]) -> dict[str, tuple[float, float]]:
    """Columns whose values are not identical (NaN equals NaN): ``{column: (new, old)}``."""

    def same(a: float, b: float) -> bool:
        return a == b or (math.isnan(a) and math.isnan(b))

    return {k: (float(new[k]), v) for k, v in old.items() if not same(float(new[k]), v)}


class NudgedActions:
    """``agent``, with actions moved by ``ulps`` float32 units in the last place.

    The size of the difference two CPUs' float32 kernels (OpenBLAS, oneDNN, numpy's
    SIMD maths, each with per-instruction-set paths) can give a policy's output.

    Args:
        agent: the agent.
        ulps: how far to move each nudged value (its sign: which way).
        every_step: nudge every car's steering on every step, each by ``+-ulps`` at
            random (seeded); otherwise only car 0's first steering action.
        seed: seed of the random signs.
    """

    def __init__(self, agent: Any, ulps: int, every_step: bool = False, seed: int = 0) -> None:
        self.agent, self.ulps, self.every_step, self.calls = agent, ulps, every_step, 0
        self._rng = np.random.default_rng(seed)

    def predict(self, observation: Any, deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """The agent's actions, nudged."""
        actions, state = self.agent.predict(observation, deterministic=deterministic)
        actions = np.array(actions, dtype=np.float32).reshape(-1, 2)
        if self.every_step:
            signs = self._rng.choice([-1, 1], size=len(actions))
            for i, sign in enumerate(signs):
                actions[i, 0] = _nudge32(actions[i, 0], int(sign) * self.ulps)
        elif self.calls == 0:
            actions[0, 0] = _nudge32(actions[0, 0], self.ulps)
        self.calls += 1
        return actions, state


def _nudge32(value: np.float32, ulps: int) -> np.float32:
    towards = np.float32(math.copysign(math.inf, ulps))
    for _ in range(abs(ulps)):
        value = np.nextafter(value, towards)
    return value


def nudger(ulps: int, car: int = 0) -> Any:
    """An ``after_reset`` hook moving car ``car``'s start x by ``ulps`` units in the last place."""

    def nudge_start(env: Any) -> None:
        body = env.world.bodies[car]
        x, y = body.position
        for _ in range(abs(ulps)):
            x = float(np.nextafter(x, math.copysign(math.inf, ulps)))
        body.position = (x, y)
        env.world.space.reindex_shapes_for_body(body)

    return nudge_start


def main(argv: list[str] | None = None) -> None:
    """``python -m racing.reproducibility replay|nudge AGENT [--model DIR] [--seed S] [--episodes K ...]``."""
    import argparse

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("mode", choices=["replay", "nudge"])
    p.add_argument("agent")
    p.add_argument(
        "--model", default=None, help="model directory (a published model: docs/results/racing/models/AGENT_sSEED)"
    )
    p.add_argument("--track", default="oval")
    p.add_argument("--seed", type=int, default=0, help="the row's seed column (the model's training seed)")
    p.add_argument("--episodes", type=int, nargs="+", default=[0], help="the rows' episode column")
    p.add_argument("--ulps", type=int, nargs="+", default=[1, -1], help="nudge sizes (nudge mode)")
    p.add_argument(
        "--what",
        choices=["action", "actions", "x"],
        default="action",
        help="nudge car 0's first steering action, every car's steering every step (float32 ulps),"
        " or car 0's start x (float64 ulps)",
    )
    a = p.parse_args(argv)
    import racing

    env = racing.env_id(a.track)
    policy = make_agent(a.agent, a.track, a.model, a.seed)
    for episode in a.episodes:
        old = committed_row(a.agent, a.seed, episode, env)
        if a.mode == "replay":
            t0 = time.perf_counter()
            new = replay(policy, old, a.seed, env)
            diff = differences(new, old)
            print(
                f"episode {episode}: steps {new['steps']:.0f} vs {old['steps']:.0f}, race_time_s {new['race_time_s']!r} vs "
                f"{old['race_time_s']!r}, {'identical' if not diff else f'{len(diff)} columns differ'} "
                f"({time.perf_counter() - t0:.1f} s)",
                flush=True,
            )
            continue
        base = race(policy, old, a.track)
        for ulps in a.ulps:
            if a.what in ("action", "actions"):
                moved = race(NudgedActions(policy, ulps, every_step=a.what == "actions"), old, a.track)
            else:
                moved = race(policy, old, a.track, after_reset=nudger(ulps))
            print(
                f"episode {episode}, {a.what} nudged {ulps:+d} ulp: steps {moved['steps'] - base['steps']:+d}, race_time_s"
                f" {moved['race_time_s'] - base['race_time_s']:+.3e} s, return {moved['return'] - base['return']:+.3e},"
                f" car_collisions {moved['car_collisions']} vs {base['car_collisions']}",
                flush=True,
            )


if __name__ == "__main__":
    main()
