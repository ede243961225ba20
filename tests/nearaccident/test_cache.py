"""Shared training artefacts are built once, are the same as built alone, and survive races and kills."""

import json
import multiprocessing as mp
import time
from pathlib import Path

import pytest

from benchmarks.errors import ConfigError
from nearaccident import cache as cache_mod
from nearaccident.cache import ArtefactCache, resolve
from nearaccident.training import train_agent
from tests.nearaccident import reference

RECORDS = json.loads((Path(__file__).parent / "data" / "reference_records.json").read_text())
RECORDED = RECORDS["smoke_models"]


def _entries(root, kind):
    return (
        sorted(p.name for p in (root / kind).iterdir() if p.is_dir() and (p / "done").is_file())
        if (root / kind).is_dir()
        else []
    )


def test_cells_of_one_seed_share_data_and_coil_and_stay_bit_identical(tmp_path):
    """coil-timid builds the data and CoIL, hrl-1 reuses both, bc reuses the data: weights as recorded before the cache."""
    root = tmp_path / "cache"
    timings = {}
    for agent in ("coil-timid", "hrl-1", "bc"):
        out = tmp_path / agent
        timings[agent] = train_agent(agent, reference.ENV, RECORDED["seed"], RECORDED["budget"], out, cache_dir=root)
        assert reference.model_hashes(out) in reference.recorded_smoke_variants(RECORDS, agent), agent
        assert (out / "expert_data.npz").is_file()  # the model directory is complete as before
    assert len(_entries(root, "expert_data")) == 1
    assert len(_entries(root, "coil")) == 1
    assert len(_entries(root, "bc")) == 1
    assert timings["coil-timid"]["expert_data_cache"].startswith("built")
    assert timings["coil-timid"]["coil_cache"].startswith("built")
    assert timings["hrl-1"]["expert_data_cache"].startswith("reused")
    assert timings["hrl-1"]["coil_cache"].startswith("reused")
    assert timings["bc"]["expert_data_cache"].startswith("reused")
    assert timings["bc"]["bc_cache"].startswith("built")
    # Another seed is another artefact.
    train_agent(
        "coil-timid", reference.ENV, RECORDED["seed"] + 1, RECORDED["budget"], tmp_path / "other", cache_dir=root
    )
    assert len(_entries(root, "expert_data")) == 2


def _build_slowly(root, log, key):
    def build(d):
        with open(log, "a") as f:
            f.write("build\n")
        time.sleep(0.5)
        (d / "artefact.txt").write_text(key)

    entry = ArtefactCache(root).entry("demo", {"k": key}, build)
    return str(entry.path), (entry.path / "artefact.txt").read_text()


def _race_worker(root, log, key, results):
    results.put(_build_slowly(root, log, key))


def test_two_processes_racing_for_an_entry_build_it_once(tmp_path):
    ctx = mp.get_context("fork")
    results = ctx.Queue()
    log = tmp_path / "builds.log"
    procs = [ctx.Process(target=_race_worker, args=(tmp_path / "c", log, "x", results)) for _ in range(2)]
    for p in procs:
        p.start()
    got = [results.get(timeout=60) for _ in procs]
    for p in procs:
        p.join(timeout=60)
        assert p.exitcode == 0
    assert got[0] == got[1] and got[0][1] == "x"
    assert log.read_text().count("build") == 1
    assert [p.name for p in (tmp_path / "c" / "demo").iterdir() if p.is_dir()] == [Path(got[0][0]).name]  # no debris


def test_a_build_that_dies_leaves_nothing_and_is_rebuilt(tmp_path):
    c = ArtefactCache(tmp_path)

    def fail(d):
        (d / "half.txt").write_text("half")
        raise KeyboardInterrupt  # a kill in the middle of building

    with pytest.raises(KeyboardInterrupt):
        c.entry("demo", {"k": 1}, fail)
    assert not [p for p in (tmp_path / "demo").iterdir() if p.is_dir()]
    entry = c.entry("demo", {"k": 1}, lambda d: (d / "full.txt").write_text("full"))
    assert entry.built and (entry.path / "full.txt").read_text() == "full"
    again = c.entry("demo", {"k": 1}, lambda d: pytest.fail("an existing entry must not be rebuilt"))
    assert not again.built and again.path == entry.path
    assert json.loads((entry.path / "key.json").read_text())["k"] == 1


def test_the_key_covers_every_input():
    base = {"env_config": {"throttle_accel": 5.0}, "seed": 0, "code": {"m": "a"}}
    keys = {cache_mod.key_of(base)}
    for change in ({"env_config": {"throttle_accel": 3.0}}, {"seed": 1}, {"code": {"m": "b"}}):
        keys.add(cache_mod.key_of({**base, **change}))
    assert len(keys) == 4
    assert cache_mod.key_of(dict(reversed(list(base.items())))) == cache_mod.key_of(base)  # order-free


def test_cache_root_from_the_environment(monkeypatch, tmp_path):
    monkeypatch.setenv(cache_mod.ENV_VAR, "off")
    assert resolve(None) is None
    monkeypatch.setenv(cache_mod.ENV_VAR, str(tmp_path))
    assert resolve(None).root == tmp_path
    assert resolve(False) is None
    assert resolve(tmp_path / "x").root == tmp_path / "x"
    monkeypatch.setenv(cache_mod.ENV_VAR, " ")
    with pytest.raises(ConfigError, match=cache_mod.ENV_VAR):
        resolve(None)


def test_data_keys_hash_the_scenario_file_and_the_code_that_simulates_it():
    from nearaccident import data

    seed = data.data_key("nearaccident/Intersection-v0", 0, data.DataConfig())
    family = data.data_key("nearaccident/HiddenIntent-v0", 0, data.FamilyDataConfig())
    assert "nearaccident.env" in seed["code"] and "nearaccident.data" in seed["code"]
    assert not [m for m in seed["code"] if m.startswith("nearaccident.family")]  # the family's code is not the seed's
    assert {"nearaccident.family.env", "nearaccident.family.routes", "nearaccident.family.experts"} <= set(
        family["code"]
    )
    assert not {"nearaccident.training", "nearaccident.coil", "nearaccident.cache"} & (
        set(seed["code"]) | set(family["code"])
    )
    assert len(family["scenario_file"]) == 64 and "scenario_file" not in seed
