"""The near-accident suite's report sections (nearaccident.report), on hand-made runner outputs."""

import math
from pathlib import Path

import pytest

from benchmarks.runner import report

ROOT = Path(__file__).resolve().parents[2]
STANDARD = "docs/results/standard"


def test_seed_table_is_the_t_interval_of_runs_csv(repo):
    """The near-accident per-seed columns, checked by hand on a two-seed runs.csv."""
    from benchmarks.io import write_csv

    def row(agent, seed, success, time_s):
        return {
            "env": "nearaccident/Intersection-v0",
            "agent": agent,
            "seed": seed,
            "episodes": 100,
            "status": "ok",
            "success_rate": success,
            "collision_rate": 1 - success,
            "timeout_rate": 0.0,
            "mean_time_s": time_s,
            "mean_return": 1.0,
        }

    write_csv(
        repo / STANDARD / "runs.csv",
        [row("oracle", 0, 1.0, 2.0), row("oracle", 1, 1.0, 4.0), row("a", 0, 1.0, 3.0), row("a", 1, 0.75, 5.0)],
    )
    text = report.compute(report.load_sections(), "nearaccident-seeds", report.Sources(repo))
    (line,) = [x for x in text.split("\n") if x.startswith("| a |")]
    cells = [c.strip() for c in line.strip("|").split("|")]
    half = 12.7062 * (25 / math.sqrt(2)) / math.sqrt(2)  # t(0.975, 1) * sd(100 %, 75 %) / sqrt(2 seeds)
    assert cells[2] == f"87.5 ± {half:.1f}"
    assert cells[5] == "200 (175/25/0)"  # pooled counts
    assert cells[6] == "75.0 / 25.0"  # worst seed
    assert cells[8].startswith("1.38 ± ")  # time / oracle per seed: 3/2 and 5/4


def test_family_table_refuses_a_leaderboard_score_that_runs_csv_does_not_give(repo):
    """The table recomputes each score at lambda from runs.csv; a leaderboard that disagrees is an error."""
    from benchmarks.io import read_csv, write_csv
    from benchmarks.report import ReportError

    sections, sources = report.load_sections(), report.Sources(repo)
    text = report.compute(sections, "family-table", sources)
    assert "#### nearaccident/HaltingCar-v0" in text and "| `hrl` | 5 x 200 |" in text
    rows = read_csv(repo / STANDARD / "leaderboard.csv")
    for r in rows:
        if (r["env"], r["agent"], r["metric"]) == ("nearaccident/HaltingCar-v0", "oracle", "score"):
            r["value"] = str(float(r["value"]) + 0.01)
    write_csv(repo / STANDARD / "leaderboard.csv", rows)
    with pytest.raises(ReportError, match="HaltingCar-v0 oracle"):
        report.compute(sections, "family-table", report.Sources(repo))
