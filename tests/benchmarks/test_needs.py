"""Training order is the runner's: a cell whose trainer reads another agent's model waits for it, or takes its
published copy; ``--publish`` makes a sweep resumable from the committed models alone."""

import json

import pytest

import tests.benchmarks.runner_agents  # noqa: F401 - registers test-search, test-follow, ...
from benchmarks.errors import ConfigError
from benchmarks.runner import parse_suite, run_sweep
from benchmarks.runner.cells import cell_dir

ENV = "nearaccident/Intersection-v0"


def cells(agents, models=None, seeds=2):
    entry = {"agents": agents} | ({"models": str(models)} if models else {})
    return parse_suite({"budget": "smoke", "seeds": seeds, "episodes": 2, "envs": {ENV: entry}}).cells()


def params(out, cell):
    return json.loads((cell_dir(out, cell) / "model" / "params.json").read_text())


@pytest.mark.parametrize("workers", [1, 2])
def test_a_cell_waits_for_the_model_it_trains_from_whatever_the_order(tmp_path, workers):
    sweep = cells(["test-follow", "test-search"])  # the dependent cells come first
    result = run_sweep(sweep, tmp_path, workers=workers, display=False)
    assert result.exit_code == 0 and len(result.ok) == 4
    for follow in (c for c in sweep if c.agent == "test-follow"):
        search = next(c for c in sweep if c.agent == "test-search" and c.seed == follow.seed)
        got = params(tmp_path, follow)
        assert got["from"] == str(cell_dir(tmp_path, search) / "model")
        assert got["throttle"] == params(tmp_path, search)["throttle"] / 2


def test_a_needed_model_that_is_nowhere_is_refused_before_any_cell_runs(tmp_path):
    with pytest.raises(ConfigError, match=r"add test-search to the sweep \(--agents \.\.\. test-search\)"):
        run_sweep(cells(["coast", "test-follow"]), tmp_path, display=False)
    assert not (tmp_path / "cells").exists() or not any((tmp_path / "cells").iterdir())


def test_a_cell_whose_dependency_failed_fails_naming_it(tmp_path):
    result = run_sweep(cells(["test-train-fail", "test-follow-fail"], seeds=1), tmp_path, display=False)
    errors = dict(result.failed)
    assert "DependencyFailed" in errors[f"{ENV.replace('/', '-')}__test-follow-fail__0"]
    assert "always fails to train" in errors[f"{ENV.replace('/', '-')}__test-train-fail__0"]


def test_publish_makes_the_sweep_resume_from_the_committed_models_alone(tmp_path):
    models = tmp_path / "models"
    first = tmp_path / "runs-lost"
    sweep = cells(["test-search", "test-follow"], models=models)
    assert run_sweep(sweep, first, display=False, publish=True).exit_code == 0
    assert sorted(p.name for p in models.iterdir()) == [
        "test-follow_s0",
        "test-follow_s1",
        "test-search_s0",
        "test-search_s1",
    ]
    follow0 = next(c for c in sweep if c.agent == "test-follow" and c.seed == 0)
    assert json.loads((models / "test-follow_s0" / "provenance.json").read_text())["cell"] == follow0.id
    # the same command again into the same directory: nothing runs, nothing is refused
    again = run_sweep(sweep, first, display=False, publish=True)
    assert again.ok == [] and len(again.skipped) == 4
    # a new machine: runs/ is gone, the committed models are there; nothing is trained again
    fresh = tmp_path / "runs-new"
    assert run_sweep(sweep, fresh, display=False, publish=True).exit_code == 0
    for c in sweep:
        timing = json.loads((cell_dir(fresh, c) / "timing.json").read_text())
        assert timing["train_s"] == 0.0 and timing["model_source"] == str(models / f"{c.agent}_s{c.seed}")
    assert (fresh / "runs.csv").read_bytes() == (first / "runs.csv").read_bytes()


def test_publish_needs_a_models_directory(tmp_path):
    with pytest.raises(ConfigError, match="models:"):
        run_sweep(cells(["test-search"]), tmp_path, display=False, publish=True)
