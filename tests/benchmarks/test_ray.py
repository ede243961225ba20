"""The Ray backend runs the smoke suite on a local Ray and writes what the local pool writes."""

import sys

import pytest

from benchmarks.errors import MissingExtraError
from benchmarks.runner import load_suite, run_sweep

COMPARED = ("episodes.csv", "runs.csv", "leaderboard.csv")


def test_smoke_suite_on_local_ray_matches_the_local_pool(tmp_path, monkeypatch):
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    cells = load_suite("smoke").cells()
    on_ray = run_sweep(cells, tmp_path / "ray", backend="ray", workers=2, display=False, plots=False)
    assert on_ray.exit_code == 0 and len(on_ray.ok) == len(cells)
    local = run_sweep(cells, tmp_path / "local", workers=1, display=False, plots=False)
    assert local.exit_code == 0
    for name in COMPARED:
        assert (tmp_path / "ray" / name).read_bytes() == (tmp_path / "local" / name).read_bytes(), name
    assert not (tmp_path / "ray" / "cells" / ".partial").exists()


def test_missing_ray_names_the_extra(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # makes `import ray` raise ImportError
    cells = load_suite("smoke").cells()[:1]
    with pytest.raises(MissingExtraError, match=r"drivebench\[ray\]"):
        run_sweep(cells, tmp_path, backend="ray", display=False, plots=False)
