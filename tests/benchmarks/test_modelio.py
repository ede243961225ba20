"""Weights-only model files: round trips, SB3 policies, and refusal of pickles and corrupt files."""

import json
import os
import pickle

import gymnasium as gym
import numpy as np
import pytest
import torch

from benchmarks.errors import ModelFileError
from benchmarks.learners import modelio, sb3


def test_round_trip_keeps_tensors_and_config(tmp_path):
    tensors = {"a": torch.arange(6, dtype=torch.float32).reshape(2, 3), "b": np.ones(4, dtype=np.int64)}
    modelio.save_model(tmp_path, "m", tensors, kind="test", config={"width": 3})
    loaded = modelio.load_model(tmp_path, "m", kind="test")
    assert torch.equal(loaded.tensors["a"], tensors["a"]) and loaded.tensors["b"].tolist() == [1, 1, 1, 1]
    assert loaded.config == {"width": 3}
    meta = json.loads((tmp_path / "m.json").read_text())
    assert meta["format"] == modelio.FORMAT and meta["format_version"] == modelio.FORMAT_VERSION
    with pytest.raises(ModelFileError, match="expected a 'other' model"):
        modelio.load_model(tmp_path, "m", kind="other")


def test_shared_tensors_are_stored_once_and_restored(tmp_path):
    shared = torch.randn(3, 3)
    modelio.save_model(tmp_path, "m", {"x.w": shared, "y.w": shared}, kind="t")
    loaded = modelio.load_model(tmp_path, "m")
    assert torch.equal(loaded.tensors["x.w"], loaded.tensors["y.w"])
    assert json.loads((tmp_path / "m.json").read_text())["aliases"] == {"y.w": "x.w"}


class _Payload:
    """Unpickling this creates a marker file: proof that code ran."""

    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return (os.makedirs, (self.marker,))


@pytest.mark.parametrize("writer", ["pickle", "torch.save"])
def test_pickle_payload_is_refused_without_being_executed(tmp_path, writer):
    modelio.save_model(tmp_path, "m", {"a": torch.zeros(2)}, kind="t")
    marker = tmp_path / "PWNED"
    payload = {"a": _Payload(str(marker))}
    weights = tmp_path / "m.safetensors"
    if writer == "pickle":
        weights.write_bytes(pickle.dumps(payload))
    else:
        torch.save(payload, weights)
    meta = json.loads((tmp_path / "m.json").read_text())
    # Even with a matching checksum (a deliberate attacker), nothing is unpickled.
    import hashlib

    meta["sha256"] = hashlib.sha256(weights.read_bytes()).hexdigest()
    (tmp_path / "m.json").write_text(json.dumps(meta))
    # Sanity: the payload really would run if unpickled.
    pickle.loads(pickle.dumps(_Payload(str(tmp_path / "control"))))
    assert (tmp_path / "control").exists()
    with pytest.raises(ModelFileError, match="pickle|zip"):
        modelio.load_model(tmp_path, "m")
    assert not marker.exists()


def test_corrupt_and_foreign_files_give_clear_errors(tmp_path):
    modelio.save_model(tmp_path, "m", {"a": torch.zeros(8)}, kind="t")
    weights = tmp_path / "m.safetensors"
    blob = bytearray(weights.read_bytes())
    blob[-1] ^= 0xFF
    weights.write_bytes(bytes(blob))
    with pytest.raises(ModelFileError, match="checksum"):
        modelio.load_model(tmp_path, "m")
    weights.write_bytes(b"\x00\x01")
    with pytest.raises(ModelFileError, match="not a safetensors file"):
        modelio.load_model(tmp_path, "m")
    (tmp_path / "m.json").write_text(json.dumps({"format": "keras"}))
    with pytest.raises(ModelFileError, match="format 'keras'"):
        modelio.load_model(tmp_path, "m")
    (tmp_path / "m.json").write_text("{not json")
    with pytest.raises(ModelFileError, match="JSON"):
        modelio.load_model(tmp_path, "m")
    with pytest.raises(ModelFileError, match="not found"):
        modelio.load_model(tmp_path, "nothing")


@pytest.mark.parametrize("algo", ["PPO", "SAC"])
def test_sb3_policy_with_vecnormalize_round_trip(tmp_path, algo):
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    torch.set_num_threads(1)
    venv = VecNormalize(DummyVecEnv([lambda: gym.make("Pendulum-v1")]), gamma=0.9)
    config = {
        "features_extractor": {"name": "shared_mlp", "kwargs": {"hidden": [16, 16]}},
        "share_features_extractor": algo == "PPO",
        "net_arch": {"pi": [8], "vf": [8], "qf": [8]},
    }
    if algo == "SAC":
        config["net_arch"] = {"pi": [8], "qf": [8]}
    kwargs = (
        {"n_steps": 64, "batch_size": 32, "n_epochs": 1} if algo == "PPO" else {"learning_starts": 32, "batch_size": 32}
    )
    model = sb3.make_model(algo, venv, config, seed=0, device="cpu", **kwargs)
    model.learn(128)
    sb3.save_policy(tmp_path, model, config, vec_normalize=venv, extra={"note": "x"})
    loaded = sb3.load_policy(tmp_path)
    assert loaded.algo == algo and loaded.config["extra"] == {"note": "x"}
    rng = np.random.default_rng(0)
    for _ in range(10):
        raw = rng.uniform(-1, 1, size=3).astype(np.float32)
        expected, _ = model.predict(venv.normalize_obs(raw), deterministic=True)
        got, _ = loaded.predict(raw, deterministic=True)
        np.testing.assert_allclose(got, expected, atol=1e-6)
        assert got.shape == (1,)
    # A batch (the racing cars) acts as SB3 does, per row, out-of-range means clipped or squashed into the box.
    raw = rng.uniform(-3, 3, size=(4, 3)).astype(np.float32)
    expected, _ = model.predict(venv.normalize_obs(raw), deterministic=True)
    got, _ = loaded.predict(raw, deterministic=True)
    assert got.shape == (4, 1) and np.all(np.abs(got) <= 2.0)
    np.testing.assert_allclose(got, expected, atol=1e-6)
    # The inference-only copy drops critics / value heads and acts identically.
    sb3.export_inference(tmp_path, tmp_path / "small")
    small = sb3.load_policy(tmp_path / "small")
    assert small.config["inference_only"] is True
    assert (tmp_path / "small" / "policy.safetensors").stat().st_size < 0.8 * (
        tmp_path / "policy.safetensors"
    ).stat().st_size
    for _ in range(10):
        raw = rng.uniform(-1, 1, size=3).astype(np.float32)
        np.testing.assert_array_equal(small.predict(raw)[0], loaded.predict(raw)[0])
    # ... but a copy missing a parameter acting needs is refused.
    kept = modelio.load_model(tmp_path / "small", "policy", kind=sb3.KIND)
    actor_key = next(k for k in kept.tensors if k.startswith(("policy.actor.", "policy.action_net.")))
    tensors = {k: v for k, v in kept.tensors.items() if k != actor_key}
    modelio.save_model(tmp_path / "broken", "policy", tensors, kind=sb3.KIND, config=kept.config)
    with pytest.raises(ModelFileError, match="missing"):
        sb3.load_policy(tmp_path / "broken")


def test_sb3_zip_is_refused(tmp_path):
    from stable_baselines3 import PPO

    model = PPO("MlpPolicy", "CartPole-v1", n_steps=64, batch_size=32, device="cpu")
    model.save(tmp_path / "sb3")
    modelio.save_model(tmp_path, "policy", {"a": torch.zeros(1)}, kind=sb3.KIND)
    (tmp_path / "policy.safetensors").write_bytes((tmp_path / "sb3.zip").read_bytes())
    with pytest.raises(ModelFileError, match="zip"):
        sb3.load_policy(tmp_path)


def test_edited_metadata_is_refused_by_its_checksum(tmp_path):
    modelio.save_model(tmp_path, "m", {"a": torch.zeros(2)}, kind="t", config={"net_arch": [8, 8]})
    meta_path = tmp_path / "m.json"
    meta = json.loads(meta_path.read_text())
    assert meta["format_version"] == 2 and meta["meta_sha256"] == modelio.meta_checksum(meta)
    meta["config"]["net_arch"] = [200000, 200000]
    meta_path.write_text(json.dumps(meta))
    with pytest.raises(ModelFileError, match="meta_sha256"):
        modelio.load_model(tmp_path, "m")


def test_version_1_files_load_and_upgrade(tmp_path):
    modelio.save_model(tmp_path, "m", {"a": torch.ones(3)}, kind="t", config={"w": 1})
    meta_path = tmp_path / "m.json"
    meta = json.loads(meta_path.read_text())
    del meta["meta_sha256"]
    meta["format_version"] = 1
    meta_path.write_text(json.dumps(meta))
    assert modelio.load_model(tmp_path, "m").config == {"w": 1}  # version 1: no metadata checksum to check
    assert modelio.main(["upgrade", str(tmp_path)]) == 0
    upgraded = json.loads(meta_path.read_text())
    assert upgraded["format_version"] == 2 and upgraded["meta_sha256"] == modelio.meta_checksum(upgraded)
    assert torch.equal(modelio.load_model(tmp_path, "m").tensors["a"], torch.ones(3))
    meta["format_version"] = 7
    meta_path.write_text(json.dumps(meta))
    with pytest.raises(ModelFileError, match="format_version 7"):
        modelio.load_model(tmp_path, "m")


def test_meta_shapes_cost_nothing_and_mismatches_are_named():
    big = modelio.meta_state_shapes(lambda: torch.nn.Linear(200_000, 200_000))  # 160 GB if allocated
    assert big == {"weight": (200_000, 200_000), "bias": (200_000,)}
    stored = {"weight": torch.zeros(4, 3), "bias": torch.zeros(4)}
    modelio.check_state_shapes(modelio.meta_state_shapes(lambda: torch.nn.Linear(3, 4)), stored, source="f")
    with pytest.raises(ModelFileError, match=r"weight: config \[200000, 200000\] vs stored \[4, 3\]"):
        modelio.check_state_shapes(big, stored, source="f")
    with pytest.raises(ModelFileError, match="missing \\['bias'\\]"):
        modelio.check_state_shapes(big, {"weight": torch.zeros(200_000, 200_000, device="meta")}, source="f")
    with pytest.raises(ModelFileError, match="unexpected \\['extra'\\]"):
        modelio.check_state_shapes({"bias": (4,)}, {"bias": torch.zeros(4), "extra": torch.zeros(1)}, source="f")
    modelio.check_state_shapes(
        {"bias": (4,), "critic": (2,)}, {"bias": torch.zeros(4)}, source="f", may_be_missing=lambda k: k == "critic"
    )


@pytest.mark.parametrize("model", ["sac_s0", "ppo_s0"])
def test_config_that_disagrees_with_its_tensors_is_refused_before_building(tmp_path, model):
    """A published policy whose net_arch was edited to 200,000 x 200,000 (160 GB if built) is refused."""
    import shutil
    from pathlib import Path

    src = Path(__file__).resolve().parents[2] / "docs" / "results" / "racing" / "models" / model
    shutil.copytree(src, tmp_path / model)
    meta_path = tmp_path / model / "policy.json"
    meta = json.loads(meta_path.read_text())
    meta["config"]["policy_config"]["net_arch"] = [200000, 200000]
    meta_path.write_text(json.dumps(meta))
    with pytest.raises(ModelFileError, match="meta_sha256"):  # a hand edit breaks the metadata checksum
        sb3.load_policy(tmp_path / model)
    meta["meta_sha256"] = modelio.meta_checksum(meta)  # a deliberate edit, checksum recomputed
    meta_path.write_text(json.dumps(meta))
    with pytest.raises(ModelFileError, match=r"does not match the network its config describes.*200000"):
        sb3.load_policy(tmp_path / model)
    assert sb3.load_policy(src).algo in ("SAC", "PPO")  # the untouched model still loads


def test_the_same_model_saved_twice_gives_the_same_bytes(tmp_path):
    tensors = {"w": torch.arange(6.0).reshape(2, 3), "b": torch.ones(3)}
    files = set()
    for i in range(12):  # the safetensors writer's metadata order varied from save to save
        modelio.save_model(tmp_path / str(i), "m", tensors, kind="test", config={"n": 3})
        files.add((tmp_path / str(i) / "m.safetensors").read_bytes())
    assert len(files) == 1
    loaded = modelio.load_model(tmp_path / "0", "m", kind="test")
    assert torch.equal(loaded.tensors["w"], tensors["w"])
