"""Expert data files and CoIL training."""

import json

import numpy as np
import pytest
import torch

from benchmarks.errors import ModelFileError
from benchmarks.evaluation import evaluate
from nearaccident import coil, data
from nearaccident.coil import CoILAgent, CoILConfig
from nearaccident.data import DataConfig
from nearaccident.experts import MODES

ENV = "nearaccident/Intersection-v0"


@pytest.fixture(scope="module")
def small_dataset():
    return data.collect(ENV, seed=2, config=DataConfig(episodes=30))


def test_dataset_is_balanced_versioned_and_split_by_episode(small_dataset, tmp_path):
    ds = small_dataset
    assert np.bincount(ds.arrays["episode_mode"], minlength=3).tolist() == [10, 10, 10]
    train, val = ds.split()
    train_eps, val_eps = set(ds.arrays["episode"][train]), set(ds.arrays["episode"][val])
    assert -1 in train_eps and -1 not in val_eps  # synthetic states only ever train
    train_eps.discard(-1)
    assert train_eps.isdisjoint(val_eps) and len(train_eps | val_eps) == 30
    assert len(val_eps) == 6  # 20 % of the episodes, 2 per mode
    assert sorted(ds.arrays["episode_mode"][sorted(val_eps)].tolist()) == [0, 0, 1, 1, 2, 2]
    # The label of each sample is its mode's column of actions_all.
    rows = np.arange(len(ds))
    assert np.array_equal(ds.arrays["actions_all"][rows, ds.arrays["mode"]], ds.arrays["action"])
    data.save(ds, tmp_path)
    meta = json.loads((tmp_path / "expert_data.json").read_text())
    assert meta["format"] == data.FORMAT and meta["format_version"] == data.FORMAT_VERSION
    assert meta["synthetic_samples"] == DataConfig().synthetic_states
    assert meta["seed"] == 2 and meta["samples"] == len(ds) and meta["env_config"]["crossing_pos"] == 50.0
    assert meta["code_version"].startswith("drivebench")
    back = data.load(tmp_path)
    for k, v in ds.arrays.items():
        assert np.array_equal(back.arrays[k], v), k


def test_dataset_with_pickled_arrays_is_refused(tmp_path, small_dataset):
    data.save(small_dataset, tmp_path)
    np.savez(tmp_path / "expert_data.npz", obs=np.array([object()], dtype=object))
    with pytest.raises(ModelFileError):
        data.load(tmp_path)


def test_same_seed_same_data():
    a = data.collect(ENV, seed=4, config=DataConfig(episodes=3))
    b = data.collect(ENV, seed=4, config=DataConfig(episodes=3))
    assert all(np.array_equal(a.arrays[k], b.arrays[k]) for k in a.arrays)


def test_coil_beats_a_constant_predictor(small_dataset):
    torch.manual_seed(0)
    net, history = coil.train(small_dataset, CoILConfig(max_epochs=20, patience=20), seed=0)
    assert len(history) == 20 and {"train_loss", "val_loss"} <= set(history[0])
    best = min(h["val_loss"] for h in history)
    assert best < 0.5 * history[0]["const_val_loss"]
    assert history[-1]["train_loss"] < history[0]["train_loss"]


def test_coil_save_load_evaluate_is_identical(small_dataset, tmp_path):
    net, _ = coil.train(small_dataset, CoILConfig(max_epochs=2), seed=1)
    x = torch.as_tensor(small_dataset.arrays["obs"][:50])
    policy = net.numpy_policy()
    with torch.no_grad():
        for m in range(len(MODES)):
            torch_out = net(x, torch.full((50,), m)).numpy()
            np.testing.assert_allclose([policy(o, m) for o in x.numpy()], torch_out, atol=1e-5)
    coil.save(tmp_path, net, CoILConfig())
    before = CoILAgent.__new__(CoILAgent)
    before.net, before.mode, before._policy = net, 2, policy
    after = CoILAgent(tmp_path, "aggressive")
    assert evaluate(ENV, before, 10, seed=7) == evaluate(ENV, after, 10, seed=7)


def test_bc_has_one_branch_and_no_mode(small_dataset, tmp_path):
    net, _ = coil.train(small_dataset, CoILConfig(max_epochs=1), seed=0, n_modes=1)
    coil.save(tmp_path, net, CoILConfig(), name="bc")
    agent = CoILAgent(tmp_path, None, name="bc")
    assert agent.net.n_modes == 1
    with pytest.raises(ModelFileError):
        CoILAgent(tmp_path, "aggressive", name="bc")
