"""Same seed, same race, across refactors: replay recorded rollouts bit for bit.

``tests/racing/data/reference.npz`` holds rollouts recorded with the code of
2026-12-16 (before racing/env.py was split): the PettingZoo race on both tracks with
random actions and with the heuristic, the Gymnasium view in self-play and the SB3
VecEnv. Every step is reduced to a 64-bit digest of everything the env returned
(observations, rewards, terminations, truncations and the whole ``info`` dicts,
floats written exactly), and every 25th step is also stored in full, so a failure
names the first step that differs. Re-record only on purpose (a behaviour change
that the changelog states): ``python -m tests.racing.test_reference --record``.
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

DATA = Path(__file__).parent / "data" / "reference.npz"
EVERY = 25  # steps between full snapshots


def _plain(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return {"dtype": str(value.dtype), "shape": list(value.shape), "values": value.tolist()}
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"cannot serialise {type(value)}")


def _digest(*parts: Any) -> np.uint64:
    h = hashlib.blake2b(digest_size=8)
    for part in parts:
        if isinstance(part, np.ndarray):
            h.update(str(part.dtype).encode() + str(part.shape).encode() + np.ascontiguousarray(part).tobytes())
        else:
            h.update(json.dumps(part, sort_keys=True, default=_plain).encode())
    return np.frombuffer(h.digest(), dtype=np.uint64)[0]


class _Trace:
    def __init__(self) -> None:
        self.digests: list[np.uint64] = []
        self.obs: list[np.ndarray] = []
        self.rewards: list[np.ndarray] = []

    def add(self, obs: np.ndarray, rewards: np.ndarray, *rest: Any) -> None:
        obs = np.asarray(obs, dtype=np.float32)
        rewards = np.asarray(rewards, dtype=np.float64)
        if len(self.digests) % EVERY == 0:
            self.obs.append(obs.copy())
            self.rewards.append(rewards.copy())
        self.digests.append(_digest(obs, rewards, *rest))

    def arrays(self, name: str) -> dict[str, np.ndarray]:
        return {
            f"{name}/digests": np.array(self.digests, dtype=np.uint64),
            f"{name}/obs": np.stack(self.obs),
            f"{name}/rewards": np.stack(self.rewards),
        }


def _parallel(track: str, seed: int, driver: str, **kwargs: Any) -> _Trace:
    """A 5-car race driven by seeded random actions or the heuristic; absent cars read NaN."""
    import racing
    from racing.heuristic import HeuristicDriver

    env = racing.parallel_env(track=track, **kwargs)
    obs, infos = env.reset(seed=seed)
    agents = list(env.possible_agents)
    rng = np.random.default_rng(seed + 100)
    heuristic = HeuristicDriver()
    trace = _Trace()
    trace.add(np.stack([obs[a] for a in agents]), np.zeros(len(agents)), infos)
    while env.agents:
        live = list(env.agents)
        if driver == "random":
            actions = {a: rng.uniform(-1, 1, 2) for a in live}
        else:
            batch, _ = heuristic.predict(np.stack([obs[a] for a in live]))
            actions = dict(zip(live, batch, strict=True))
        obs, rew, terms, truncs, infos = env.step(actions)
        full_obs = np.stack([obs.get(a, np.full(44, np.nan, dtype=np.float32)) for a in agents])
        trace.add(
            full_obs,
            np.array([rew.get(a, np.nan) for a in agents]),
            terms,
            truncs,
            infos,
            env.race_distance,
            env.world.state(),
        )
    return trace


RACE_FIGURES = ("cars_finished", "all_finished", "race_overtakes", "border_per_lap", "car_per_lap", "gap_m")
"""The episode metrics added after the recording (racing.metrics.race_metrics, 2026-12-21): they are checked to
be there and then left out of the digest, so the recorded rollout still pins everything else."""


def _recorded_info(info: dict[str, Any]) -> dict[str, Any]:
    """``info`` as the recording's code returned it: the episode metrics without :data:`RACE_FIGURES`."""
    if "episode_metrics" not in info:
        return info
    metrics = info["episode_metrics"]
    assert set(RACE_FIGURES) <= set(metrics), sorted(metrics)
    return {**info, "episode_metrics": {k: v for k, v in metrics.items() if k not in RACE_FIGURES}}


def _gym_self_play() -> _Trace:
    import gymnasium as gym

    import racing  # noqa: F401  (registers the env IDs)
    from racing.heuristic import HeuristicDriver

    env = gym.make("racing/Oval-v0", opponents="self", laps=1, start_jitter=0.5)
    env.unwrapped.bind_agent(HeuristicDriver())
    driver = HeuristicDriver()
    obs, info = env.reset(seed=9)
    trace = _Trace()
    trace.add(obs, np.zeros(1), info)
    done = False
    while not done:
        obs, reward, terminated, truncated, info = env.step(driver.predict(obs)[0])
        trace.add(obs, np.array([reward]), terminated, truncated, _recorded_info(info))
        done = terminated or truncated
    return trace


def _vec(on_finish: str, steps: int, **kwargs: Any) -> _Trace:
    import racing
    from racing.heuristic import HeuristicDriver

    venv = racing.vec_env(num_races=2, on_finish=on_finish, **kwargs)
    venv.seed(5)
    obs = venv.reset()
    driver = HeuristicDriver()
    rng = np.random.default_rng(6)
    trace = _Trace()
    trace.add(obs, np.zeros(venv.num_envs), venv.reset_infos)
    for _ in range(steps):
        actions = driver.predict(obs)[0] + rng.normal(0.0, 0.3, (venv.num_envs, 2))
        obs, rewards, dones, infos = venv.step(actions)
        trace.add(obs, rewards, dones, infos)
    venv.close()
    return trace


def _rollouts() -> dict[str, Any]:
    return {
        "oval_random": lambda: _parallel(
            "oval", 3, "random", max_steps=300, start_jitter=0.5, ray_noise_std=0.02, rewards={"progress_per_m": 0.05}
        ),
        "circuit_random": lambda: _parallel("circuit", 4, "random", max_steps=300, lidar_backend="pymunk"),
        "oval_heuristic": lambda: _parallel("oval", 0, "heuristic", laps=1, max_steps=900, start_jitter=0.5),
        "circuit_heuristic": lambda: _parallel("circuit", 1, "heuristic", laps=1, max_steps=1400, start_jitter=0.5),
        "gym_self_play": _gym_self_play,
        "vec_reset_race": lambda: _vec("reset_race", 250, laps=1, max_steps=120),
        "vec_park": lambda: _vec("park", 620, laps=1, max_steps=700),
    }


@pytest.fixture(scope="module")
def reference() -> dict[str, np.ndarray]:
    with np.load(DATA) as data:
        return dict(data)


@pytest.mark.parametrize("name", list(_rollouts()))
def test_rollout_replays_the_recorded_one_bit_for_bit(name, reference):
    got = _rollouts()[name]().arrays(name)
    want = {k: v for k, v in reference.items() if k.startswith(f"{name}/")}
    assert set(got) == set(want)
    assert len(got[f"{name}/digests"]) == len(want[f"{name}/digests"]), "the rollout has another length"
    for key in (f"{name}/obs", f"{name}/rewards"):  # the snapshots say what differs first
        for k, (a, b) in enumerate(zip(got[key], want[key], strict=True)):
            assert np.array_equal(a, b, equal_nan=True), f"{key} differs at step {k * EVERY}"
    diff = np.nonzero(got[f"{name}/digests"] != want[f"{name}/digests"])[0]
    assert not len(diff), f"{name}: step {diff[0]} differs (observations, rewards, dones or infos)"


def _record() -> None:
    arrays: dict[str, np.ndarray] = {}
    for name, run in _rollouts().items():
        arrays.update(run().arrays(name))
        print(name, len(arrays[f"{name}/digests"]), "steps")
    DATA.parent.mkdir(exist_ok=True)
    np.savez_compressed(DATA, **arrays)
    print(f"wrote {DATA} ({DATA.stat().st_size / 1024:.0f} KB)")


if __name__ == "__main__":
    if "--record" not in sys.argv:
        raise SystemExit("usage: python -m tests.racing.test_reference --record")
    _record()
