"""racing.experiments: parallel resumable training, cached protocol rows, the tables."""

import json

import pytest

from racing import experiments, protocol


@pytest.fixture(scope="module")
def models(tmp_path_factory):
    root = tmp_path_factory.mktemp("models")
    experiments.train_missing(["sac", "ppo"], [0], "smoke", root, workers=2)  # two worker processes
    return root


def test_train_missing_trains_each_model_once(models, capsys):
    for agent in ("sac", "ppo"):
        assert (experiments.model_dir(models, agent, 0) / "policy.safetensors").is_file()
    experiments.train_missing(["sac", "ppo"], [0], "smoke", models, workers=2)
    assert "training" not in capsys.readouterr().out  # nothing left to train


def test_protocol_rows_are_cached_beside_the_model_and_reused(models, monkeypatch):
    first = experiments.evaluate_all(["sac"], [0], models, races=1, laps=1, max_steps=60)
    assert {r["track"] for r in first} == {"oval", "circuit"} and len(first) == 2
    assert (experiments.model_dir(models, "sac", 0) / "protocol_oval.json").is_file()

    def fail(*args, **kwargs):
        raise AssertionError("re-evaluated a cached model")

    monkeypatch.setattr(protocol, "evaluate", fail)
    again = experiments.evaluate_all(["sac"], [0], models, races=1, laps=1, max_steps=60)
    assert json.dumps(again, sort_keys=True) == json.dumps(first, sort_keys=True)  # NaN-safe equality
    with pytest.raises(AssertionError, match="re-evaluated"):  # other settings are not served from the cache
        experiments.evaluate_all(["sac"], [0], models, races=2, laps=1, max_steps=60)


def test_tables_and_ratio_from_seed_rows(models):
    rows = experiments.evaluate_all(["sac", "ppo"], [0], models, races=1, laps=1, max_steps=60)
    table = experiments.summary(experiments.per_seed(rows))
    assert {(r["track"], r["agent"]) for r in table} == {(t, a) for t in ("oval", "circuit") for a in ("sac", "ppo")}
    assert "### oval" in experiments.markdown(table)


def test_published_models_are_small_inference_only_copies_that_act_the_same(models, tmp_path):
    import numpy as np

    from benchmarks import agents

    written = experiments.publish(["sac", "ppo"], [0], models, tmp_path)
    assert len(written) == 2
    obs = np.random.default_rng(0).uniform(0, 1, (5, 44)).astype(np.float32)
    for agent in ("sac", "ppo"):
        dst = experiments.model_dir(tmp_path, agent, 0)
        assert (dst / "policy.safetensors").stat().st_size < experiments.PUBLISH_LIMIT
        assert (dst / "config.yaml").is_file()
        a = agents.make(agent, "racing/Oval-v0", model_dir=experiments.model_dir(models, agent, 0))
        b = agents.make(agent, "racing/Oval-v0", model_dir=dst)
        assert np.array_equal(a.predict(obs)[0], b.predict(obs)[0])


def test_curve_phases_split_each_training_curve(tmp_path):
    from benchmarks.io import write_csv

    rows = [{"timesteps": t, "mean_return": float(t), "mean_laps": t / 100} for t in range(10, 101, 10)]
    rows.insert(3, {"timesteps": 35, "mean_return": float("nan"), "mean_laps": float("nan")})  # no episode ended
    write_csv(experiments.model_dir(tmp_path, "sac", 0) / "training_curve.csv", rows)
    (phases,) = experiments.curve_phases(["sac", "ppo"], [0], tmp_path)  # ppo has no curve: left out
    assert phases["agent"] == "sac" and phases["timesteps"] == 100
    assert phases["early_return"] == 20.0  # t = 10, 20, 30 (<= 100/3)
    assert phases["late_return"] == 90.0 and phases["late_laps"] == 0.9  # t = 80, 90, 100


def test_training_table_reads_times_and_the_kept_checkpoint(models, tmp_path):
    import shutil

    (sac, ppo) = experiments.training_table(["sac", "ppo", "sac-gail-0.1"], [0], models)  # no sac-gail run: left out
    timings = json.loads((experiments.model_dir(models, "sac", 0) / "timings.json").read_text())
    assert sac["agent"] == "sac" and sac["timesteps"] == timings["timesteps"]
    assert (
        sac["learn_min"] == round(timings["learn_s"] / 60, 2) and sac["selected_timesteps"] == sac["adopted_from"] == ""
    )
    selected = experiments.model_dir(tmp_path, "ppo", 0)
    shutil.copytree(experiments.model_dir(models, "ppo", 0), selected)
    doc = json.loads((selected / "timings.json").read_text())
    doc.update({"select_s": 90.0, "selected_timesteps": 200, "adopted_from": {"run": "runs/x/ppo_s0"}})
    (selected / "timings.json").write_text(json.dumps(doc))
    (row,) = experiments.training_table(["ppo"], [0], tmp_path)
    assert (row["select_min"], row["selected_timesteps"], row["adopted_from"]) == (1.5, 200, "runs/x/ppo_s0")
    (selected / "selection.json").write_text(json.dumps({"selected_timesteps": 200}))
    (published,) = experiments.publish(["ppo"], [0], tmp_path, tmp_path / "published")
    assert json.loads((published / "selection.json").read_text()) == {"selected_timesteps": 200}  # provenance travels
