"""Near-accident rollouts still match their pins (tests/nearaccident/data/pins.json, ``python -m nearaccident.pins``).

A few episodes of every pinned scripted agent and published seed-0 model per env ID; the full
check (200 episodes per scripted agent, 20 per model) is ``python -m nearaccident.pins check``.
"""

import pytest

from nearaccident import pins

PINNED = pins._load()
SCRIPTED = [(env, name) for env, agents in sorted(PINNED["scripted"].items()) for name in sorted(agents)]
MODELS = [(env, name) for env, agents in sorted(PINNED["models"].items()) for name in sorted(agents)]


def _suite_agents(env_id):
    """The scripted agents of ``env_id`` that the package registers (not those a test helper adds to the process)."""
    from benchmarks import agents

    def module(name):
        factory = agents.get(name, env_id).factory
        return getattr(factory, "func", factory).__module__  # a functools.partial names its function's

    return {n for n in pins.scripted_agents(env_id) if module(n).startswith(("nearaccident", "benchmarks"))}


def test_every_env_and_scripted_agent_is_pinned():
    assert set(PINNED["scripted"]) == set(pins.env_ids())
    for env_id in pins.env_ids():
        assert set(PINNED["scripted"][env_id]) == _suite_agents(env_id), env_id
        assert set(PINNED["models"].get(env_id, {})) == set(pins.published_models(env_id)), env_id


@pytest.mark.parametrize(("env_id", "name"), SCRIPTED)
def test_scripted_rollouts_match_their_pins(env_id, name):
    digests = pins.digests_of(env_id, name, 2, learned=False)
    assert pins.compare(PINNED["scripted"][env_id][name], digests) is None


@pytest.mark.parametrize(("env_id", "name"), MODELS)
def test_published_model_rollouts_match_their_pins(env_id, name):
    digests = pins.digests_of(env_id, name, 1, learned=True)
    assert pins.compare(PINNED["models"][env_id][name], digests) is None


def test_a_different_episode_fails_its_pin():
    stored = pins.pin(["a" * 64, "b" * 64, "c" * 64])
    assert pins.compare(stored, ["a" * 64, "b" * 64, "c" * 64]) is None
    assert pins.compare(stored, ["a" * 64, "x" * 64]) == "episode 1 differs"
    assert pins.compare(stored, ["a" * 64, "b" * 64, "x" * 64]) == "digest over all episodes differs"
