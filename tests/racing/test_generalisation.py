"""What defines the generalisation table: its cells are the protocol suite's, on tracks the models never trained on."""

from pathlib import Path

import pytest

from benchmarks.runner.suites import load_suite
from racing import generalisation as gen
from racing.catalogue import PROCEDURAL_ENV_ID, PROCEDURAL_V2_ENV_ID
from racing.trackgen import HELDOUT_TRACK_SEEDS, LARGE_HELDOUT_TRACK_SEEDS, TRAIN_TRACK_SEEDS

ROOT = Path(__file__).resolve().parents[2]
SUITE = str(ROOT / "racing/suites/protocol.yaml")


PROTOCOL_RUNS = ROOT / "docs/results/racing/protocol/runs.csv"


def test_every_cell_of_the_table_is_a_protocol_suite_entry_with_the_models_it_was_trained_for():
    entries = {e.env_id: e for e in load_suite(SUITE).envs}
    for (trained, raced), env in gen.CELLS.items():
        if env is None:
            continue
        entry = entries[env]
        assert Path(entry.models).resolve() == (ROOT / gen.TRAINED_ON[trained][1]).resolve(), env
        assert {gen.REFERENCE, *gen.protocol_agents(trained, raced)} <= {a.name for a in entry.agents}, env
        kwargs = dict(entry.env_kwargs)
        assert (kwargs["opponents"], kwargs["laps"], kwargs["start_jitter"]) == ("self", 5, 0.5), env
        assert kwargs.get("track_seeds") == gen.TRACK_SEEDS.get(raced), env
        assert entry.episodes == (100 if raced == "heldout-100" else 20) and len(entry.seeds) == 3, env


def test_the_procedural_models_race_only_held_out_tracks_and_shipped_ones_they_never_saw():
    (heldout,) = [e for e in load_suite(SUITE).envs if e.env_id == PROCEDURAL_ENV_ID]
    assert dict(heldout.env_kwargs)["track_seeds"] == "heldout"
    assert not set(HELDOUT_TRACK_SEEDS) & set(TRAIN_TRACK_SEEDS)
    assert set(LARGE_HELDOUT_TRACK_SEEDS) <= set(HELDOUT_TRACK_SEEDS) and len(LARGE_HELDOUT_TRACK_SEEDS) == 100
    assert gen.TRAINED_ON["procedural-v1"][0] == PROCEDURAL_ENV_ID
    assert gen.TRAINED_ON["procedural-v2"][0] == PROCEDURAL_V2_ENV_ID
    for trained in ("procedural-v1", "procedural-v2"):
        assert {env for (t, _), env in gen.CELLS.items() if t == trained} == {
            PROCEDURAL_ENV_ID,
            PROCEDURAL_V2_ENV_ID,
            "racing/Oval-v1",
            "racing/Circuit-v1",
        }
    assert set(gen.RACED_ON) == {r for _, r in gen.CELLS} and set(gen.AGENTS) == set(gen.TRAINED_ON)
    assert gen.CURRICULUM == ("dagger", "dagger-plr") and set(gen.CURRICULUM) <= set(gen.AGENTS["procedural-v2"])
    assert "dagger-plr" not in gen.protocol_agents("procedural-v2", "heldout-100")  # its one seed: the curriculum suite
    assert gen.protocol_agents("procedural-v1", "heldout-100") == ("sac",)


@pytest.mark.parametrize("trained", list(gen.TRAINED_ON))
def test_each_model_set_is_published_where_the_table_says(trained):
    """The oval and procedural-v1 sets are all published; a procedural-v2 model once the protocol raced it."""
    import csv

    models = ROOT / gen.TRAINED_ON[trained][1]
    with PROTOCOL_RUNS.open(newline="") as f:
        raced = {(r["agent"], int(r["seed"])) for r in csv.DictReader(f) if r["status"] == "ok"}
    for agent in gen.AGENTS[trained]:
        for seed in (0, 1, 2):
            if trained != "procedural-v2" or (agent, seed) in raced:
                assert (models / f"{agent}_s{seed}" / "policy.json").is_file(), (trained, agent, seed)
