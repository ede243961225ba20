"""Sweeps: byte-identical CSVs, resume after SIGKILL mid-cell, failures recorded, plots."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import tests.benchmarks.runner_agents  # noqa: F401 - registers test-search, test-fail, test-slow
from benchmarks.io import read_csv
from benchmarks.runner import parse_suite, run_sweep
from benchmarks.runner.cells import cell_dir

ROOT = Path(__file__).resolve().parents[2]
ENV = "nearaccident/Intersection-v0"
COMPARED = ("episodes.csv", "runs.csv", "leaderboard.csv", "leaderboard.md")


def suite(agents, seeds=2, episodes=3):
    return parse_suite({"budget": "smoke", "seeds": seeds, "episodes": episodes, "envs": {ENV: {"agents": agents}}})


@pytest.fixture(scope="module")
def two_sweeps(tmp_path_factory):
    cells = suite(["coast", "random", "test-search"]).cells()
    a, b = tmp_path_factory.mktemp("a"), tmp_path_factory.mktemp("b")
    ra = run_sweep(cells, a, workers=1, display=False)
    rb = run_sweep(cells, b, workers=2, display=False)
    return cells, a, b, ra, rb


def test_same_command_gives_byte_identical_csvs_on_any_worker_count(two_sweeps):
    cells, a, b, ra, rb = two_sweeps
    assert ra.exit_code == rb.exit_code == 0 and len(ra.ok) == len(rb.ok) == 6
    for name in COMPARED:
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    # timing is kept apart, and it does differ
    assert "train_s" in (a / "timing.csv").read_text()
    assert "train_s" not in (a / "runs.csv").read_text()


def test_outputs_have_the_documented_schema(two_sweeps):
    cells, a, *_ = two_sweeps
    episodes = read_csv(a / "episodes.csv")
    assert len(episodes) == 6 * 3
    assert list(episodes[0])[:8] == ["env", "agent", "seed", "episode", "episode_seed", "outcome", "steps", "return"]
    runs = read_csv(a / "runs.csv")
    assert [(r["agent"], r["seed"]) for r in runs] == [(c.agent, str(c.seed)) for c in cells]
    assert {"success_rate", "collision_rate", "timeout_rate", "mean_time_s", "mean_return"} <= set(runs[0])
    board = read_csv(a / "leaderboard.csv")
    assert list(board[0]) == ["env", "agent", "metric", "value", "ci_low", "ci_high", "n_runs", "worst"]
    hrl = [r for r in board if r["metric"] == "success_rate" and r["agent"] == "test-search"]
    assert float(hrl[0]["worst"]) == min(float(r["success_rate"]) for r in runs if r["agent"] == "test-search")
    assert {"mode_share_fast", "mode_share_slow"} <= {r["metric"] for r in board if r["agent"] == "test-search"}
    md = (a / "leaderboard.md").read_text()
    assert "| test-search |" in md and " – " in md and "worst run" in md


def test_learned_cell_keeps_its_model_and_plots_are_drawn(two_sweeps):
    cells, a, *_ = two_sweeps
    learned = next(c for c in cells if c.agent == "test-search")
    model = cell_dir(a, learned) / "model"
    assert (model / "params.json").is_file() and (model / "training_curve.csv").is_file()
    plots = {p.name for p in (a / "plots").iterdir()}
    slug = "nearaccident-Intersection-v0"
    assert {f"{slug}__learning_curves.png", f"{slug}__success_rate.png", f"{slug}__mode_usage.png"} <= plots
    manifest = json.loads((a / "manifest.json").read_text())
    inv = manifest["invocations"][-1]
    assert inv["versions"]["torch"] and inv["versions"]["highway-env"] and inv["versions"]["pymunk"]
    assert inv["machine"]["cpu_count"] >= 1 and inv["start"] <= inv["end"]
    assert inv["git"]["commit"] is None or len(inv["git"]["commit"]) == 40


def test_rerun_skips_done_cells(two_sweeps):
    cells, a, *_ = two_sweeps
    before = (a / "episodes.csv").read_bytes()
    stamp = (cell_dir(a, cells[0]) / "done").stat().st_mtime_ns
    again = run_sweep(cells, a, display=False)
    assert again.ok == [] and len(again.skipped) == 6
    assert (cell_dir(a, cells[0]) / "done").stat().st_mtime_ns == stamp
    assert (a / "episodes.csv").read_bytes() == before
    assert len(json.loads((a / "manifest.json").read_text())["invocations"]) == 2


def test_failed_cell_is_recorded_and_the_sweep_goes_on(tmp_path):
    cells = suite(["test-fail", "coast"], seeds=1).cells()
    result = run_sweep(cells, tmp_path, display=False, plots=False)
    assert result.exit_code == 1
    assert [c for c, _ in result.failed] == [cells[0].id] and result.ok == [cells[1].id]
    runs = read_csv(tmp_path / "runs.csv")
    assert runs[0]["status"] == "failed" and "test-fail always fails" in runs[0]["error"]
    assert runs[1]["status"] == "ok"
    error = json.loads((cell_dir(tmp_path, cells[0]) / "error.json").read_text())
    assert error["type"] == "RuntimeError" and "Traceback" in error["traceback"]
    assert not (cell_dir(tmp_path, cells[0]) / "done").exists()
    # a rerun retries the failed cell only
    again = run_sweep(cells, tmp_path, display=False, plots=False)
    assert again.skipped == [cells[1].id] and [c for c, _ in again.failed] == [cells[0].id]


def test_resume_after_sigkill_mid_cell(tmp_path):
    suite_file = tmp_path / "kill.yaml"
    suite_file.write_text(f"budget: smoke\nseeds: 2\nepisodes: 3\nenvs:\n  {ENV}:\n    agents: [coast, test-slow]\n")
    out, marker = tmp_path / "out", tmp_path / "slow-started"
    code = "import sys, tests.benchmarks.runner_agents; from benchmarks.cli import main; sys.exit(main(sys.argv[1:]))"
    args = ["run", "--suite", str(suite_file), "--out", str(out), "--workers", "1", "--no-plots", "--quiet"]
    env = {**os.environ, "DRIVEBENCH_TEST_SLOW": str(marker), "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([sys.executable, "-c", code, *args], cwd=ROOT, env=env)
    try:
        deadline = time.monotonic() + 120
        while not marker.exists():
            assert proc.poll() is None, "the sweep ended before the slow cell started"
            assert time.monotonic() < deadline, "the slow cell never started"
            time.sleep(0.05)
        time.sleep(0.3)  # well inside the slow cell (>= 3 episodes x ~60 steps x 50 ms)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    cells = parse_suite(
        {"budget": "smoke", "seeds": 2, "episodes": 3, "envs": {ENV: {"agents": ["coast", "test-slow"]}}}
    ).cells()
    done = [c for c in cells if (cell_dir(out, c) / "done").exists()]
    assert [c.agent for c in done] == ["coast", "coast"]
    assert not cell_dir(out, cells[2]).exists()  # the killed cell left nothing that looks finished
    assert any((out / "cells" / ".partial").iterdir())  # ...only debris
    stamps = {c.id: (cell_dir(out, c) / "done").stat().st_mtime_ns for c in done}

    from benchmarks.cli import main

    os.environ.pop("DRIVEBENCH_TEST_SLOW", None)
    assert main(args) == 0
    for c in done:
        assert (cell_dir(out, c) / "done").stat().st_mtime_ns == stamps[c.id], "a finished cell was redone"
    rows = read_csv(out / "episodes.csv")
    keys = [(r["agent"], r["seed"], r["episode"]) for r in rows]
    assert len(keys) == 4 * 3 and len(set(keys)) == len(keys)
    assert not (out / "cells" / ".partial").exists()
    assert len(read_csv(out / "runs.csv")) == 4


def test_a_filtered_run_still_reports_every_finished_cell_of_the_suite(tmp_path):
    whole = suite(["coast", "random"], seeds=1, episodes=2)
    coast = [c for c in whole.cells() if c.agent == "coast"]
    random_ = [c for c in whole.cells() if c.agent == "random"]
    run_sweep(coast, tmp_path, display=False, report_cells=whole.cells())
    assert {r["agent"] for r in read_csv(tmp_path / "runs.csv")} == {"coast"}
    second = run_sweep(random_, tmp_path, display=False, report_cells=whole.cells())
    assert second.ok == [random_[0].id] and second.exit_code == 0
    assert [r["agent"] for r in read_csv(tmp_path / "runs.csv")] == ["coast", "random"]
    assert {r["agent"] for r in read_csv(tmp_path / "leaderboard.csv")} == {"coast", "random"}


def test_a_cell_evaluates_a_published_model_instead_of_training(tmp_path):
    import json as _json

    models = tmp_path / "published"
    (models / "test-search_s0").mkdir(parents=True)
    (models / "test-search_s0" / "params.json").write_text(_json.dumps({"throttle": 0.0}))
    data = {
        "budget": "smoke",
        "seeds": 2,
        "episodes": 2,
        "envs": {ENV: {"agents": ["test-search"], "models": str(models)}},
    }
    cells = parse_suite(data).cells()
    result = run_sweep(cells, tmp_path / "sweep", display=False)
    assert result.exit_code == 0
    published = _json.loads((cell_dir(tmp_path / "sweep", cells[0]) / "timing.json").read_text())
    assert published["model_source"] == str(models / "test-search_s0") and published["train_s"] == 0.0
    assert not (cell_dir(tmp_path / "sweep", cells[0]) / "model" / "training_curve.csv").exists()  # copied, not trained
    trained = _json.loads((cell_dir(tmp_path / "sweep", cells[1]) / "timing.json").read_text())
    assert (
        "model_source" not in trained
        and (cell_dir(tmp_path / "sweep", cells[1]) / "model" / "training_curve.csv").is_file()
    )


def test_a_cell_whose_published_model_was_replaced_is_refused_not_reused(tmp_path):
    import json as _json

    from benchmarks.errors import ConfigError

    model = tmp_path / "published" / "test-search_s0"
    model.mkdir(parents=True)
    (model / "params.json").write_text(_json.dumps({"throttle": 0.0}))
    data = {
        "budget": "smoke",
        "seeds": 1,
        "episodes": 2,
        "envs": {ENV: {"agents": ["test-search"], "models": str(tmp_path / "published")}},
    }
    cells = parse_suite(data).cells()
    assert run_sweep(cells, tmp_path / "sweep", display=False).exit_code == 0
    stored = _json.loads((cell_dir(tmp_path / "sweep", cells[0]) / "cell.json").read_text())
    assert stored["model_digest"] == cells[0].to_json()["model_digest"] and len(stored["model_digest"]) == 64
    assert run_sweep(cells, tmp_path / "sweep", display=False).skipped == [cells[0].id]  # same model: reused
    (model / "params.json").write_text(_json.dumps({"throttle": 0.5}))  # retrained under the same name
    with pytest.raises(ConfigError, match=r"test-search__0 .* finished with another definition \(model_digest"):
        run_sweep(parse_suite(data).cells(), tmp_path / "sweep", display=False)


def test_a_finished_cell_defined_differently_is_refused_not_reported(tmp_path):
    from benchmarks.errors import ConfigError

    first = suite(["coast"], seeds=1, episodes=2).cells()
    assert run_sweep(first, tmp_path, workers=1, display=False).exit_code == 0
    assert run_sweep(first, tmp_path, workers=1, display=False).skipped == [first[0].id]  # same cell: reused
    for changed in (
        suite(["coast"], seeds=1, episodes=3),
        parse_suite(
            {
                "budget": "smoke",
                "seeds": 1,
                "episodes": 2,
                "envs": {ENV: {"agents": ["coast"], "env_kwargs": {"config": {"max_steps": 80}}}},
            }
        ),
    ):
        with pytest.raises(ConfigError, match=r"coast__0 .* finished with another definition \((episodes|env_kwargs)"):
            run_sweep(changed.cells(), tmp_path, workers=1, display=False)
    episodes = read_csv(tmp_path / "episodes.csv")
    assert len(episodes) == 2  # the finished cell's results are untouched


def test_a_suite_env_kwargs_key_its_env_does_not_take_is_refused_by_the_suite():
    """Checked where the cells are made, so every caller of Suite.cells (CLI, Python, Ray) gets it."""
    from benchmarks.errors import ConfigError

    data = {
        "budget": "smoke",
        "seeds": 1,
        "episodes": 1,
        "envs": {ENV: {"agents": ["coast"], "env_kwargs": {"noise": 0.1}}},
    }
    with pytest.raises(ConfigError, match=r"env 'nearaccident/Intersection-v0'.*no keyword argument\(s\) \['noise'\]"):
        parse_suite(data).cells()
