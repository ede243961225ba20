"""`drivebench run --suite smoke`, `drivebench compare` and `drivebench eval --video` end to end."""

import csv
import json

import numpy as np
import pytest

from benchmarks.cli import main
from benchmarks.io import read_csv, write_csv
from benchmarks.runner.compare import compare

ENV = "nearaccident/Intersection-v0"


def test_run_smoke_suite_from_the_cli(tmp_path, capsys):
    out = tmp_path / "smoke"
    assert main(["run", "--suite", "smoke", "--out", str(out), "--workers", "2", "--quiet"]) == 0
    printed = capsys.readouterr().out
    assert "  expert-normal " in printed and "  heuristic " in printed and "IQM [95 % CI]" in printed
    summary = printed[: printed.index("the full leaderboard")]  # what follows names tmp paths
    assert max(map(len, summary.splitlines())) <= 120
    assert "| expert-normal |" in (out / "leaderboard.md").read_text()
    runs = read_csv(out / "runs.csv")
    assert runs and all(r["status"] == "ok" for r in runs)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["suite"] == "smoke"
    assert manifest["invocations"][0]["command"][:3] == ["drivebench", "run", "--suite"]
    # compare the sweep with a deliberately different one: B's coast runs carry the
    # oracle's metrics, everything else is A's. Only coast's rows may move, by what
    # counting the pairs of runs by hand gives.
    b = tmp_path / "b"
    _swap_runs(out, b, agent="coast", donor="oracle")
    moved = _check_compare_against_pair_counts(out, b, agent="coast", donor="oracle")
    assert moved, "coast and the oracle should differ somewhere on the smoke suite"


# Directions known independently of the code: time and collisions are better lower.
HIGHER_IS_BETTER = {
    "success_rate": True,
    "collision_rate": False,
    "timeout_rate": False,
    "mean_time_s": False,
    "mean_return": True,
}


def _swap_runs(src, dst, agent, donor):
    rows = read_csv(src / "runs.csv")
    by_seed = {(r["env"], r["seed"]): r for r in rows if r["agent"] == donor}
    swapped = [{**by_seed[(r["env"], r["seed"])], "agent": agent} if r["agent"] == agent else r for r in rows]
    write_csv(dst / "runs.csv", swapped)


def _check_compare_against_pair_counts(dir_a, dir_b, agent, donor):
    """Every compared row of ``agent`` equals a hand count over pairs of runs; others stay 0.5."""
    runs = [r for r in read_csv(dir_a / "runs.csv") if r["status"] == "ok" and r["env"] == ENV]
    rows = {(r["agent"], r["metric"]): r for r in compare(dir_a, dir_b) if r["env"] == ENV}
    moved = 0
    for metric, higher in HIGHER_IS_BETTER.items():
        a = [float(r[metric]) for r in runs if r["agent"] == agent]
        b = [float(r[metric]) for r in runs if r["agent"] == donor]
        better = sum((y > x) if higher else (y < x) for y in b for x in a)
        ties = sum(y == x for y in b for x in a)
        expected = (better + 0.5 * ties) / (len(a) * len(b))
        assert rows[(agent, metric)]["p_improvement"] == pytest.approx(expected), metric
        moved += expected != 0.5
        for other in {r["agent"] for r in runs} - {agent}:
            assert rows[(other, metric)]["p_improvement"] == 0.5, (other, metric)
    return moved


def _runs(path, values):
    rows = [
        {"env": ENV, "agent": "x", "seed": i, "status": "ok", "collision_rate": c, "success_rate": 1 - c}
        for i, c in enumerate(values)
    ]
    write_csv(path / "runs.csv", rows)


def test_compare_reports_iqms_and_probability_of_improvement(tmp_path, capsys):
    a, b = tmp_path / "a", tmp_path / "b"
    _runs(a, [0.2, 0.4])
    _runs(b, [0.1, 0.3])
    rows = {r["metric"]: r for r in compare(a, b)}
    # lower collision is better: B wins 3 of the 4 run pairs (0.1<0.2, 0.1<0.4, 0.3<0.4)
    assert rows["collision_rate"]["p_improvement"] == pytest.approx(0.75)
    assert rows["success_rate"]["p_improvement"] == pytest.approx(0.75)
    assert rows["collision_rate"]["a"] == pytest.approx(0.3) and rows["collision_rate"]["b"] == pytest.approx(0.2)
    assert main(["compare", str(a), str(b), "--csv", str(tmp_path / "cmp.csv")]) == 0
    assert "0.75" in capsys.readouterr().out
    with open(tmp_path / "cmp.csv") as f:
        assert next(csv.reader(f))[:3] == ["env", "agent", "metric"]
    assert main(["compare", str(a), str(tmp_path / "missing")]) == 2


def test_eval_video_records_real_frames(tmp_path, capsys):
    import imageio.v3 as iio

    gif = tmp_path / "coast.gif"
    assert main(["eval", ENV, "--agent", "full-throttle", "--episodes", "2", "--video", str(gif)]) == 0
    frames = iio.imread(gif, index=None)
    steps = int(read_csv_from_stdout(capsys.readouterr().out))
    assert frames.shape[0] == steps and frames.ndim == 4
    assert float(np.std(frames[0])) > 0  # not a black frame
    assert not np.array_equal(frames[0], frames[-1])  # the cars move


def read_csv_from_stdout(text):
    line = next(line for line in text.splitlines() if "frames" in line and "wrote" in line)
    return line.split("(")[1].split()[0]


def test_video_needs_gif_or_mp4(tmp_path, capsys):
    assert main(["eval", ENV, "--agent", "coast", "--episodes", "1", "--video", str(tmp_path / "x.avi")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("drivebench: error: --video must end in .gif or .mp4") and "\n" not in err
    assert not (tmp_path / "x.avi").exists()


def test_run_with_unknown_agent_names_it(tmp_path, capsys):
    assert main(["run", "--suite", "smoke", "--agents", "nope", "--out", str(tmp_path)]) == 2
    assert "nope" in capsys.readouterr().err


def test_video_stride_keeps_every_nth_frame(tmp_path):
    import imageio.v3 as iio

    from benchmarks import agents
    from benchmarks.runner.video import record

    full = record(ENV, agents.make("coast", ENV), tmp_path / "a.gif", seed=3)
    half = record(ENV, agents.make("coast", ENV), tmp_path / "b.gif", seed=3, stride=2)
    steps = full["records"][0]["steps"]
    assert full["frames"] == steps and half["frames"] == (steps + 1) // 2
    assert iio.imread(tmp_path / "b.gif", index=None).shape[0] == half["frames"]


def test_report_forwards_every_argument(monkeypatch):
    import sys
    import types

    seen = []
    fake = types.ModuleType("benchmarks.runner.report")
    fake.main = lambda argv: seen.append(argv) or 3
    monkeypatch.setitem(sys.modules, "benchmarks.runner.report", fake)
    assert main(["report", "--check", "--help", "README.md"]) == 3
    assert seen == [["--check", "--help", "README.md"]]
    with pytest.raises(SystemExit):
        main(["list", "--check"])  # only `report` takes arguments it does not declare


def test_run_with_envs_is_not_refused_for_another_envs_missing_model(tmp_path, capsys):
    """--envs runs one env of a train: false suite although another env's learned cells have no model yet."""
    suite = tmp_path / "s.yaml"
    suite.write_text(
        "budget: smoke\nseeds: 1\nepisodes: 1\ntrain: false\nenvs:\n"
        "  nearaccident/Intersection-v0:\n    agents: [coast]\n"
        f"  nearaccident/HiddenIntent-v0:\n    models: {tmp_path / 'none'}\n    agents: [ppo]\n",
        encoding="utf-8",
    )
    out = tmp_path / "out"
    args = ["run", "--suite", str(suite), "--out", str(out), "--quiet", "--no-plots"]
    assert main([*args, "--envs", "nearaccident/Intersection-v0"]) == 0
    assert "1 cells run" in capsys.readouterr().out
    assert main(args) == 2  # the whole suite is still refused, naming the missing model
    assert "HiddenIntent-v0 ppo_s0" in capsys.readouterr().err


def test_the_terminal_summary_is_each_envs_key_metric_best_first_within_120_columns():
    from benchmarks.runner.leaderboard import terminal_summary

    def row(env, agent, metric, value, n=5):
        return {
            "env": env,
            "agent": agent,
            "metric": metric,
            "value": value,
            "ci_low": value - 1,
            "ci_high": value + 1,
            "n_runs": n,
        }

    long_name = "an-agent-with-a-name-much-longer-than-anyone-would-type-" * 3
    rows = [
        row("nearaccident/Merge-v0", "hrl", "score", -6.5),
        row("nearaccident/Merge-v0", long_name, "score", -9.0),
        row("nearaccident/Merge-v0", "oracle", "score", -4.1),
        row("nearaccident/Merge-v0", "oracle", "success_rate", 1.0),
        row("nearaccident/Intersection-v0", "hrl", "score", float("nan"), 0),
        row("nearaccident/Intersection-v0", "hrl", "success_rate", 0.9),
        row("racing/Oval-v0", "sac", "race_time_s", 117.5, 3),
        row("racing/Oval-v0", "heuristic", "race_time_s", 134.3, 3),
    ]
    text = terminal_summary(rows)
    lines = text.splitlines()
    assert max(map(len, lines)) <= 120
    merge = lines.index(next(x for x in lines if x.startswith("nearaccident/Merge-v0: score")))
    assert [x.split()[0] for x in lines[merge + 1 : merge + 4]] == ["oracle", "hrl", long_name[:40]]  # higher first
    assert any(x.startswith("nearaccident/Intersection-v0: success_rate") for x in lines)  # no score there
    oval = lines.index(next(x for x in lines if x.startswith("racing/Oval-v0: race_time_s")))
    assert lines[oval + 1].split()[0] == "sac"  # lower is better
