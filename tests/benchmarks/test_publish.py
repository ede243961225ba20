"""drivebench publish: inference-only copies, shared weights stored once by digest and verified on load."""

import json
import shutil

import numpy as np
import pytest

from benchmarks.cli import main
from benchmarks.errors import ConfigError, ModelFileError
from benchmarks.learners.modelio import load_model, save_model
from benchmarks.runner.cells import model_digest
from benchmarks.runner.publish import MAX_BYTES, publish


def _cell(run, env, agent, seed, net, extra=None):
    """A finished cell directory as the runner writes it, with a model sharing ``net``'s weights."""
    d = run / "cells" / f"{env.replace('/', '-')}__{agent}__{seed}"
    (d / "model").mkdir(parents=True)
    save_model(d / "model", "coil", {"w": net}, kind="coil", config={"width": int(net.size)})
    save_model(d / "model", "policy", {"p": np.full(8, seed, np.float32)}, kind="sb3-policy")
    (d / "model" / "expert_data.npz").write_bytes(b"arrays no agent reads")
    (d / "model" / "checkpoints").mkdir()
    (d / "model" / "checkpoints" / "step_100.json").write_text("{}")
    for name, data in (extra or {}).items():
        (d / "model" / name).write_bytes(data)
    meta = {"env_id": env, "agent": agent, "seed": seed, "budget": "smoke", "id": d.name, "model_digest": None}
    (d / "cell.json").write_text(json.dumps(meta))
    (d / "done").write_text("ok\n")
    return d


@pytest.fixture
def run(tmp_path):
    run = tmp_path / "run"
    net = np.arange(20_000, dtype=np.float32)  # 80 kB: large enough for the store
    for agent in ("coil-timid", "hrl"):
        _cell(run, "nearaccident/HiddenIntent-v0", agent, 0, net)
    _cell(run, "nearaccident/HiddenIntent-v0", "hrl", 1, net + 1)
    (run / "manifest.json").write_text(
        json.dumps({"invocations": [{"command": ["drivebench", "run"], "git": {"commit": "abc1234"}, "end": "now"}]})
    )
    return run


def test_shared_weights_are_stored_once_and_load_through_the_store(run, tmp_path):
    models = tmp_path / "models"
    done = publish(run, ["coil-timid", "hrl"], models)
    assert sorted(p.name for p in done) == ["coil-timid_s0", "hrl_s0", "hrl_s1"]
    assert len(list((models / "blobs").iterdir())) == 2  # seed 0's net once, seed 1's once
    for name in ("coil-timid_s0", "hrl_s0"):
        files = sorted(p.name for p in (models / name).iterdir())
        assert files == ["coil.json", "policy.json", "policy.safetensors", "provenance.json"]  # small weights stay
        loaded = load_model(models / name, "coil", kind="coil")
        np.testing.assert_array_equal(loaded.tensors["w"].numpy(), np.arange(20_000, dtype=np.float32))
    prov = json.loads((models / "hrl_s1" / "provenance.json").read_text())
    assert prov["cell"] == "nearaccident-HiddenIntent-v0__hrl__1" and prov["commit"] == "abc1234"
    assert list(prov["shared"]) == ["coil.safetensors"] and prov["shared"]["coil.safetensors"].startswith("blobs/")
    assert model_digest(models / "hrl_s0") != model_digest(models / "coil-timid_s0")


def test_a_tampered_store_entry_is_refused_on_load(run, tmp_path):
    models = tmp_path / "models"
    publish(run, ["hrl"], models)
    blob = next((models / "blobs").iterdir())
    data = bytearray(blob.read_bytes())
    data[-1] ^= 0xFF
    blob.write_bytes(bytes(data))
    with pytest.raises(ModelFileError, match="checksum"):
        load_model(models / "hrl_s0", "coil")


def test_a_model_copied_without_its_store_names_both_places(run, tmp_path):
    publish(run, ["hrl"], tmp_path / "models")
    shutil.copytree(tmp_path / "models" / "hrl_s0", tmp_path / "elsewhere" / "hrl_s0")
    with pytest.raises(ModelFileError, match="blobs"):
        load_model(tmp_path / "elsewhere" / "hrl_s0", "coil")


def test_unknown_agents_big_models_and_ambiguous_envs_are_refused(run, tmp_path):
    with pytest.raises(ConfigError, match="'bc'"):
        publish(run, ["hrl", "bc"], tmp_path / "models")
    _cell(run, "nearaccident/Merge-v0", "hrl", 0, np.zeros(10, np.float32))
    with pytest.raises(ConfigError, match="--envs"):
        publish(run, ["hrl"], tmp_path / "models")
    assert [p.name for p in publish(run, ["hrl"], tmp_path / "m2", envs=["nearaccident/Merge-v0"])] == ["hrl_s0"]
    _cell(run, "nearaccident/CrossTraffic-v0", "bc", 0, np.zeros(10, np.float32), {"big.csv": b"x" * MAX_BYTES})
    with pytest.raises(ConfigError, match="1 MB"):
        publish(run, ["bc"], tmp_path / "models")
    assert not (tmp_path / "models" / "bc_s0").exists()


def test_the_cli_verb_publishes_and_exits_2_on_a_bad_run_dir(run, tmp_path, capsys):
    assert main(["publish", str(run), "--agents", "hrl", "--to", str(tmp_path / "models")]) == 0
    assert "published" in capsys.readouterr().out
    assert main(["publish", str(tmp_path / "nothing"), "--agents", "hrl", "--to", str(tmp_path / "m")]) == 2
    assert "no cells/" in capsys.readouterr().err


def test_the_runners_copy_of_a_published_model_brings_its_shared_weights(run, tmp_path):
    from benchmarks.runner.publish import copy_model

    publish(run, ["hrl"], tmp_path / "models")
    copy_model(tmp_path / "models" / "hrl_s0", tmp_path / "cell" / "model")
    assert (tmp_path / "cell" / "model" / "coil.safetensors").is_file()
    np.testing.assert_array_equal(
        load_model(tmp_path / "cell" / "model", "coil").tensors["w"].numpy(), np.arange(20_000)
    )


def test_an_sb3_policy_with_critics_is_published_as_its_inference_copy(tmp_path):
    """A SAC policy saved with its critics (a racing dagger / residual-sac cell) publishes without them and acts the same."""
    import gymnasium as gym

    from benchmarks.learners.sb3 import load_policy, make_model, save_policy
    from benchmarks.runner.publish import publish_model

    env = gym.make("Pendulum-v1")
    config = {"net_arch": [16, 16], "activation": "relu"}
    model = make_model("SAC", env, config, seed=0, learning_starts=0)
    save_policy(tmp_path / "cell", model, config)
    assert any(k.startswith("policy.critic") for k in load_model(tmp_path / "cell", "policy").tensors)
    published = publish_model(tmp_path / "cell", tmp_path / "models", "sac_s0", {"agent": "sac"})
    kept = load_model(published.path, "policy")
    assert kept.config["inference_only"] is True
    assert not any(k.startswith("policy.critic") for k in kept.tensors)
    obs = np.stack([env.observation_space.sample() for _ in range(8)])
    full, small = load_policy(tmp_path / "cell"), load_policy(published.path)
    assert np.array_equal(full.predict(obs, deterministic=True)[0], small.predict(obs, deterministic=True)[0])
    assert (tmp_path / "cell" / "policy.json").is_file()  # the cell itself is left as it was
