"""Racing agents: every one trains on the smoke budget, saves weights-only, loads and evaluates the same;
GAIL's discriminator separates held-out demos, its reward reaches the learner (PPO at collection, SAC
relabelled at sampling), parked cars get none; BC lowers the imitation loss on racing demos."""

import json
import shutil

import numpy as np
import pytest
import torch
import yaml
from safetensors.numpy import load_file

from benchmarks import agents
from racing import demos, protocol, training

torch.set_num_threads(1)
ENV = "racing/Oval-v0"
EXPECTED = {
    "ppo",
    "sac",
    "sac-gail-0.1",
    "sac-gail-0.5",
    "ppo-gail-0.1",
    "ppo-gail-0.5",
    "ppo-gail-bc-0.1",
    "ppo-gail-bc-0.5",
    "sac-gail-bc-0.1",
    "sac-gail-bc-0.5",
    "ppo-offset-0.1",
    "ppo-offset-0.5",
    "ppo-gail-logit-0.1",
    "ppo-gail-logit-0.5",
}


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
    paper_knob = {
        **training.load_config("sac", "standard"),
        "hyperparams": {**training.load_config("sac", "standard")["hyperparams"], "steps_per_update": 20},
    }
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
    _with(
        tmp_path,
        monkeypatch,
        checkpoint_every=100,
        select={"from_timesteps": 300, "races": 1, "laps": 1, "max_steps": 60},
    )
    out = tmp_path / "sac"
    timings = training.train_agent("sac", ENV, 3, "smoke", out)
    doc = json.loads((out / "selection.json").read_text())
    assert (
        [r["timesteps"] for r in doc["checkpoints"]]
        == [300, 400]
        == [int(c.name) for c in sorted((out / "checkpoints").glob("*"))][2:]
    )
    assert doc["eval_seed"] == 20_003 and timings["selected_timesteps"] == doc["selected_timesteps"]
    assert timings["select_s"] > 0 and timings["total_s"] >= timings["learn_s"] + timings["select_s"]
    assert not (out / training.PARTIAL_TIMINGS).exists()
    # A run interrupted in selection (final model in place, no selection.json) resumes to the same choice.
    selected = (out / "policy.safetensors").read_bytes()
    for f in ("policy.safetensors", "policy.json"):
        shutil.copy2(out / "checkpoints" / f"{timings['timesteps']:09d}" / f, out / f)
    (out / "selection.json").unlink()
    (out / "timings.json").unlink()
    resumed = training.finish_selection(out)
    assert resumed["selected_timesteps"] == timings["selected_timesteps"] and resumed["selection_resumed"]
    assert (out / "policy.safetensors").read_bytes() == selected and json.loads(
        (out / "selection.json").read_text()
    ) == doc
    # An independent answer: the published sac model as one candidate, beside the untrained final model.
    # It finishes its lap and the untrained one does not, so it must be kept, whatever the order.
    published = demos.PROJECT_ROOT / "docs" / "results" / "racing" / "models" / "sac_s0"
    expert = out / "checkpoints" / "000000300"
    for f in ("policy.safetensors", "policy.json"):
        shutil.copy2(published / f, expert / f)
    chosen = training.select_checkpoint(ENV, 3, out, {"from_timesteps": 300, "races": 1, "laps": 1, "max_steps": 600})
    assert chosen["selected_timesteps"] == 300
    rows = {r["timesteps"]: r for r in chosen["checkpoints"]}
    assert rows[300]["races_not_finished"] == 0 and rows[400]["races_not_finished"] == 1
    assert (out / "policy.safetensors").read_bytes() == (published / "policy.safetensors").read_bytes()
    agents.make("sac", ENV, model_dir=out).predict(np.zeros((2, 44), np.float32))


@pytest.mark.parametrize(
    ("keys", "match"),
    [
        (
            {"checkpoint_every": 0, "select": {"from_timesteps": 0, "races": 1, "laps": 1, "max_steps": 60}},
            "checkpoint_every must be > 0",
        ),
        ({"checkpoint_every": 100, "select": {"races": 1}}, "select must set exactly"),
        (
            {"checkpoint_every": 100, "select": {"from_timesteps": 10**9, "races": 1, "laps": 1, "max_steps": 60}},
            "from_timesteps must be",
        ),
        (
            {"checkpoint_every": 100, "select": {"from_timesteps": 0, "races": 0, "laps": 1, "max_steps": 60}},
            "select.races must be",
        ),
    ],
)
def test_select_config_errors_name_the_fix(tmp_path, monkeypatch, keys, match):
    _with(tmp_path, monkeypatch, **keys)
    with pytest.raises(training.ConfigError, match=match):
        training.train_agent("sac", ENV, 0, "smoke", tmp_path / "sac")
    assert not (tmp_path / "sac" / "config.yaml").exists()


def same_rows(a, b):
    """Equal protocol rows, NaN equal to NaN."""
    return len(a) == len(b) and all(
        x.keys() == y.keys() and all(np.array_equal(x[k], y[k], equal_nan=True) for k in x)
        for x, y in zip(a, b, strict=True)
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
        assert demos.load(out / "demos").meta["source"] == "heuristic"  # the smoke budget's demos.expert
    a = agents.make(name, ENV, model_dir=out)
    b = agents.make(name, ENV, model_dir=out)
    obs = np.random.default_rng(0).uniform(-1, 1, (7, 44)).astype(np.float32)
    assert np.array_equal(a.predict(obs)[0], b.predict(obs)[0])
    rows_a = protocol.evaluate(a, "oval", races=1, laps=1, max_steps=80)
    rows_b = protocol.evaluate(b, "oval", races=1, laps=1, max_steps=80)
    assert same_rows(rows_a, rows_b)


def _learn_and_watch(name, steps=200):
    """Build ``name`` (smoke) on heuristic demos, learn ``steps``; returns the run and every step's (reward, extrinsic, gail)."""
    from stable_baselines3.common.callbacks import BaseCallback

    cfg = training.load_config(name, "smoke")
    run = training.build(cfg, ENV, 0, demos.record(ENV, 300, seed=0))
    seen = []

    class Check(BaseCallback):
        def _on_step(self):
            for r, info in zip(self.locals["rewards"], self.locals["infos"], strict=True):
                seen.append((r, info["extrinsic_reward"], info["gail_reward"]))
            return True

    run.model.learn(total_timesteps=steps, callback=Check())
    return run, cfg, (np.array(x) for x in zip(*seen, strict=True))


def test_ppo_gail_reward_reaches_the_learner_at_its_strength():
    run, cfg, (r, ext, gail) = _learn_and_watch("ppo-gail-0.5")
    assert cfg["gail"]["strength"] == 0.5 and not cfg["normalize"]["norm_reward"]
    assert (gail > 0).all() and run.gail.trainer.updates > 0
    np.testing.assert_allclose(r, ext + 0.5 * gail, rtol=1e-5, atol=1e-5)


def test_sac_buffer_stores_extrinsic_rewards_and_relabels_with_the_current_discriminator():
    run, cfg, (r, ext, _) = _learn_and_watch("sac-gail-0.5")
    np.testing.assert_array_equal(r, ext)  # SAC's env step carries the extrinsic reward only
    buf, trainer = run.model.replay_buffer, run.gail.trainer
    stored = buf.rewards[: buf.pos].reshape(-1)
    np.testing.assert_allclose(np.sort(stored), np.sort(ext), rtol=1e-6, atol=1e-7)  # ... and so is what it stores
    assert buf.samples_drawn > 0 and trainer.updates == buf.samples_drawn // cfg["gail"]["update_every"]

    inds, envs = np.arange(buf.pos), np.arange(buf.pos) % buf.n_envs
    raw, acts = buf.observations[inds, envs], buf.actions[inds, envs]
    before = buf.relabelled(inds, envs).rewards.numpy().ravel()
    np.testing.assert_allclose(before, buf.rewards[inds, envs] + 0.5 * trainer.reward(raw, acts), rtol=1e-5, atol=1e-6)
    trainer.update(raw, acts, rounds=20)  # the discriminator changes ...
    after = buf.relabelled(inds, envs).rewards.numpy().ravel()
    assert np.abs(after - before).max() > 1e-3  # ... so the same stored transitions get other rewards
    np.testing.assert_allclose(after, buf.rewards[inds, envs] + 0.5 * trainer.reward(raw, acts), rtol=1e-5, atol=1e-6)


def test_discriminator_of_the_production_config_separates_held_out_demos_from_an_untrained_policy():
    """The first published runs' discriminator stayed at chance (logits +0.06 vs -0.07)."""
    cfg = training.load_config("ppo-gail-0.1", "standard")
    assert cfg["gail"]["penalty"] == "sigmoid-one-centred" and cfg["gail"]["gradient_penalty"] == 10.0
    assert cfg["demos"]["expert"] == "agent:sac"  # the same seed's sac: the published one here
    d = demos.record(ENV, 3000, seed=0, model_dir=demos.expert_source("docs/results/racing/models/sac_s{seed}", 0))
    cfg["num_races"] = 1  # 5 slots: fewer untrained-policy samples per step; the gail config is production
    run = training.build(cfg, ENV, 0, d)
    obs = run.norm.reset()
    for _ in range(600):  # 3000 car-steps of the untrained policy; the wrapper holds out every 10th
        obs, *_ = run.norm.step(run.model.predict(obs, deterministic=False)[0])
    wrapper = run.gail
    for _ in range(200):
        wrapper.trainer.update(*wrapper.train_samples.rows(), rounds=1)
    held = wrapper.diagnostics()
    assert wrapper.heldout_samples.filled == 300 and len(wrapper.trainer.heldout_obs) == 300
    assert held["gail_heldout_accuracy"] >= 0.8, held
    assert held["gail_heldout_logit_gap"] >= 1.0, held  # accuracy alone can hide a flat discriminator


def test_parked_car_gets_no_gail_reward_and_stays_out_of_the_discriminator():
    import racing
    from benchmarks.learners.gail import PARKED, GailConfig, GailRewardWrapper, GailTrainer
    from racing.heuristic import HeuristicDriver

    venv = racing.vec_env(num_races=1, on_finish="park", laps=1, max_steps=900, start_jitter=0.5)
    venv.seed(0)
    d = demos.record(ENV, 300, seed=0)
    wrapper = GailRewardWrapper(
        venv, GailTrainer(d.observations, d.actions, GailConfig(batch_size=32, update_every=20), seed=0)
    )
    driver, obs = HeuristicDriver(), wrapper.reset()
    parked = live = 0
    for _ in range(900):
        obs, rewards, dones, infos = wrapper.step(driver.predict(obs)[0])
        for r, info in zip(rewards, infos, strict=True):
            if info["parked"]:
                parked += 1
                assert info["gail_reward"] == 0.0 and r == 0.0 and info["gail_role"] == PARKED
            else:
                live += 1
                assert info["gail_reward"] > 0.0
        if parked >= 20:
            break
    assert parked >= 20  # cars finished their lap and parked
    assert wrapper.train_samples.filled + wrapper.heldout_samples.filled == live  # no parked state reached it


def test_smoke_training_twice_gives_bit_identical_weights(tmp_path):
    name = "sac-gail-bc-0.1"  # SAC, GAIL relabelling, BC and demonstrations in one run
    a = training.train_agent(name, ENV, 1, "smoke", tmp_path / "a")
    b = training.train_agent(name, ENV, 1, "smoke", tmp_path / "b")
    assert a["gail_updates"] == b["gail_updates"] > 0 and a["bc_losses"] == b["bc_losses"]
    # Tensors, not file bytes: safetensors writes its metadata dict in a per-process order.
    wa, wb = load_file(tmp_path / "a" / "policy.safetensors"), load_file(tmp_path / "b" / "policy.safetensors")
    assert sorted(wa) == sorted(wb) and all(np.array_equal(wa[k], wb[k]) for k in wa)
    da, db = demos.load(tmp_path / "a" / "demos"), demos.load(tmp_path / "b" / "demos")
    assert np.array_equal(da.observations, db.observations) and np.array_equal(da.actions, db.actions)
    ca = (tmp_path / "a" / "training_curve.csv").read_text().splitlines()
    cb = (tmp_path / "b" / "training_curve.csv").read_text().splitlines()
    drop_wall = [",".join(line.split(",")[:-1]) for line in ca], [",".join(line.split(",")[:-1]) for line in cb]
    assert drop_wall[0] == drop_wall[1]  # the same curve and discriminator diagnostics, but for wall_time_s


def test_ppo_offset_adds_its_constant_to_live_car_steps_only():
    from stable_baselines3.common.callbacks import BaseCallback

    cfg = training.load_config("ppo-offset-0.5", "smoke")
    assert cfg["reward_offset"] == pytest.approx(0.5 * 0.660) and not cfg["gail"] and not cfg["demos"]
    assert {k: v for k, v in cfg.items() if k != "reward_offset"} == {
        k: v for k, v in training.load_config("ppo", "smoke").items() if k != "reward_offset"
    }
    run = training.build(cfg, ENV, 0)
    seen = []

    class Check(BaseCallback):
        def _on_step(self):
            seen.extend(
                (r, i["extrinsic_reward"]) for r, i in zip(self.locals["rewards"], self.locals["infos"], strict=True)
            )
            return True

    run.model.learn(total_timesteps=100, callback=Check())
    r, ext = (np.array(x) for x in zip(*seen, strict=True))
    np.testing.assert_allclose(r - ext, 0.33, rtol=1e-5)


@pytest.mark.parametrize("name", ["ppo-gail-bc-0.5", "sac-gail-bc-0.5"])
def test_bc_lowers_the_imitation_loss_on_racing_demos(name):
    cfg = training.load_config(name, "smoke")
    cfg["bc"].update(gradient_steps=20, batch_size=128, strength=1.0)
    cfg["hyperparams"]["learning_rate"] = 1e-3  # BC's rate: the policy's x strength
    d = demos.record(ENV, 1500, seed=1)
    run = training.build(cfg, ENV, 0, d)
    run.bc.init_callback(run.model)
    first = run.bc.bc_round()
    for _ in range(10):
        last = run.bc.bc_round()
    assert last < first - 0.3, (
        first,
        last,
    )  # nats per action; measured over 10 rounds: PPO 2.01 -> 1.48, SAC 2.32 -> -1.19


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


def test_demonstration_source_is_named_by_the_config(tmp_path, monkeypatch):
    assert demos.expert_source("heuristic", 4) is None
    published = demos.expert_source("docs/results/racing/models/sac_s{seed}", 2)
    assert (
        published == demos.PROJECT_ROOT / "docs/results/racing/models/sac_s2" and (published / "policy.json").is_file()
    )
    assert training.load_config("sac-gail-bc-0.5", "standard")["demos"]["expert"] == "agent:sac"
    assert training.needs("sac-gail-bc-0.5")("racing/Oval-v0", "standard") == ("sac",)
    assert training.needs("sac-gail-bc-0.5")("racing/Oval-v0", "smoke") == ()  # smoke records the heuristic
    with pytest.raises(training.ConfigError, match="trains sac first"):
        training.trainer("sac-gail-0.1")("racing/Oval-v0", 0, "standard", tmp_path / "m")
    with pytest.raises(training.ConfigError, match="no model at .*sac_s7.*set demos.expert to 'heuristic'"):
        demos.expert_source("docs/results/racing/models/sac_s{seed}", 7)
    doc = yaml.safe_load((training.CONFIG_DIR / "sac-gail-0.1.yaml").read_text())
    doc["defaults"]["demos"]["expert"] = "auto"  # the old, cell-order-dependent source
    configs = tmp_path / "configs"
    configs.mkdir()
    for f in ("sac.yaml",):
        (configs / f).write_text((training.CONFIG_DIR / f).read_text())
    (configs / "sac-gail-0.1.yaml").write_text(yaml.safe_dump(doc))
    monkeypatch.setattr(training, "CONFIG_DIR", configs)
    with pytest.raises(training.ConfigError, match="demos.expert must name its source"):
        training.load_config("sac-gail-0.1", "standard")
