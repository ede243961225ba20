"""The shipped suites stay valid: every env and agent they name is registered."""

import fnmatch

import pytest

from benchmarks import agents, envs
from benchmarks.errors import ConfigError
from benchmarks.runner.suites import load_suite, parse_suite, suite_names

MIN_STANDARD_SEEDS = {"nearaccident/*": 5, "racing/*": 3}


def test_builtin_suites_exist():
    assert {"smoke", "quick", "standard", "paper"} <= set(suite_names())


@pytest.mark.parametrize("name", ["smoke", "quick", "standard", "paper"])
def test_every_env_and_agent_of_a_suite_is_registered(name):
    suite = load_suite(name)
    known_envs = set(envs.env_ids())
    for entry in suite.envs:
        assert entry.env_id in known_envs, f"suite {name}: env {entry.env_id} is not registered"
        served = set(agents.available(entry.env_id))
        for a in entry.agents:
            assert a.name in served, f"suite {name}: agent {a.name} is not registered for {entry.env_id}"


def test_smoke_and_quick_cover_every_registered_env():
    for name in ("smoke", "quick", "standard"):
        assert set(load_suite(name).env_ids()) == set(envs.env_ids()), name


def test_standard_has_enough_seeds():
    for entry in load_suite("standard").envs:
        for pattern, minimum in MIN_STANDARD_SEEDS.items():
            if fnmatch.fnmatchcase(entry.env_id, pattern):
                assert len(entry.seeds) >= minimum, entry.env_id


BASE = {"budget": "smoke", "seeds": 2, "episodes": 3, "envs": {"nearaccident/Intersection-v0": {"agents": ["coast"]}}}


def test_adding_an_agent_is_one_line_and_cells_are_ordered():
    data = {
        **BASE,
        "envs": {"nearaccident/Intersection-v0": {"agents": ["coast", {"name": "random", "budget": "quick"}]}},
    }
    cells = parse_suite(data).cells()
    assert [(c.agent, c.seed, c.budget) for c in cells] == [
        ("coast", 0, "smoke"),
        ("coast", 1, "smoke"),
        ("random", 0, "quick"),
        ("random", 1, "quick"),
    ]
    assert cells[0].id == "nearaccident-Intersection-v0__coast__0"
    assert cells[0].episodes == 3


def test_cli_overrides_and_unknown_names():
    suite = parse_suite(BASE)
    cells = suite.cells(agents=["full-throttle"], seeds=3, episodes=7)
    assert [(c.agent, c.seed, c.episodes) for c in cells] == [("full-throttle", s, 7) for s in range(3)]
    with pytest.raises(ConfigError, match="no-such-agent"):
        suite.cells(agents=["no-such-agent"])
    with pytest.raises(ConfigError, match="--agents"):
        suite.cells(envs=["other/Env-v0"])


@pytest.mark.parametrize(
    "change, match",
    [
        ({"episodez": 3}, "episodez"),
        ({"budget": "huge"}, "budget"),
        ({"seeds": 0}, "seeds"),
        ({"envs": {"nearaccident/Intersection-v0": {"agents": ["coast"], "seed": 1}}}, "'seed'"),
        ({"envs": {"nearaccident/Intersection-v0": {"agents": []}}}, "agents"),
    ],
)
def test_bad_suites_name_the_key(change, match):
    with pytest.raises(ConfigError, match=match):
        parse_suite({**BASE, **change})


def _no_train_suite(models, train=False):
    return parse_suite(
        {
            "budget": "smoke",
            "seeds": 2,
            "episodes": 1,
            "train": train,
            "envs": {"nearaccident/Intersection-v0": {"models": str(models), "agents": ["coast", "ppo"]}},
        }
    )


def test_train_false_refuses_a_learned_cell_without_its_model(tmp_path):
    (tmp_path / "ppo_s0").mkdir()
    with pytest.raises(ConfigError, match=r"train: false.*ppo_s1.*publish"):
        _no_train_suite(tmp_path).cells()
    assert len(_no_train_suite(tmp_path).cells(seeds=1)) == 2  # coast is scripted, ppo_s0 is published
    assert len(_no_train_suite(tmp_path, train=True).cells()) == 4  # train: true trains ppo_s1
    (tmp_path / "ppo_s1").mkdir()
    assert [c.agent for c in _no_train_suite(tmp_path).cells()] == ["coast", "coast", "ppo", "ppo"]


def test_train_must_be_a_bool_and_quick_never_trains():
    with pytest.raises(ConfigError, match="train must be true or false"):
        _no_train_suite("x", train="no")
    quick = load_suite("quick")
    assert all(not e.train for e in quick.envs)
    quick.cells()  # every learned cell of the main job has its published model
