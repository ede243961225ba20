"""The agent registry: registration, lookup by env, errors, and plugins."""

import numpy as np
import pytest

from benchmarks import agents
from benchmarks.errors import UnknownAgentError


class Echo:
    """Returns a fixed action."""

    def __init__(self, seed=0):
        self.seed = seed

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return np.array([0.25], dtype=np.float32), state


def test_register_and_make_passes_only_accepted_kwargs():
    agents.register("test-echo", Echo, envs="nearaccident/*", overwrite=True)
    agent = agents.make("test-echo", "nearaccident/Intersection-v0", seed=5)
    assert isinstance(agent, agents.Agent)
    assert agent.seed == 5
    assert "test-echo" in agents.available("nearaccident/Intersection-v0")
    assert "test-echo" not in agents.available("racing/Oval-v0")


def test_registration_is_idempotent_and_conflicts_are_errors():
    first = agents.register("test-idem", Echo, envs="x/*")
    assert agents.register("test-idem", Echo, envs="x/*") is first
    with pytest.raises(ValueError, match="already registered"):
        agents.register("test-idem", lambda: Echo(), envs="x/*")


def test_same_name_different_suites_resolve_separately():
    agents.register("test-shared", Echo, envs="a/*")
    agents.register("test-shared", lambda: Echo(seed=9), envs="b/*")
    assert agents.make("test-shared", "a/E-v0").seed == 0
    assert agents.make("test-shared", "b/E-v0").seed == 9


def test_unknown_agent_lists_the_known_ones():
    with pytest.raises(UnknownAgentError, match="coast"):
        agents.get("no-such-agent", "nearaccident/Intersection-v0")


def test_learned_agent_without_model_dir_says_how_to_train():
    agents.register("test-learned", Echo, envs="t/*", train=lambda **kw: None)
    with pytest.raises(ValueError, match="drivebench train"):
        agents.make("test-learned", "t/E-v0")


def test_builtin_scripted_agents_are_listed():
    names = agents.available("nearaccident/Intersection-v0")
    assert {"random", "coast", "full-throttle"} <= set(names)


def test_importing_the_core_imports_no_simulator():
    import subprocess
    import sys

    code = "import sys, benchmarks; from benchmarks import agents, evaluate; print('pymunk' in sys.modules or 'highway_env' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
