"""What defines the generalisation table: its cells are the protocol suite's, on tracks the models never trained on."""

from pathlib import Path

import pytest

from benchmarks.runner.suites import load_suite
from racing import generalisation as gen
from racing.catalogue import PROCEDURAL_ENV_ID
from racing.trackgen import HELDOUT_TRACK_SEEDS, TRAIN_TRACK_SEEDS

ROOT = Path(__file__).resolve().parents[2]
SUITE = str(ROOT / "racing/suites/protocol.yaml")


def test_every_cell_of_the_table_is_a_protocol_suite_entry_with_the_models_it_was_trained_for():
    entries = {e.env_id: e for e in load_suite(SUITE).envs}
    for (trained, _raced), env in gen.CELLS.items():
        if env is None:
            continue
        entry = entries[env]
        assert Path(entry.models).resolve() == (ROOT / gen.TRAINED_ON[trained][1]).resolve(), env
        assert {gen.REFERENCE, *gen.AGENTS} <= {a.name for a in entry.agents}, env
        kwargs = dict(entry.env_kwargs)
        assert (kwargs["opponents"], kwargs["laps"], kwargs["start_jitter"]) == ("self", 5, 0.5), env
        assert entry.episodes == 20 and len(entry.seeds) == 3


def test_the_procedural_models_race_only_held_out_tracks_and_shipped_ones_they_never_saw():
    (heldout,) = [e for e in load_suite(SUITE).envs if e.env_id == PROCEDURAL_ENV_ID]
    assert dict(heldout.env_kwargs)["track_seeds"] == "heldout"
    assert not set(HELDOUT_TRACK_SEEDS) & set(TRAIN_TRACK_SEEDS)
    assert gen.TRAINED_ON["procedural-v1"][0] == PROCEDURAL_ENV_ID
    assert {env for (t, _), env in gen.CELLS.items() if t == "procedural-v1"} == {
        PROCEDURAL_ENV_ID,
        "racing/Oval-v1",
        "racing/Circuit-v1",
    }
    assert set(gen.RACED_ON) == {r for _, r in gen.CELLS}


@pytest.mark.parametrize("trained", list(gen.TRAINED_ON))
def test_each_model_set_is_published_where_the_table_says(trained):
    models = ROOT / gen.TRAINED_ON[trained][1]
    for agent in gen.AGENTS:
        for seed in (0, 1, 2):
            assert (models / f"{agent}_s{seed}" / "policy.json").is_file(), (trained, agent, seed)
