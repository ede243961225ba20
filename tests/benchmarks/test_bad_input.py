"""Bad suites, model directories and CLI arguments end in one typed line (exit 2 on the CLI), never a traceback."""

import copy
import json
import math
import tempfile
from pathlib import Path

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from benchmarks import agents
from benchmarks.cli import main
from benchmarks.errors import ConfigError, DataFileError, DrivebenchError, ModelFileError, UnknownAgentError
from benchmarks.runner.suites import check_env_kwargs, load_suite, parse_suite, suite_names

ENV = "nearaccident/Intersection-v0"
BASE = {"budget": "smoke", "seeds": 2, "episodes": 3, "envs": {ENV: {"agents": ["coast"]}}}
PER_KIND = settings(max_examples=15, deadline=None)
NOT_AN_INT = st.one_of(st.text(max_size=3), st.none(), st.booleans(), st.floats(0.5, 9.5), st.sampled_from([math.nan]))


@st.composite
def bad_suite(draw, kind):
    """``(data, must_name)``: BASE with one corruption of kind ``kind``, and what the error must name."""
    data = copy.deepcopy(BASE)
    env = data["envs"][ENV]
    if kind == "seeds":
        data["seeds"] = draw(
            st.one_of(
                st.integers(max_value=0),
                NOT_AN_INT,
                st.lists(st.integers(max_value=-1), min_size=1, max_size=3),
                st.just([]),
                st.integers(0, 5).map(lambda s: [s, s]),
            )
        )
        return data, "seeds"
    if kind == "episodes":
        data["episodes"] = draw(st.one_of(st.integers(max_value=0), NOT_AN_INT))
        return data, "episodes"
    if kind == "budget":
        data["budget"] = draw(
            st.one_of(st.text(max_size=6), st.integers(), st.none()).filter(lambda b: b not in agents.BUDGETS)
        )
        return data, "budget"
    if kind == "missing":
        key = draw(st.sampled_from(sorted(BASE)))
        del data[key]
        return data, repr(key)
    if kind == "unknown":
        key = draw(st.text(min_size=1, max_size=8).filter(lambda k: k not in ("description", "train", *BASE)))
        where = draw(st.sampled_from(["suite", "env"]))
        (data if where == "suite" else env)[key] = 1
        return data, repr(key)
    if kind == "agents":
        env["agents"] = draw(
            st.one_of(
                st.just([]),
                st.just(["coast", "coast"]),
                st.lists(st.one_of(st.integers(), st.none(), st.just("")), min_size=1, max_size=2),
                st.text(max_size=3),
            )
        )
        return data, "agent"
    if kind == "train":
        data["train"] = draw(st.one_of(st.integers(), st.text(max_size=3), st.none()))
        return data, "train"
    if kind == "env_kwargs":
        env["env_kwargs"] = draw(
            st.one_of(st.lists(st.integers(), min_size=1, max_size=2), st.text(min_size=1, max_size=3), st.integers())
        )
        return data, "env_kwargs"
    data["envs"] = draw(st.one_of(st.just({}), st.lists(st.text(max_size=3), max_size=2), st.text(max_size=3)))
    return data, "envs"


SUITE_KINDS = ["seeds", "episodes", "budget", "missing", "unknown", "agents", "train", "env_kwargs", "envs"]


def _one_line(message: str) -> None:
    assert "\n" not in message and "Traceback" not in message, message


@pytest.mark.parametrize("kind", SUITE_KINDS)
@PER_KIND
@given(data=st.data())
def test_a_corrupted_suite_file_is_refused_naming_the_file_and_key(kind, data):
    suite, must_name = data.draw(bad_suite(kind))
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bad.yaml"
        path.write_text(yaml.safe_dump(suite))
        with pytest.raises(DataFileError) as info:
            load_suite(str(path))
    message = str(info.value)
    _one_line(message)
    assert message.startswith(f"suite file {path}: ") and must_name in message, (must_name, message)


@PER_KIND
@given(
    env_id=st.text(min_size=1, max_size=12).filter(lambda e: e != ENV).map(lambda e: f"nope/{e}-v0"),
    agent=st.sampled_from(["coast", "random"]),
)
def test_a_suite_naming_an_unknown_env_is_refused_before_any_cell(env_id, agent):
    suite = parse_suite({**BASE, "envs": {ENV: {"agents": ["coast"]}, env_id: {"agents": [agent]}}})
    with pytest.raises(DrivebenchError, match="not registered") as info:
        suite.cells()
    _one_line(str(info.value))
    assert repr(env_id) in str(info.value)


@PER_KIND
@given(agent=st.text(min_size=1, max_size=12).filter(lambda a: a not in agents.available(ENV)))
def test_a_suite_naming_an_unknown_agent_is_refused_before_any_cell(agent):
    suite = parse_suite({**BASE, "envs": {ENV: {"agents": ["coast", agent]}}})
    with pytest.raises(UnknownAgentError) as info:
        suite.cells()
    _one_line(str(info.value))
    assert repr(agent) in str(info.value) and "suite 'custom'" in str(info.value)


@pytest.mark.parametrize("name", suite_names())
def test_the_committed_suites_still_load_and_pass_every_check(name):
    suite = load_suite(name)
    cells = suite.cells(check_models=False)
    for entry in suite.envs:
        check_env_kwargs(entry.env_id, entry.env_kwargs, name)
    assert {c.env_id for c in cells} == set(suite.env_ids())


def test_a_suite_file_that_is_not_yaml_or_missing_names_the_file(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("envs: [unclosed\n")
    with pytest.raises(DataFileError, match=r"bad\.yaml is not valid YAML") as info:
        load_suite(str(bad))
    _one_line(str(info.value))
    with pytest.raises(DataFileError, match="does not exist; pass a built-in suite"):
        load_suite(str(tmp_path / "missing.yaml"))


@PER_KIND
@given(
    key=st.text(min_size=1, max_size=10).filter(
        lambda k: (
            k
            not in (
                "config",
                "render_mode",
                "max_episode_steps",
                "disable_env_checker",
                "autoreset",
                "apply_api_compatibility",
            )
        )
    )
)
def test_env_kwargs_with_an_unknown_key_name_it_and_where(key):
    with pytest.raises(ConfigError) as info:
        check_env_kwargs(ENV, {key: 1}, "--env-kwargs")
    message = str(info.value)
    _one_line(message)
    assert message.startswith("--env-kwargs: ") and repr(key) in message and "'config'" in message


# ------------------------------------------------------------------ model directories
def test_a_learned_agent_without_a_usable_model_directory_is_refused(tmp_path):
    with pytest.raises(ModelFileError, match="needs a trained model.*--model DIR"):
        agents.make("hrl", ENV)
    with pytest.raises(ModelFileError, match="does not exist"):
        agents.make("hrl", ENV, model_dir=tmp_path / "nope")
    (tmp_path / "file").write_text("x")
    with pytest.raises(ModelFileError, match="is a file, not a directory"):
        agents.make("hrl", ENV, model_dir=tmp_path / "file")
    (tmp_path / "empty").mkdir()
    with pytest.raises(ModelFileError, match="is empty: it holds no model"):
        agents.make("hrl", ENV, model_dir=tmp_path / "empty")
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("x")
    with pytest.raises(ModelFileError, match="not found in"):  # the factory names the missing files
        agents.make("hrl", ENV, model_dir=tmp_path / "other")


# ------------------------------------------------------------------ the CLI, end to end
def _cli(argv, capsys) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err and "\n" not in err and "Traceback" not in err, err
    return err


def _cli_exit(argv, capsys) -> str:
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 2
    err = capsys.readouterr().err.strip()
    assert err and "\n" not in err and "Traceback" not in err, err
    return err


@pytest.mark.parametrize(
    "flag, value",
    [("--episodes", "0"), ("--episodes", "-3"), ("--episodes", "x"), ("--seed", "-1"), ("--video-stride", "0")],
)
def test_eval_refuses_bad_counts_in_one_line_naming_the_flag(flag, value, capsys):
    err = _cli_exit(["eval", ENV, "--agent", "coast", flag, value], capsys)
    assert err.startswith("drivebench eval: error: argument " + flag) and repr(value) in err and "--help" in err


@pytest.mark.parametrize("flag", ["--seeds", "--episodes", "--workers"])
def test_run_refuses_bad_counts(flag, capsys, tmp_path):
    err = _cli_exit(["run", "--suite", "smoke", "--out", str(tmp_path), flag, "0"], capsys)
    assert f"argument {flag}" in err


@settings(max_examples=15, deadline=None)
@given(
    flag=st.sampled_from(["--config", "--env-kwargs"]),
    value=st.one_of(
        st.text(min_size=1, max_size=8).filter(lambda t: not _is_json_object(t)),
        st.lists(st.integers(), max_size=2).map(json.dumps),
        st.integers().map(json.dumps),
    ),
)
def test_json_flags_are_refused_in_their_own_words(flag, value):
    import contextlib
    import io

    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        assert (
            main(["eval", ENV, "--agent", "coast", "--episodes", "1", f"{flag}={value}"]) == 2
        )  # a value may start with -
    line = err.getvalue().strip()
    _one_line(line)
    other = "--env-kwargs" if flag == "--config" else "--config"
    assert line.startswith(f"drivebench: error: {flag} must be a JSON object") and other not in line, line


def _is_json_object(text: str) -> bool:
    try:
        return isinstance(json.loads(text), dict)
    except ValueError:
        return False


def test_eval_without_a_model_and_with_unknown_env_kwargs(capsys, tmp_path):
    assert "needs a trained model" in _cli(["eval", ENV, "--agent", "hrl", "--episodes", "1"], capsys)
    assert "does not exist" in _cli(["eval", ENV, "--agent", "hrl", "--model", str(tmp_path / "x")], capsys)
    err = _cli(["eval", ENV, "--agent", "coast", "--env-kwargs", '{"lapz": 1}'], capsys)
    assert err.startswith("drivebench: error: --env-kwargs: ") and "'lapz'" in err and "--config" not in err
    err = _cli(["eval", ENV, "--agent", "coast", "--config", '{"max_stepz": 1}'], capsys)
    assert err.startswith("drivebench: error: --config: ") and "max_stepz" in err and "--env-kwargs" not in err
    err = _cli(
        ["eval", ENV, "--agent", "coast", "--config", '{"max_steps": 1}', "--env-kwargs", '{"config": {}}'], capsys
    )
    assert "give it once" in err


def test_eval_on_a_bad_track_file_names_the_flag_and_the_file(capsys, tmp_path):
    from racing.track import track_file

    data = json.loads(track_file("oval").read_text())
    data["half_width"] = -2.0
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    kwargs = json.dumps({"track": str(path)})
    err = _cli(["eval", "racing/Oval-v1", "--agent", "heuristic", "--episodes", "1", "--env-kwargs", kwargs], capsys)
    assert err.startswith(f"drivebench: error: --env-kwargs: track file {path}: half_width = -2.0"), err


def test_run_refuses_a_suite_with_an_unknown_agent_before_any_cell(capsys, tmp_path):
    suite = tmp_path / "s.yaml"
    suite.write_text(yaml.safe_dump({**BASE, "envs": {ENV: {"agents": ["coast", "no-such-agent"]}}}))
    out = tmp_path / "out"
    err = _cli(["run", "--suite", str(suite), "--out", str(out), "--quiet"], capsys)
    assert "'no-such-agent'" in err and not out.exists()


def test_run_refuses_unknown_env_kwargs_of_a_suite_before_any_cell(capsys, tmp_path):
    suite = tmp_path / "s.yaml"
    suite.write_text(yaml.safe_dump({**BASE, "envs": {ENV: {"agents": ["coast"], "env_kwargs": {"noize": 1}}}}))
    out = tmp_path / "out"
    err = _cli(["run", "--suite", str(suite), "--out", str(out), "--quiet"], capsys)
    assert "env_kwargs" in err and "'noize'" in err and not out.exists()
