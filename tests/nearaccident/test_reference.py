"""The seed scenario behaves as before the scripted agents read the env's config (see reference.py)."""

import json
from pathlib import Path

import pytest

from tests.nearaccident import reference

RECORDED = json.loads((Path(__file__).parent / "data" / "reference_records.json").read_text())


@pytest.mark.parametrize("name", reference.SCRIPTED)
def test_scripted_agents_replay_their_recorded_episodes(name):
    assert reference.scripted_records(name) == RECORDED["agents"][name]


def test_expert_data_is_bit_identical():
    assert reference.data_hashes() == RECORDED["data"]["sha256"]


@pytest.mark.parametrize("agent", reference.SMOKE["agents"])
def test_smoke_models_are_bit_identical(agent):
    """Trained from scratch, without the artefact cache (test_cache.py covers the cached path)."""
    hashes = reference.smoke_model_hashes(agent, cache_dir=False)
    variants = reference.recorded_smoke_variants(RECORDED, agent)
    assert len(variants) == 2 and hashes in variants, "the weights equal neither recorded machine's"
