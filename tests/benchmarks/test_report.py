"""drivebench report: generated blocks, --check naming FILE:LINE, and the committed repo passing it."""

import json
from pathlib import Path

import pytest

from benchmarks.runner import report
from benchmarks.runner.report import main, run

ROOT = Path(__file__).resolve().parents[2]
STANDARD = "docs/results/standard"


def test_the_committed_repository_passes_check(capsys):
    """What makes CI catch drift: every block of README.md and docs/ equals what the committed outputs give."""
    problems = run(ROOT, check=True)
    assert problems == [], "\n".join(map(str, problems)) + "\nrun `drivebench report` and commit the pages"
    blocks = sum(len(report.parse(p.read_text().split("\n"), p)[0]) for p in report.pages(ROOT))
    assert blocks >= 10  # the README's leaderboard and the results pages are generated


def test_generate_then_check_passes_and_the_block_states_its_command(repo, capsys):
    text = (repo / "README.md").read_text()
    assert text.startswith("# title\n\ntext\n\n<!-- report:leaderboard -->\n") and text.endswith(
        "<!-- /report:leaderboard -->\n\nend\n"
    )
    assert "| hrl | 5 |" in text
    manifest = json.loads((ROOT / STANDARD / "manifest.json").read_text())
    last = (manifest.get("merges") or manifest["invocations"])[-1]  # the merge that assembled it, or the sweep
    assert f"`{' '.join(last['command'])}`" in text
    assert main(["--check", "--root", str(repo)]) == 0
    assert run(repo, check=False) == []  # nothing left to regenerate


def test_a_hand_edit_inside_a_block_fails_check_naming_file_and_line(repo, capsys):
    page = repo / "README.md"
    lines = page.read_text().split("\n")
    k = next(i for i, line in enumerate(lines) if line.startswith("| hrl |"))
    lines[k] = lines[k].replace("| hrl | 5 |", "| hrl | 4 |", 1)
    page.write_text("\n".join(lines))
    capsys.readouterr()
    assert main(["--check", "--root", str(repo)]) == 1
    out = capsys.readouterr().out
    assert f"README.md:{k + 1}: report block 'leaderboard' differs" in out
    assert "| hrl | 4 |" in page.read_text()  # --check rewrites nothing
    assert main(["--root", str(repo)]) == 0  # regenerating restores the committed figure
    assert "| 4.23 [" not in page.read_text() and main(["--check", "--root", str(repo)]) == 0


def test_unknown_sections_and_unclosed_or_mismatched_markers_are_named(repo, capsys):
    page = repo / "docs" / "page.md"
    page.write_text(
        "a\n<!-- report:no-such-section -->\n<!-- /report:no-such-section -->\n"
        "<!-- report:leaderboard -->\nx\n<!-- /report:nearaccident-hrl -->\n"
        "<!-- report:leaderboard -->\nnever closed\n"
    )
    capsys.readouterr()
    assert main(["--check", "--root", str(repo)]) == 1
    out = capsys.readouterr().out
    assert "docs/page.md:2: unknown report section 'no-such-section'" in out
    assert "docs/page.md:6: closing marker names 'nearaccident-hrl'" in out
    assert "docs/page.md:7: report block 'leaderboard' is not closed" in out
    page.write_text("```\n<!-- report:NAME -->\n<!-- /report:NAME -->\n```\n")  # an example in a code fence
    assert run(repo, check=True) == []


def test_generate_writes_nothing_when_any_block_cannot_be_computed(repo, capsys):
    readme = repo / "README.md"
    stale = readme.read_text().replace("| hrl | 5 |", "| hrl | 4 |")
    readme.write_text(stale)
    (repo / "docs" / "perf.md").write_text("<!-- report:perf:racing -->\n<!-- /report:perf:racing -->\n")
    capsys.readouterr()
    assert main(["--root", str(repo)]) == 1
    out = capsys.readouterr().out
    assert (
        "docs/perf.md:1: report block 'perf:racing' cannot be computed: docs/results/perf/racing.json does not exist"
        in out
    )
    assert readme.read_text() == stale  # the stale README was not rewritten either


PERF = {
    "suite": "racing",
    "command": "drivebench perf racing --repeats 3 --out docs/results/perf/racing.json",
    "date": "2026-12-16T19:00:00+00:00",
    "machine": {"cpu_count": 2, "loadavg": [6.2, 7.8]},
    "repeats": 3,
    "rows": [
        {
            "name": "numba",
            "label": "batched numba lidar",
            "steps_per_s": 30412.6,
            "unit": "agent-steps/s",
            "samples": [1, 2, 3],
        },
        {
            "name": "pymunk",
            "label": "one query per ray",
            "steps_per_s": 6026.0,
            "unit": "agent-steps/s",
            "samples": [1, 2, 3],
        },
    ],
    "ratios": [
        {
            "name": "numba_over_pymunk",
            "label": "lidar speed-up",
            "numerator": "numba",
            "denominator": "pymunk",
            "median": 5.047,
            "per_repeat": [5.0, 5.1, 4.9],
        }
    ],
}


def test_perf_block_is_the_perf_file(repo):
    (repo / "docs/results/perf").mkdir(parents=True)
    (repo / "docs/results/perf/racing.json").write_text(json.dumps(PERF))
    page = repo / "docs" / "perf.md"
    page.write_text("<!-- report:perf:racing -->\n<!-- /report:perf:racing -->\n")
    assert run(repo, check=False) != []  # the block was empty: regenerated
    text = page.read_text()
    assert "| batched numba lidar | 30,413 | agent-steps/s |" in text
    assert "| lidar speed-up: numba / pymunk | **5.0x** | per repeat 5.0, 5.1, 4.9 |" in text
    assert "`drivebench perf racing --repeats 3 --out docs/results/perf/racing.json`" in text
    assert "Median of 3 repeats, measured 2026-12-16 (cpu_count 2; loadavg 6.2 / 7.8) by" in text
    (repo / "docs/results/perf/racing.json").write_text(json.dumps({**PERF, "rows": [{"name": "x"}]}))
    (problem,) = run(repo, check=True)
    assert "does not have the perf schema" in problem.message and problem.line == 1


def test_a_suites_report_module_registers_its_sections(repo, tmp_path, monkeypatch):
    """A suite's sections come from its Suite.report_module; a marker's ':ARG' is passed to a section that takes one."""
    from benchmarks.plugins import Suite, register_suite, unregister_suite

    (tmp_path / "mine_report.py").write_text(
        "from benchmarks.report import section\n\n\n"
        "@section('runs-of', argument=True)\n"
        "def runs_of(src, agent):\n"
        "    rows = [r for r in src.csv('docs/results/standard/runs.csv')\n"
        "            if r['agent'] == agent and r['env'] == 'nearaccident/Intersection-v0']\n"
        "    return f'{agent}: {len(rows)} runs'\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    assert "runs-of" not in report.load_sections()  # not registered before the suite is
    register_suite(Suite(name="mine", env_prefix="mine", report_module="mine_report"))
    try:
        page = repo / "docs" / "mine.md"
        page.write_text(
            "<!-- report:runs-of:hrl -->\n<!-- /report:runs-of:hrl -->\n<!-- report:perf -->\n<!-- /report:perf -->\n"
        )
        (problem,) = [p for p in run(repo, check=True) if "cannot be computed" in p.message]
        assert problem.line == 3 and "needs an argument" in problem.message
        page.write_text("<!-- report:runs-of:hrl -->\n<!-- /report:runs-of:hrl -->\n")
        run(repo, check=False)
        assert page.read_text() == "<!-- report:runs-of:hrl -->\nhrl: 5 runs\n<!-- /report:runs-of:hrl -->\n"
    finally:
        unregister_suite("mine")
        report._SECTIONS.pop("runs-of", None)


def test_the_matrix_is_one_metric_agents_by_envs_with_the_worst_seed_on_request(repo):
    from benchmarks.io import write_csv

    runs = [
        {"env": f"nearaccident/{e}", "agent": a, "seed": s, "status": "ok", "collision_rate": c}
        for e, a, s, c in [
            ("Merge-v0", "hrl", 0, 0.01),
            ("Merge-v0", "hrl", 1, 0.20),
            ("Merge-v0", "oracle", 0, 0.0),
            ("HaltingCar-v0", "hrl", 0, 0.02),
        ]
    ]
    write_csv(repo / STANDARD / "runs.csv", runs)
    board = [
        {"env": "nearaccident/Merge-v0", "agent": "hrl", "metric": "collision_rate", "value": 0.105, "n_runs": 2},
        {"env": "nearaccident/Merge-v0", "agent": "oracle", "metric": "collision_rate", "value": 0.0, "n_runs": 1},
        {"env": "nearaccident/HaltingCar-v0", "agent": "hrl", "metric": "collision_rate", "value": 0.02, "n_runs": 1},
        {"env": "nearaccident/HaltingCar-v0", "agent": "hrl", "metric": "score", "value": -9.0, "n_runs": 1},
    ]
    write_csv(repo / STANDARD / "leaderboard.csv", board)
    sections, src = report.load_sections(), report.Sources(repo)
    text = report.compute(sections, "matrix:collision_rate+worst@nearaccident@Merge-v0,HaltingCar-v0", src)
    assert "| agent | Merge | HaltingCar |" in text
    assert "| hrl | 10.5 % (20.0 %) | 2.0 % |" in text  # one seed: no worst to show
    assert "| oracle | 0.0 % |  |" in text
    plain = report.compute(sections, "matrix:score@nearaccident", src)
    assert "| hrl | -9.00 |" in plain and "oracle" not in plain
    with pytest.raises(report.ReportError, match="METRIC@PREFIX"):
        report.compute(sections, "matrix:score", src)


def test_an_interval_figure_is_drawn_by_report_and_check_names_it_when_its_data_change(repo):
    import csv

    page = repo / "docs" / "results" / "page.md"
    page.parent.mkdir(parents=True, exist_ok=True)
    page.write_text("<!-- report:intervals:score@nearaccident -->\n<!-- /report:intervals:score@nearaccident -->\n")
    assert main(["--root", str(repo)]) == 0
    png = repo / STANDARD / "plots" / "intervals-nearaccident-score.png"
    assert (
        png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        and "](standard/plots/intervals-nearaccident-score.png)" in page.read_text()
    )
    assert run(repo, check=True) == []
    board = repo / STANDARD / "leaderboard.csv"
    rows = list(csv.DictReader(board.open()))
    hrl = next(r for r in rows if r["metric"] == "score" and r["agent"] == "hrl" and int(r["n_runs"]) > 0)
    hrl["value"] = str(float(hrl["value"]) - 1.0)
    with board.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    problems = [p for p in run(repo, check=True) if "intervals-nearaccident-score.png" in p.message]
    assert problems and "stale" in problems[0].message
