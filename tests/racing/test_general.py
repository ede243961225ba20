"""Training for generalisation: the trainer takes the v1 and procedural env IDs, the
``general`` tier exists only where a config defines it, checkpoint selection races generated *training*
tracks, and a model refuses to drive an env of another observation version."""

import json

import numpy as np
import pytest
import torch
import yaml

from benchmarks import agents
from benchmarks.errors import ConfigError
from racing import protocol, training
from racing.heuristic import HeuristicDriver
from racing.trackgen import HELDOUT_TRACK_SEEDS, TRAIN_TRACK_SEEDS

torch.set_num_threads(1)
PROCEDURAL = "racing/Procedural-v1"


def test_the_trainer_takes_every_shipped_track_at_both_versions_and_the_procedural_env():
    envs = training.trainable_envs()
    assert {"racing/Oval-v0", "racing/Circuit-v0", "racing/Oval-v1", "racing/Circuit-v1", PROCEDURAL} <= set(envs)
    assert training.env_kwargs("racing/Oval-v0") == {"track": "oval"}
    assert training.env_kwargs("racing/Circuit-v1") == {"track": "circuit", "observation": "v1"}
    assert training.env_kwargs(PROCEDURAL) == {"track_seeds": "train", "observation": "v1"}
    with pytest.raises(ConfigError, match="racing/Nowhere-v1"):
        training.env_kwargs("racing/Nowhere-v1")
    assert [training.observation_of(e) for e in ("racing/Oval-v0", "racing/Oval-v1", PROCEDURAL)] == ["v0", "v1", "v1"]


def test_the_general_tier_exists_only_where_a_config_defines_it(tmp_path, monkeypatch):
    sac, ppo = training.load_config("sac", "general"), training.load_config("ppo", "general")
    assert sac["total_timesteps"] > training.load_config("sac", "standard")["total_timesteps"]
    assert sac["select"]["from_timesteps"] <= sac["total_timesteps"] and ppo["select"]
    # A config (or what it inherits) without budgets.general has no such tier: no silent fallback to the defaults.
    doc = yaml.safe_load((training.CONFIG_DIR / "sac.yaml").read_text())
    del doc["budgets"]["general"]
    configs = tmp_path / "configs"
    configs.mkdir()
    (configs / "sac.yaml").write_text(yaml.safe_dump(doc))
    (configs / "sac-x.yaml").write_text(yaml.safe_dump({"inherit": "sac"}))
    monkeypatch.setattr(training, "CONFIG_DIR", configs)
    with pytest.raises(ConfigError, match="'sac-x' has no 'general' budget"):
        training.load_config("sac-x", "general")
    from nearaccident import training as na_training

    with pytest.raises(ConfigError, match="general is the racing generalisation tier"):
        na_training.recipe("ppo", "general")


def test_selection_races_generated_training_tracks_never_held_out_ones():
    tracks = training.selection_tracks(PROCEDURAL, 0, 6)
    seeds = [int(t.name.removeprefix("gen-")) for t in tracks]
    assert len(set(seeds)) == 6 and all(s in TRAIN_TRACK_SEEDS and s not in HELDOUT_TRACK_SEEDS for s in seeds)
    assert [t.name for t in training.selection_tracks(PROCEDURAL, 0, 6)] == [t.name for t in tracks]
    assert [t.name for t in training.selection_tracks(PROCEDURAL, 1, 6)] != [t.name for t in tracks]
    assert training.selection_tracks("racing/Circuit-v1", 0, 3) == ["circuit"] * 3


def test_evaluate_tracks_on_one_track_is_the_protocol_row_for_row():
    driver = HeuristicDriver.for_track("oval")
    kw = {"laps": 1, "seed": 5, "max_steps": 80}
    by_tracks = protocol.evaluate_tracks(driver, ["oval", "oval"], **kw)
    assert json.dumps(by_tracks) == json.dumps(protocol.evaluate(driver, "oval", races=2, **kw))  # NaN == NaN
    assert by_tracks[0]["race_seed"] != by_tracks[1]["race_seed"]


def test_evaluate_tracks_builds_each_races_agent_from_its_track_when_asked():
    from racing.trackgen import generate_track

    tracks = ["oval", generate_track(HELDOUT_TRACK_SEEDS[0])]
    built: list = []

    def for_track(track):
        built.append(track)
        return HeuristicDriver.for_track(track)

    kw = {"laps": 1, "seed": 5, "max_steps": 60}
    rows = protocol.evaluate_tracks(None, tracks, agent_for_track=for_track, **kw)
    assert built == tracks
    by_hand = [protocol.evaluate_tracks(HeuristicDriver.for_track(t), [t], **kw)[0] for t in tracks]
    assert json.dumps([r["race_seed"] for r in rows]) == json.dumps(
        [protocol._seed(5, 0), protocol._seed(5, 1)]
    )  # race k keeps its reset seed
    assert json.dumps(rows[0]) == json.dumps(by_hand[0])
    for bad in ({"agent": HeuristicDriver.for_track("oval"), "agent_for_track": for_track}, {"agent": None}):
        with pytest.raises(ConfigError, match="exactly one of agent and agent_for_track"):
            protocol.evaluate_tracks(bad.pop("agent"), tracks, **bad, **kw)


def test_imitation_agents_refuse_the_v1_envs_their_demonstrations_do_not_exist_for(tmp_path):
    with pytest.raises(ConfigError, match="recorded on the v0 envs"):
        training.train_agent("ppo-gail-0.1", PROCEDURAL, 0, "smoke", tmp_path / "m")
    assert not (tmp_path / "m" / "config.yaml").exists()


def test_sac_trains_on_procedural_tracks_selects_on_training_tracks_and_drives_only_v1_envs(tmp_path, monkeypatch):
    doc = yaml.safe_load((training.CONFIG_DIR / "sac.yaml").read_text())
    doc["budgets"]["smoke"].update(
        checkpoint_every=200, select={"from_timesteps": 200, "races": 2, "laps": 1, "max_steps": 40}
    )
    configs = tmp_path / "configs"
    configs.mkdir()
    (configs / "sac.yaml").write_text(yaml.safe_dump(doc))
    monkeypatch.setattr(training, "CONFIG_DIR", configs)
    out = tmp_path / "sac"
    training.train_agent("sac", PROCEDURAL, 4, "smoke", out)
    assert yaml.safe_load((out / "config.yaml").read_text())["env_id"] == PROCEDURAL
    sel = json.loads((out / "selection.json").read_text())
    assert [r["timesteps"] for r in sel["checkpoints"]] == [200, 400] and sel["eval_seed"] == 20_004
    policy = agents.make("sac", "racing/Circuit-v1", model_dir=out)
    assert np.asarray(policy.predict(np.zeros((5, 44), np.float32))[0]).shape == (5, 2)
    with pytest.raises(ConfigError, match="observation v1.*cannot drive racing/Circuit-v0"):
        agents.make("sac", "racing/Circuit-v0", model_dir=out)


def test_a_jump_of_the_projection_earns_no_progress_reward():
    from racing.rewards import MAX_PROGRESS_SPEED, progress_term

    s_old = np.array([100.0, 100.0, 830.0, 100.0])
    s_new = np.array([101.5, 480.0, 2.0, 101.5])  # driving, a 380 m cut across the infield, over the line, parked
    active = np.array([True, True, True, False])
    r = progress_term(s_new, s_old, 838.0, active, 0.1, dt=0.05)
    assert np.allclose(r, [0.15, 0.0, 1.0, 0.0])
    assert MAX_PROGRESS_SPEED * 0.05 < 380.0 and progress_term(s_new, s_old, 838.0, active, 0.1, dt=5.0)[1] > 0
