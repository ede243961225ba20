"""The published near-accident models load, stay small, and replay their committed standard-leaderboard rows."""

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from benchmarks import agents
from benchmarks.evaluation import evaluate

ROOT = Path(__file__).resolve().parents[2]
MODELS = ROOT / "docs" / "results" / "nearaccident" / "models" / "Intersection-v0"
RUNS = ROOT / "docs" / "results" / "standard" / "runs.csv"
ENV = "nearaccident/Intersection-v0"
EVAL_SEED_OFFSET = 10_000  # the runner's evaluation seed of cell seed s is s + 10,000 (runs.csv eval_seed)
PUBLISHED = sorted(p.name for p in MODELS.iterdir() if p.is_dir() and p.name != "blobs") if MODELS.is_dir() else []


def _committed_row(agent, seed):
    with RUNS.open() as f:
        for row in csv.DictReader(f):
            if row["env"] == ENV and row["agent"] == agent and int(row["seed"]) == seed:
                return row
    raise AssertionError(f"no committed row for {agent} seed {seed}")


@pytest.mark.parametrize("name", PUBLISHED)
def test_published_model_is_small_and_loads(name):
    d = MODELS / name
    shared = json.loads((d / "provenance.json").read_text())["shared"].values()
    assert sum(f.stat().st_size for f in d.iterdir()) + sum((MODELS / b).stat().st_size for b in shared) < 1_000_000
    assert not (d / "expert_data.npz").exists()
    agent_name, seed = name.rsplit("_s", 1)
    agent = agents.make(agent_name, ENV, model_dir=d, seed=int(seed))
    action, _ = agent.predict(np.array([0.0, 0.5, 0.8, 0.3], dtype=np.float32))
    assert np.asarray(action).shape == (1,)


@pytest.mark.parametrize("name", [n for n in ("hrl_s0", "hrl-1_s0", "ppo_s0") if n in PUBLISHED])
def test_published_model_replays_its_committed_row(name):
    agent_name, seed = name.rsplit("_s", 1)
    row = _committed_row(agent_name, int(seed))
    agent = agents.make(agent_name, ENV, model_dir=MODELS / name, seed=int(seed))
    records = evaluate(ENV, agent, int(row["episodes"]), int(seed) + EVAL_SEED_OFFSET)
    assert int(row["eval_seed"]) == int(seed) + EVAL_SEED_OFFSET
    assert np.mean([r["outcome"] == "success" for r in records]) == float(row["success_rate"])
    assert np.mean([r["outcome"] == "collision" for r in records]) == float(row["collision_rate"])
    assert np.mean([r["time_s"] for r in records]) == pytest.approx(float(row["mean_time_s"]), rel=1e-12)
    assert np.mean([r["return"] for r in records]) == pytest.approx(float(row["mean_return"]), rel=1e-12)


def test_hrl_seed_0_is_published():
    assert {"hrl_s0", "hrl-1_s0"} <= set(PUBLISHED)


def test_each_network_is_stored_once():
    """The CoIL net of a seed serves coil-*, hrl and hrl-1: one copy in blobs/, none in the model directories."""
    blobs = sorted((MODELS / "blobs").iterdir())
    assert len({b.read_bytes() for b in blobs}) == len(blobs)
    assert not list(MODELS.glob("*/coil.safetensors")) and not list(MODELS.glob("*/bc.safetensors"))
    users = [
        json.loads((MODELS / n / "provenance.json").read_text())["shared"].get("coil.safetensors") for n in PUBLISHED
    ]
    per_seed = {n.rsplit("_s", 1)[1]: set() for n in PUBLISHED}
    for name, blob in zip(PUBLISHED, users, strict=True):
        if blob is not None:
            per_seed[name.rsplit("_s", 1)[1]].add(blob)
    assert all(len(b) == 1 for b in per_seed.values())  # one CoIL net per seed


FAMILY_MODELS = sorted(
    p
    for p in (ROOT / "docs" / "results" / "nearaccident" / "models").iterdir()
    if p.is_dir() and p.name != "Intersection-v0"
)


@pytest.mark.parametrize("env_dir", FAMILY_MODELS, ids=lambda p: p.name)
def test_every_published_family_model_loads_from_its_store_and_acts(env_dir):
    """Each scenario's published models: under 1 MB with their share of blobs/, weights-only, and they drive."""
    import gymnasium as gym

    env_id = f"nearaccident/{env_dir.name}"
    env = gym.make(env_id)
    obs, _ = env.reset(seed=0)
    names = sorted(p.name for p in env_dir.iterdir() if p.is_dir() and p.name != "blobs" and not p.name.startswith("."))
    assert {n.rsplit("_s", 1)[0] for n in names} >= {"hrl", "bc", "coil-timid", "coil-aggressive"}
    for name in names:
        d = env_dir / name
        shared = json.loads((d / "provenance.json").read_text())["shared"].values()
        assert (
            sum(f.stat().st_size for f in d.iterdir()) + sum((env_dir / b).stat().st_size for b in shared) < 1_000_000
        )
        agent_name, seed = name.rsplit("_s", 1)
        agent = agents.make(agent_name, env_id, model_dir=d, seed=int(seed))
        action, _ = agent.predict(obs)
        assert env.action_space.contains(np.asarray(action, dtype=np.float32).reshape(env.action_space.shape))
    env.close()
