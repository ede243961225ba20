"""Racing agents: every one trains on the smoke budget, saves weights-only, loads and evaluates the same;
GAIL's reward reaches the learner at its strength; BC lowers the imitation loss on racing demos."""

import json

import numpy as np
import pytest
import torch
import yaml

from benchmarks import agents
from racing import demos, protocol, training

torch.set_num_threads(1)
ENV = "racing/Oval-v0"
EXPECTED = {"ppo", "sac", "sac-gail-0.1", "sac-gail-0.5", "ppo-gail-0.1", "ppo-gail-0.5",
            "ppo-gail-bc-0.1", "ppo-gail-bc-0.5", "sac-gail-bc-0.1", "sac-gail-bc-0.5"}


def test_every_agent_of_the_issue_is_registered_and_trainable():
    assert EXPECTED <= set(training.agents())
    for name in EXPECTED | {"heuristic"}:
        spec = agents.get(name, ENV)
        assert spec.trainable == (name != "heuristic")


def test_configs_resolve_with_budget_overrides_and_inheritance():
    sac_smoke, sac_paper = training.load_config("sac", "smoke"), training.load_config("sac", "paper")
    assert sac_paper["total_timesteps"] == 15_000_000 and sac_paper["policy"]["net_arch"] == [512, 512, 512]
    assert sac_smoke["total_timesteps"] < 1000
    bc = training.load_config("ppo-gail-bc-0.5", "standard")
    assert bc["algo"] == "PPO" and bc["gail"]["strength"] == 0.5 and bc["bc"]["strength"] == 0.5
    assert bc["hyperparams"] == training.load_config("ppo", "standard")["hyperparams"]
    # The ML-Agents knob (agent steps per gradient step; ours 4, the paper's 20), whatever the number of cars.
    assert training.algo_kwargs(training.load_config("sac", "standard"), 20, 0)["gradient_steps"] == 5
    assert training.algo_kwargs(training.load_config("sac", "standard"), 40, 0)["gradient_steps"] == 10
    paper_knob = {**training.load_config("sac", "standard"), "hyperparams": {**training.load_config("sac", "standard")["hyperparams"], "steps_per_update": 20}}
    assert training.algo_kwargs(paper_knob, 5, 0)["train_freq"] == (4, "step")  # 5 slots: every 4th vector step
    assert training.algo_kwargs(training.load_config("ppo", "standard"), 20, 0)["n_steps"] * 20 == 20480
    with pytest.raises(Exception, match="budget"):
        training.load_config("sac", "huge")


def test_train_agent_rejects_a_thread_count_below_one(tmp_path):
    with pytest.raises(training.ConfigError, match="threads must be >= 1, got 0"):
        training.train_agent("sac", ENV, 0, "smoke", tmp_path / "sac", threads=0)
    assert not (tmp_path / "sac" / "config.yaml").exists()


def test_selection_score_ranks_finishing_then_clean_then_fast():
    fast = {"races_not_finished": 0, "border_collisions_per_lap": 0.5, "race_time_s": 120.0}
    slow = {**fast, "race_time_s": 130.0}
    clean = {**slow, "border_collisions_per_lap": 0.1}
    no_laps = {"races_not_finished": 0, "border_collisions_per_lap": float("nan"), "race_time_s": float("nan")}
    crashes = {"races_not_finished": 1, "border_collisions_per_lap": 0.0, "race_time_s": 100.0}
    ranked = sorted([crashes, no_laps, slow, fast, clean], key=training.selection_score)
    assert ranked == [clean, fast, slow, no_laps, crashes]


def _with(tmp_path, monkeypatch, **keys):
    """A config directory whose sac.yaml sets ``keys`` in its smoke budget, in place of racing/configs."""
    doc = yaml.safe_load((training.CONFIG_DIR / "sac.yaml").read_text())
    doc["budgets"]["smoke"].update(keys)
    configs = tmp_path / "configs"
    configs.mkdir()
    (configs / "sac.yaml").write_text(yaml.safe_dump(doc))
    monkeypatch.setattr(training, "CONFIG_DIR", configs)


def test_select_keeps_the_best_checkpoint_on_held_out_races(tmp_path, monkeypatch):
    _with(tmp_path, monkeypatch, checkpoint_every=100, select={"from_timesteps": 200, "races": 1, "laps": 1, "max_steps": 60})
    out = tmp_path / "sac"
    timings = training.train_agent("sac", ENV, 3, "smoke", out)
    doc = json.loads((out / "selection.json").read_text())
    ts = [r["timesteps"] for r in doc["checkpoints"]]
    assert ts == sorted(ts) and ts[0] >= 200 and ts[-1] == timings["timesteps"] and len(ts) >= 2
    best = min(doc["checkpoints"], key=lambda r: tuple(r["score"]))
    assert doc["eval_seed"] == training.SELECT_SEED_OFFSET + 3
    assert doc["selected_timesteps"] == best["timesteps"] == timings["selected_timesteps"]
    chosen = out / "checkpoints" / f"{best['timesteps']:09d}" / "policy.safetensors"
    assert (out / "policy.safetensors").read_bytes() == chosen.read_bytes()
    assert timings["select_s"] > 0 and timings["total_s"] >= timings["learn_s"] + timings["select_s"]
    agents.make("sac", ENV, model_dir=out).predict(np.zeros((2, 44), np.float32))


@pytest.mark.parametrize(("keys", "match"), [
    ({"checkpoint_every": 0, "select": {"from_timesteps": 0, "races": 1, "laps": 1, "max_steps": 60}}, "checkpoint_every must be > 0"),
    ({"checkpoint_every": 100, "select": {"races": 1}}, "select must set exactly"),
    ({"checkpoint_every": 100, "select": {"from_timesteps": 10**9, "races": 1, "laps": 1, "max_steps": 60}}, "from_timesteps must be"),
    ({"checkpoint_every": 100, "select": {"from_timesteps": 0, "races": 0, "laps": 1, "max_steps": 60}}, "select.races must be"),
])
def test_select_config_errors_name_the_fix(tmp_path, monkeypatch, keys, match):
    _with(tmp_path, monkeypatch, **keys)
    with pytest.raises(training.ConfigError, match=match):
        training.train_agent("sac", ENV, 0, "smoke", tmp_path / "sac")
    assert not (tmp_path / "sac" / "config.yaml").exists()


def same_rows(a, b):
    """Equal protocol rows, NaN equal to NaN."""
    return len(a) == len(b) and all(
        x.keys() == y.keys() and all(np.array_equal(x[k], y[k], equal_nan=True) for k in x) for x, y in zip(a, b, strict=True)
    )


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_smoke_train_save_load_evaluate(name, tmp_path):
    out = tmp_path / name
    timings = agents.get(name, ENV).train(ENV, 0, "smoke", out)
    assert timings["timesteps"] >= training.load_config(name, "smoke")["total_timesteps"]
    assert timings["torch_threads"] == 1
    assert (out / "policy.safetensors").is_file() and not list(out.glob("*.zip"))
    used = yaml.safe_load((out / "config.yaml").read_text())
    assert used["agent"] == name and used["budget"] == "smoke"
    assert used["config"]["policy"] == training.load_config(name, "smoke")["policy"]
    header = (out / "training_curve.csv").read_text().splitlines()[0].split(",")
    assert {"timesteps", "mean_return", "mean_episode_length"} <= set(header)
    if used["config"]["gail"]:
        assert demos.load(out / "demos").meta["source"] == "heuristic"  # no sac model in tmp_path
    a = agents.make(name, ENV, model_dir=out)
    b = agents.make(name, ENV, model_dir=out)
    obs = np.random.default_rng(0).uniform(-1, 1, (7, 44)).astype(np.float32)
    assert np.array_equal(a.predict(obs)[0], b.predict(obs)[0])
    rows_a = protocol.evaluate(a, "oval", races=1, laps=1, max_steps=80)
    rows_b = protocol.evaluate(b, "oval", races=1, laps=1, max_steps=80)
    assert same_rows(rows_a, rows_b)


def test_gail_reward_reaches_the_learner_at_its_strength():
    from stable_baselines3.common.callbacks import BaseCallback

    cfg = training.load_config("sac-gail-0.5", "smoke")
    d = demos.record(ENV, 300, seed=0)
    run = training.build(cfg, ENV, 0, d)
    seen = []

    class Check(BaseCallback):
        def _on_step(self):
            for r, info in zip(self.locals["rewards"], self.locals["infos"], strict=True):
                seen.append((r, info["extrinsic_reward"], info["gail_reward"]))
            return True

    run.model.learn(total_timesteps=200, callback=Check())
    r, ext, gail = (np.array(x) for x in zip(*seen, strict=True))
    assert cfg["gail"]["strength"] == 0.5 and not cfg["normalize"]["norm_reward"]
    assert np.abs(gail).max() > 0.1  # the discriminator's reward is not negligible
    np.testing.assert_allclose(r, ext + 0.5 * gail, rtol=1e-5, atol=1e-5)
    # And what the learner stores is that reward too.
    stored = run.model.replay_buffer.rewards[: run.model.replay_buffer.pos].reshape(-1)
    np.testing.assert_allclose(np.sort(stored), np.sort(r), rtol=1e-5, atol=1e-5)


@pytest.mark.parametrize("name", ["ppo-gail-bc-0.5", "sac-gail-bc-0.5"])
def test_bc_lowers_the_imitation_loss_on_racing_demos(name):
    cfg = training.load_config(name, "smoke")
    cfg["bc"].update(gradient_steps=20, batch_size=128, learning_rate=1e-3)
    d = demos.record(ENV, 1500, seed=1)
    run = training.build(cfg, ENV, 0, d)
    run.bc.init_callback(run.model)
    first = run.bc.bc_round()
    for _ in range(10):
        last = run.bc.bc_round()
    assert last < first - 0.3, (first, last)  # nats per action; measured over 10 rounds: PPO 2.01 -> 1.48, SAC 2.32 -> -1.19


def test_demonstrations_vary_starts_and_round_trip(tmp_path):
    d = demos.record(ENV, 900, seed=0, laps=1, max_steps=60)  # 60-step races: several races in 900 car-steps
    assert len(d.observations) == 900 and d.actions.shape == (900, 2)
    assert d.meta["races"] >= 3 and d.meta["car_steps"] == 900
    assert d.meta["driving_time_car_s"] == pytest.approx(900 / 20)
    assert np.abs(d.actions).max() <= 1.0
    first_obs = [d.observations[d.race == k][:5] for k in range(2)]
    assert not np.allclose(first_obs[0], first_obs[1])  # another grid permutation
    demos.save(d, tmp_path / "d")
    back = demos.load(tmp_path / "d")
    assert np.array_equal(back.observations, d.observations) and back.meta == d.meta


def test_demos_find_the_sweeps_sac_cell_of_the_same_seed(tmp_path, monkeypatch):
    monkeypatch.delenv(demos.MODEL_ENV_VAR, raising=False)
    cells = tmp_path / "cells"
    for seed in (0, 1):
        (cells / f"racing-Oval-v0__sac__{seed}" / "model").mkdir(parents=True)
        (cells / f"racing-Oval-v0__sac__{seed}" / "model" / "policy.json").write_text("{}")
    partial = cells / ".partial" / "racing-Oval-v0__sac-gail-0.1__1.abcd" / "model"
    assert demos.find_sac_model(partial, ENV, 1) == cells / "racing-Oval-v0__sac__1" / "model"
    assert demos.find_sac_model(partial, ENV, 7) == cells / "racing-Oval-v0__sac__0" / "model"
    assert demos.find_sac_model(tmp_path / "elsewhere", ENV, 0) is None
