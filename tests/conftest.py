"""Shared test set-up: no window ever opens, and torch stays on one thread."""

import os
import shutil
from pathlib import Path

import pytest

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("OMP_NUM_THREADS", "1")

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def repo(tmp_path):
    """A minimal repository for ``drivebench report``: the committed standard outputs and a README with a leaderboard
    block, generated once."""
    from benchmarks.runner.report import main

    standard = "docs/results/standard"
    (tmp_path / standard).mkdir(parents=True)
    for name in ("leaderboard.csv", "runs.csv", "manifest.json"):
        shutil.copy(ROOT / standard / name, tmp_path / standard / name)
    (tmp_path / "docs").mkdir(exist_ok=True)
    (tmp_path / "README.md").write_text(
        "# title\n\ntext\n\n<!-- report:leaderboard -->\n<!-- /report:leaderboard -->\n\nend\n"
    )
    assert main(["--root", str(tmp_path)]) == 0
    return tmp_path
