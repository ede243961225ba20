"""DAgger from the heuristic: the schedule, the labels, the fit, and a training end to end."""

import csv
import json

import numpy as np
import pytest

import racing
from benchmarks import agents
from benchmarks.errors import ConfigError
from racing.dagger import DaggerConfig, Student, _expert, drive_round, load_config, race_kwargs, trainable_envs

V2 = "racing/Procedural-v2"


def _venv(num_races=1):
    venv = racing.vec_env(
        num_races=num_races, shared_space=False, infos="at_ends", laps=1, max_steps=300, **race_kwargs(V2)
    )
    venv.seed(0)
    return venv


def test_the_experts_share_decays_geometrically_from_one():
    cfg = DaggerConfig()
    betas = [cfg.beta(r) for r in range(cfg.rounds)]
    assert betas[:4] == [1.0, 0.5, 0.25, 0.125]
    assert all(a > b for a, b in zip(betas, betas[1:], strict=False)) and betas[-1] < 0.01
    with pytest.raises(ConfigError, match="beta_decay must be in"):
        DaggerConfig(beta_decay=1.0)
    with pytest.raises(ConfigError, match=r"no 'paper' budget; use one of \['smoke', 'quick', 'general'\]"):
        load_config("paper")
    assert V2 in trainable_envs() and race_kwargs(V2)["shapes"] == "full"


def test_every_visited_state_is_labelled_by_the_expert_whoever_drives():
    venv = _venv()
    obs = venv.reset()
    expert, student = _expert(V2), Student(venv, load_config("smoke"), seed=0)
    rng = np.random.default_rng(0)
    obs, seen, labels, stats = drive_round(venv, obs, expert, None, 1.0, 100, rng)
    assert stats["expert_share"] == 1.0 and seen.shape == (100, 44)
    student.fit_statistics(seen)
    obs, seen, labels, stats = drive_round(venv, obs, expert, student, 0.0, 100, rng)
    assert stats["expert_share"] == 0.0  # the student drove every step
    assert np.array_equal(labels, expert.predict(seen)[0])  # and the expert labelled them all
    assert not np.allclose(student.act(seen), labels, atol=0.05)  # an untrained student does not drive like it
    venv.close()


def test_the_fit_brings_the_student_to_the_experts_actions():
    venv = _venv()
    obs = venv.reset()
    expert, student = _expert(V2), Student(venv, load_config("smoke"), seed=0)
    _, seen, labels, _ = drive_round(venv, obs, expert, None, 1.0, 400, np.random.default_rng(1))
    student.fit_statistics(seen)
    before = float(np.mean((student.act(seen) - np.clip(labels, -1, 1)) ** 2))
    student.fit(seen, labels, 300, 64, np.random.default_rng(2))
    after = float(np.mean((student.act(seen) - np.clip(labels, -1, 1)) ** 2))
    assert after < 0.3 * before
    venv.close()


def test_dagger_trains_through_the_registry_and_loads_weights_only(tmp_path):
    spec = agents.get("dagger", V2)
    assert spec.trainable and agents.get("dagger", "racing/Circuit-v1").trainable
    out = tmp_path / "dagger_s0"
    timings = spec.train(V2, 0, "smoke", out)
    assert sorted(p.name for p in out.iterdir()) == [
        "checkpoints",
        "config.yaml",
        "policy.json",
        "policy.safetensors",
        "selection.json",
        "timings.json",
        "training_curve.csv",
    ]
    rows = list(csv.DictReader((out / "training_curve.csv").open()))
    cfg = load_config("smoke")
    assert [int(r["round"]) for r in rows] == list(range(cfg.rounds))
    shares = [float(r["expert_share"]) for r in rows]
    assert shares[0] == 1.0 and all(a > b for a, b in zip(shares, shares[1:], strict=False))  # the share decays
    assert all(abs(float(r["expert_share"]) - float(r["beta"])) < 0.2 for r in rows)
    assert [int(r["dataset"]) for r in rows] == [cfg.steps_per_round * (k + 1) for k in range(cfg.rounds)]
    selection = json.loads((out / "selection.json").read_text())
    assert selection["selected_round"] in (1, 2) and timings["selected_round"] == selection["selected_round"]
    chosen = out / "checkpoints" / f"{selection['selected_round']:03d}"
    assert (out / "policy.safetensors").read_bytes() == (chosen / "policy.safetensors").read_bytes()
    meta = json.loads((out / "policy.json").read_text())
    assert meta["kind"] == "sb3-policy" and meta["config"]["algo"] == "SAC"
    # the runner's factory builds it for any v1 racing env, and a v0 env refuses it
    policy = agents.make("dagger", "racing/Circuit-v1", model_dir=out, seed=0)
    action, _ = policy.predict(np.zeros(44, dtype=np.float32))
    assert action.shape == (2,) and np.all(np.abs(action) <= 1.0)
    with pytest.raises(ConfigError, match="observation v1"):
        agents.make("dagger", "racing/Oval-v0", model_dir=out, seed=0)
