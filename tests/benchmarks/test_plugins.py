"""Suites announce themselves: entry points, in-process registration, lazy discovery, errors."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

from benchmarks import plugins
from benchmarks.errors import ConfigError, UnknownSuiteError
from benchmarks.io import read_csv

ROOT = Path(__file__).resolve().parents[2]


def test_the_built_in_suites_come_from_their_entry_points():
    from importlib import metadata

    declared = {ep.name: ep.value for ep in metadata.entry_points(group=plugins.ENTRY_POINT_GROUP)}
    assert declared == {"nearaccident": "nearaccident.suite:SUITE", "racing": "racing.suite:SUITE"}
    names = [s.name for s in plugins.suites()]
    assert {"nearaccident", "racing"} <= set(names)
    assert plugins.suite_for("racing/Oval-v0").name == "racing"
    assert plugins.suite_for("nearaccident/Intersection-v0").metrics.headline[0] == "success_rate"
    assert plugins.suite_for("elsewhere/Env-v0") is None and plugins.metrics_for("elsewhere/Env-v0") is None


def test_importing_benchmarks_and_building_the_cli_stay_light():
    """`import benchmarks` loads no suite; the CLI loads only the suites' light suite.py and perf."""
    code = (
        "import sys, benchmarks, benchmarks.cli\n"
        "loaded = lambda: sorted({m.split('.')[0] for m in sys.modules} & {'nearaccident', 'racing'})\n"
        "print(loaded())\n"
        "benchmarks.cli.build_parser()\n"
        "print(loaded(), [m for m in ('pymunk', 'highway_env', 'torch', 'numba', 'racing.agents', 'nearaccident.agents') if m in sys.modules])\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT)
    assert out.stdout.splitlines() == ["[]", "['nearaccident', 'racing'] []"]


def test_unknown_suite_lists_the_known_ones():
    with pytest.raises(UnknownSuiteError, match="nearaccident, racing"):
        plugins.get_suite("no-such-suite")


def test_registration_is_idempotent_and_conflicts_are_errors():
    suite = plugins.Suite(name="test-conflict", env_prefix="test-conflict")
    try:
        assert plugins.register_suite(suite) is suite
        assert plugins.register_suite(plugins.Suite(name="test-conflict", env_prefix="test-conflict")) is suite
        with pytest.raises(ConfigError, match="already registered"):
            plugins.register_suite(plugins.Suite(name="test-conflict", env_prefix="other", description="x"))
        with pytest.raises(ConfigError, match="both claim the env prefix 'racing'"):
            plugins.register_suite(plugins.Suite(name="test-racing-too", env_prefix="racing"))
        with pytest.raises(ConfigError, match="needs a benchmarks.plugins.Suite"):
            plugins.register_suite({"name": "x"})
    finally:
        plugins.unregister_suite("test-conflict")


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"name": "Bad Name", "env_prefix": "x"}, "lower case"),
        ({"name": "x", "env_prefix": "x/y"}, "env_prefix"),
        ({"name": "x", "env_prefix": "x", "agents_module": ""}, "agents_module"),
        ({"name": "x", "env_prefix": "x", "metrics": {"success_rate": "rate"}}, "MetricSpec"),
    ],
)
def test_bad_suites_are_typed_errors(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        plugins.Suite(**kwargs)


def test_a_perf_without_measure_is_refused():
    with pytest.raises(ConfigError, match="lacks add_arguments and measure"):
        plugins.Suite(name="x", env_prefix="x", perf=object()).load_perf()


def test_a_broken_entry_point_names_itself(monkeypatch):
    from importlib import metadata

    broken = metadata.EntryPoint(name="ghost", value="no_such_package.suite:SUITE", group=plugins.ENTRY_POINT_GROUP)
    wrong = metadata.EntryPoint(name="wrong", value="benchmarks.errors:ConfigError", group=plugins.ENTRY_POINT_GROUP)
    for entry_point, match in (
        (broken, "ghost = 'no_such_package.suite:SUITE'.*failed to load"),
        (wrong, "must name a"),
    ):
        monkeypatch.setattr(plugins.metadata, "entry_points", lambda group, ep=entry_point: [ep])
        monkeypatch.setattr(plugins, "_discovered", False)
        with pytest.raises(ConfigError, match=match):
            plugins.suites()


def python_blocks(page: Path) -> list[str]:
    return re.findall(r"```python\n(.*?)```", page.read_text(), flags=re.S)


def test_adding_a_suite_example_runs(tmp_path, monkeypatch, capsys):
    """docs/adding-a-suite.md, block by block: the third-party suite is listed, evaluated, swept, timed."""
    import json

    import gymnasium as gym

    from benchmarks.agents import _REGISTRY

    blocks = python_blocks(ROOT / "docs" / "adding-a-suite.md")
    assert len(blocks) == 4
    monkeypatch.chdir(tmp_path)
    namespace: dict = {"__name__": "docs_suite_example"}
    try:
        for block in blocks:
            exec(compile(block, "adding-a-suite.md", "exec"), namespace)
    finally:
        plugins.unregister_suite("corridor")
        for name in ("stride", "amble"):
            _REGISTRY.pop(name, None)
        gym.registry.pop("corridor/Walk-v0", None)
    printed = capsys.readouterr().out
    listing = printed.split("Agents:")[0]
    assert re.search(r"corridor\s+corridor/\*\s+walk down a corridor", listing)
    assert "corridor/Walk-v0" in listing
    assert "amble on corridor/Walk-v0 (seed 0, 3 episodes)" in printed

    runs = {(r["agent"], r["seed"]): r for r in read_csv(tmp_path / "runs" / "corridor" / "runs.csv")}
    assert len(runs) == 6 and all(r["status"] == "ok" for r in runs.values())
    assert list(runs[("stride", "0")])[8:] == ["goal_rate", "pit_rate", "mean_time_s", "mean_return"]
    # Hand-computed from the env: full speed covers 0.5 m a step, so from x0 in [-1, 1]
    # it reaches 10 m in ceil((10 - x0) / 0.5) steps, 18 to 22; a fifth of the speed
    # needs 90 to 110 steps, so it often times out at 100.
    for seed in ("0", "1"):
        assert float(runs[("stride", seed)]["goal_rate"]) == 1.0
        assert 9.0 <= float(runs[("stride", seed)]["mean_time_s"]) <= 11.0
        assert float(runs[("amble", seed)]["mean_time_s"]) >= 45.0
    plots = tmp_path / "runs" / "corridor" / "plots"
    assert {p.name for p in plots.iterdir()} >= {"corridor-Walk-v0__goal_rate.png", "corridor-Walk-v0__mean_time_s.png"}

    doc = json.loads((tmp_path / "runs" / "corridor-perf.json").read_text())
    assert doc["suite"] == "corridor" and [r["name"] for r in doc["rows"]] == ["wrapped", "bare"]
    assert doc["ratios"][0]["numerator"] == "wrapped" and len(doc["ratios"][0]["per_repeat"]) == 3
    assert "corridor" not in [s.name for s in plugins.suites()]
