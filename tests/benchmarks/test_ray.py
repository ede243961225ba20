"""The Ray backend runs the smoke suite on a local Ray and writes what the local pool writes."""

import sys

import pytest

from benchmarks.errors import MissingExtraError
from benchmarks.runner import load_suite, run_sweep


def test_smoke_suite_on_local_ray_matches_the_local_pool(tmp_path, monkeypatch):
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    # Every env and agent of the smoke suite, one seed and one episode each (Ray start-up
    # and a shared 2-core machine make the full smoke suite slow here; test_cli_run runs it).
    cells = load_suite("smoke").cells(seeds=1, episodes=1)
    on_ray = run_sweep(cells, tmp_path / "ray", backend="ray", workers=2, display=False, plots=False)
    assert on_ray.exit_code == 0 and len(on_ray.ok) == len(cells), on_ray.failed
    # The same cells on the local backend give the same bytes (one scripted, one learned,
    # one racing cell, to keep the test short).
    picked = [next(c for c in cells if c.agent == name) for name in ("coast", "hrl", "heuristic")]
    local = run_sweep(picked, tmp_path / "local", workers=1, display=False, plots=False)
    assert local.exit_code == 0, local.failed
    for cell in picked:
        for name in ("episodes.csv", "metrics.json"):
            ray_file = tmp_path / "ray" / "cells" / cell.id / name
            assert ray_file.read_bytes() == (tmp_path / "local" / "cells" / cell.id / name).read_bytes()
    runs = (tmp_path / "ray" / "runs.csv").read_text().splitlines()
    assert len(runs) == len(cells) + 1 and all(",ok," in line for line in runs[1:])
    assert not (tmp_path / "ray" / "cells" / ".partial").exists()


def test_missing_ray_names_the_extra(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # makes `import ray` raise ImportError
    cells = load_suite("smoke").cells()[:1]
    with pytest.raises(MissingExtraError, match=r"drivebench\[ray\]"):
        run_sweep(cells, tmp_path, backend="ray", display=False, plots=False)


def test_on_ray_a_cell_gets_the_model_it_trains_from_shipped_to_its_worker(tmp_path, monkeypatch):
    import json

    import tests.benchmarks.runner_agents  # noqa: F401 - registers test-search and test-follow
    from benchmarks.runner import parse_suite

    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    env = "nearaccident/Intersection-v0"
    suite = {"budget": "smoke", "seeds": 1, "episodes": 1, "envs": {env: {"agents": ["test-follow", "test-search"]}}}
    cells = parse_suite(suite).cells()
    result = run_sweep(cells, tmp_path, backend="ray", workers=2, display=False, plots=False)
    assert result.exit_code == 0, result.failed
    follow, search = (json.loads((tmp_path / "cells" / c.id / "model" / "params.json").read_text()) for c in cells)
    assert follow["throttle"] == search["throttle"] / 2
