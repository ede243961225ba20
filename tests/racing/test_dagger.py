"""DAgger from the heuristic: the schedule, the labels, the fit, and a training end to end."""

import csv
import json
from dataclasses import replace

import numpy as np
import pytest

import racing
from benchmarks import agents
from benchmarks.errors import ConfigError
from racing.dagger import DaggerConfig, Student, drive_round, load_config
from racing.learners import expert as _expert
from racing.learners import race_kwargs, trainable_envs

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


# ------------------------------------------------------------------ the curriculum (dagger-plr)
def _plr(**overrides):
    return DaggerConfig(**{"curriculum": "plr", "on_finish": "park", **overrides})


def test_plr_replays_the_tracks_where_cars_were_left_unfinished():
    from racing.dagger import LevelSampler
    from racing.trackgen import TRAIN_TRACK_SEEDS

    failed, easy = 1_001, [1_002, 1_003, 1_004]
    sampler = LevelSampler(TRAIN_TRACK_SEEDS, _plr(buffer_size=4), np.random.default_rng(0))
    sampler.update(failed, 0.4)  # 2 of 5 cars left unfinished
    for seed in easy:
        sampler.update(seed, 0.0)
    p = sampler.replay_distribution()
    assert sorted(p) == sorted([failed, *easy]) and abs(sum(p.values()) - 1.0) < 1e-12
    by_rank = 1.0 / (1.0 + 3 * 0.5 ** (1 / 0.3))  # ranks 1, 2, 2, 2 at temperature 0.3; nothing stale yet
    assert p[failed] == pytest.approx(0.7 * by_rank + 0.3 / 4) and p[failed] > 4 * max(p[s] for s in easy)
    draws = [sampler.sample() for _ in range(2_000)]
    assert 0.45 < sampler.stats()["replay_share"] < 0.55  # replay_prob 0.5
    assert 0.25 < draws.count(failed) / len(draws) < 0.45  # about 0.5 x p[failed]; uniform: 1 in 999 000
    new = [d for d in draws if d not in (failed, *easy)]
    assert all(d in TRAIN_TRACK_SEEDS for d in draws) and len(set(new)) > 0.99 * len(new)
    uniform = LevelSampler(TRAIN_TRACK_SEEDS, _plr(replay_prob=0.0), np.random.default_rng(0))
    uniform.update(failed, 1.0)
    assert failed not in [uniform.sample() for _ in range(500)]


def test_plr_ranks_by_score_mixes_in_staleness_and_keeps_the_highest_scores():
    from racing.dagger import LevelSampler
    from racing.trackgen import TRAIN_TRACK_SEEDS

    stale_only = LevelSampler(TRAIN_TRACK_SEEDS, _plr(staleness=1.0, buffer_size=3), np.random.default_rng(0))
    stale_only.update(1_001, 1.0)
    stale_only.draws = 10
    stale_only.update(1_002, 0.0)  # recorded at draw 10: never stale yet
    assert stale_only.replay_distribution() == {1_001: 1.0, 1_002: 0.0}
    full = LevelSampler(TRAIN_TRACK_SEEDS, _plr(buffer_size=2), np.random.default_rng(0))
    full.update(1_001, 0.2)
    full.update(1_002, 0.6)
    full.update(1_003, 0.2)  # not above the lowest: dropped
    assert full.scores == {1_001: 0.2, 1_002: 0.6}
    full.update(1_004, 0.8)  # replaces the lowest
    assert full.scores == {1_002: 0.6, 1_004: 0.8}
    full.update(1_002, 0.0)  # a buffer track's latest score replaces its earlier one
    assert full.scores == {1_002: 0.0, 1_004: 0.8}


class _Race:
    def __init__(self, seed):
        self.track_seed = seed


class _ParkVenv:
    on_finish, shared, cars, num_envs = "park", None, 2, 4

    def __init__(self):
        self.races = [_Race(1_001), _Race(1_002)]


def test_parked_races_score_a_track_by_the_share_of_cars_that_did_not_finish():
    from racing.dagger import LevelSampler, ParkedRaces
    from racing.trackgen import TRAIN_TRACK_SEEDS

    venv = _ParkVenv()
    sampler = LevelSampler(TRAIN_TRACK_SEEDS, _plr(), np.random.default_rng(0))
    parked = ParkedRaces(venv, sampler)
    assert all(race.track_sampler == sampler.sample for race in venv.races)
    parked.started()
    no = [{} for _ in range(4)]
    parked.step(np.array([True, False, False, False]), no)  # race 0, car 0 finishes: parked
    assert parked.live.tolist() == [False, True, True, True] and not parked.ended
    venv.races[0].track_seed = 1_005  # the race restarts on its next track when its last car is done
    cut = {"TimeLimit.truncated": True}
    parked.step(np.array([False, True, True, True]), [{}, cut, cut, cut])
    assert parked.ended == [(1_001, 0.5), (1_002, 1.0)]
    assert sampler.scores == {1_001: 0.5, 1_002: 1.0}
    assert parked.live.all() and parked.track == [1_005, 1_002]
    with pytest.raises(ConfigError, match="on_finish='park'"):
        venv.on_finish = "reset_race"
        ParkedRaces(venv)


class _ScriptedRace(_ParkVenv):
    """One race of 2 cars: car 0 finishes at step 2, car 1 is cut at step 4; the race restarts on track 1 002."""

    num_envs = 2

    def __init__(self):
        self.races, self.t = [_Race(1_001)], 0

    def step(self, action):
        self.t += 1
        dones = np.array([self.t == 2, self.t == 4])
        infos = [{}, {"TimeLimit.truncated": True} if self.t == 4 else {}]
        if self.t == 4:
            self.races[0].track_seed = 1_002
        return np.full((2, 44), float(self.t)), np.zeros(2), dones, infos


class _Zero:
    def predict(self, obs):
        return np.zeros((len(obs), 2)), None


def test_parked_cars_are_neither_labelled_nor_counted():
    from racing.dagger import ParkedRaces

    venv = _ScriptedRace()
    parked = ParkedRaces(venv)
    parked.started()
    obs, seen, labels, stats = drive_round(
        venv, np.zeros((2, 44)), _Zero(), None, 1.0, 7, np.random.default_rng(0), parked
    )
    assert seen[:, 0].tolist() == [0, 0, 1, 1, 2, 3, 4, 4]  # car 0 parked after step 2, car 1 until step 4
    assert len(labels) == 8 and stats["races"] == 1 and stats["unfinished"] == 0.5
    assert parked.ended == [(1_001, 0.5)] and parked.track == [1_002]


def test_plr_races_replay_a_failed_track():
    from racing.dagger import LevelSampler, ParkedRaces

    venv = racing.vec_env(
        num_races=1, shared_space=False, infos="at_ends", laps=1, max_steps=40, on_finish="park", **race_kwargs(V2)
    )
    sampler = LevelSampler(venv.races[0].track_seeds, _plr(replay_prob=1.0), np.random.default_rng(0))
    parked = ParkedRaces(venv, sampler)
    venv.seed(0)
    obs = venv.reset()
    parked.started()
    first = parked.track[0]
    _, seen, _, stats = drive_round(venv, obs, _expert(V2), None, 1.0, 600, np.random.default_rng(0), parked)
    tracks = [t for t, _ in parked.ended]
    assert stats["races"] == 3 and stats["unfinished"] == 1.0  # 40 steps: no car finishes a lap
    assert tracks[0] == first and tracks[2] == first  # replayed once the buffer held it (one race later)
    assert len(seen) == 600 and sampler.scores[first] == 1.0
    venv.close()


def test_bad_curriculum_settings_raise_config_errors_naming_the_value(tmp_path):
    assert DaggerConfig().curriculum == "uniform" and load_config("general").on_finish == "reset_race"
    assert load_config("general", "dagger-plr") == replace(load_config("general"), curriculum="plr", on_finish="park")
    with pytest.raises(ConfigError, match="curriculum must be one of \\['uniform', 'plr'\\], got 'prl'"):
        DaggerConfig(curriculum="prl")
    with pytest.raises(ConfigError, match="needs on_finish='park', got on_finish='reset_race'"):
        DaggerConfig(curriculum="plr")
    with pytest.raises(ConfigError, match="on_finish must be 'reset_race' or 'park', got 'stop'"):
        DaggerConfig(on_finish="stop")
    with pytest.raises(ConfigError, match=r"replay_prob must be in \[0, 1\], got 1.5"):
        _plr(replay_prob=1.5)
    with pytest.raises(ConfigError, match=r"staleness must be in \[0, 1\], got -0.1"):
        _plr(staleness=-0.1)
    with pytest.raises(ConfigError, match="temperature must be a positive number, got 0"):
        _plr(temperature=0)
    with pytest.raises(ConfigError, match="buffer_size must be a positive integer, got 2.5"):
        _plr(buffer_size=2.5)
    with pytest.raises(ConfigError, match="trains \\['dagger', 'dagger-plr'\\], got 'dagger-prl'"):
        load_config("smoke", "dagger-prl")
    with pytest.raises(ConfigError, match="racing/Circuit-v1 races one shipped track"):
        agents.get("dagger-plr", "racing/Circuit-v1").train("racing/Circuit-v1", 0, "smoke", tmp_path / "m")
    with pytest.raises(ConfigError, match="track seed 5 is not in this env's track_seeds='train'"):
        race = racing.vec_env(num_races=1, shared_space=False, **race_kwargs(V2)).races[0]
        race.track_sampler = lambda: 5  # a held-out track
        race.reset(seed=0)


def test_dagger_plr_trains_through_the_registry_with_its_curriculum(tmp_path):
    import yaml

    out = tmp_path / "dagger-plr_s0"
    agents.get("dagger-plr", V2).train(V2, 0, "smoke", out)
    config = yaml.safe_load((out / "config.yaml").read_text())
    assert config["agent"] == "dagger-plr" and config["config"]["curriculum"] == "plr"
    rows = list(csv.DictReader((out / "training_curve.csv").open()))
    assert {"races", "unfinished", "buffer", "replay_share"} <= set(rows[0])
    assert [int(r["samples"]) for r in rows] == [load_config("smoke").steps_per_round] * len(rows)
    assert agents.make("dagger-plr", "racing/Circuit-v1", model_dir=out, seed=0).predict(np.zeros(44))[0].shape == (2,)


def test_the_curriculum_suite_compares_uniform_and_plr_on_one_seed_of_the_100_held_out_races():
    from pathlib import Path

    from benchmarks.runner.suites import load_suite

    suite = load_suite(str(Path(__file__).resolve().parents[2] / "racing/suites/curriculum.yaml"))
    cells = [(c.env_id, c.agent, c.seed, c.budget, c.episodes) for c in suite.cells()]
    assert cells == [(V2, a, 0, "general", 100) for a in ("heuristic", "dagger", "dagger-plr")]
    (entry,) = suite.envs
    assert dict(entry.env_kwargs) == {"opponents": "self", "laps": 5, "start_jitter": 0.5, "track_seeds": "heldout-100"}
    assert entry.models.endswith("docs/results/racing/models-general")
