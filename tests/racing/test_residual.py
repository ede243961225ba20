"""Residual SAC: the heuristic plus a bounded correction, in training and in evaluation."""

import json

import numpy as np
import pytest
from stable_baselines3.common.vec_env import VecMonitor

import racing
from benchmarks import agents
from benchmarks.errors import ConfigError, ModelFileError
from racing.learners import expert as _expert
from racing.learners import race_kwargs
from racing.residual import ResidualConfig, ResidualPolicy, load_config, residual_actions

V2 = "racing/Procedural-v2"


def _venv():
    venv = racing.vec_env(num_races=1, shared_space=False, laps=1, max_steps=300, **race_kwargs(V2))
    venv.seed(3)
    return venv


def test_a_zero_correction_drives_the_heuristics_race_step_for_step():
    expert = _expert(V2)
    plain, wrapped = _venv(), residual_actions(VecMonitor(_venv()), expert, 0.3)
    a, b = plain.reset(), wrapped.reset()
    for _ in range(60):
        assert np.array_equal(a, b)
        a, ra, *_ = plain.step(expert.predict(a)[0])
        b, rb, *_ = wrapped.step(np.zeros((wrapped.num_envs, 2), dtype=np.float32))
        assert np.array_equal(ra, rb)
    plain.close()
    wrapped.close()


class _Constant:
    def __init__(self, value):
        self.value = np.asarray(value, dtype=np.float32)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.atleast_2d(observation)
        return np.broadcast_to(self.value, (len(obs), 2)).copy(), state


def test_the_policy_is_the_heuristic_plus_the_scaled_correction_clipped():
    expert = _expert(V2)
    obs = _venv().reset()
    base = expert.predict(obs)[0]
    assert np.array_equal(ResidualPolicy(_Constant([0, 0]), expert, 0.3).predict(obs)[0], base)
    moved = ResidualPolicy(_Constant([1, -1]), expert, 0.3).predict(obs)[0]
    assert np.allclose(moved, np.clip(base + [0.3, -0.3], -1, 1))
    with pytest.raises(ConfigError, match="scale must be in"):
        ResidualConfig(scale=1.5)
    with pytest.raises(ConfigError, match="no 'paper' budget"):
        load_config("paper")


def test_residual_sac_trains_through_the_registry_and_loads(tmp_path):
    out = tmp_path / "residual-sac_s0"
    agents.get("residual-sac", V2).train(V2, 0, "smoke", out)
    meta = json.loads((out / "policy.json").read_text())
    assert meta["config"]["extra"]["residual_scale"] == 0.3 and meta["config"]["algo"] == "SAC"
    assert sorted(p.name for p in (out / "checkpoints").iterdir()) == ["000000200", "000000400"]
    policy = agents.make("residual-sac", "racing/Circuit-v1", model_dir=out, seed=0)
    obs = np.zeros((5, 44), dtype=np.float32)
    action = policy.predict(obs)[0]
    base = policy.expert.predict(obs)[0]
    assert action.shape == (5, 2) and np.all(np.abs(action - base) <= 0.3 + 1e-6)
    dagger_like = tmp_path / "plain"
    dagger_like.mkdir()
    meta["config"]["extra"].pop("residual_scale")
    from benchmarks.learners.modelio import load_model, save_model

    loaded = load_model(out, "policy")
    save_model(dagger_like, "policy", loaded.tensors, kind=loaded.kind, config=meta["config"])
    with pytest.raises(ModelFileError, match="not a residual-sac model"):
        agents.make("residual-sac", "racing/Circuit-v1", model_dir=dagger_like, seed=0)
