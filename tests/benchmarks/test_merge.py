"""drivebench merge: later sources replace rows per (env, agent, seed); the leaderboard is rebuilt."""

import json

import pytest

from benchmarks.cli import main
from benchmarks.errors import ConfigError
from benchmarks.io import read_csv, write_csv
from benchmarks.runner.leaderboard import leaderboard
from benchmarks.runner.merge import merge

ENV = "nearaccident/Intersection-v0"


def _row(agent, seed, success):
    return {
        "env": ENV,
        "agent": agent,
        "seed": seed,
        "budget": "standard",
        "episodes": 10,
        "eval_seed": 10000 + seed,
        "status": "ok",
        "error": "",
        "success_rate": success,
        "collision_rate": 1 - success,
        "timeout_rate": 0.0,
        "mean_time_s": 5.0 + seed,
        "mean_return": 10.0 * success,
    }


def _sweep(path, rows, invocation):
    path.mkdir(parents=True)
    write_csv(path / "runs.csv", rows)
    (path / "manifest.json").write_text(json.dumps({"suite": "standard", "invocations": [invocation]}))
    return path


def test_later_sources_win_per_key_and_the_leaderboard_is_rebuilt(tmp_path):
    a = _sweep(tmp_path / "a", [_row("ppo", s, 0.5) for s in range(3)] + [_row("coast", 0, 0.1)], {"run": "a"})
    b = _sweep(tmp_path / "b", [_row("ppo", 1, 0.9), _row("ppo", 2, 1.0)], {"run": "b"})
    result = merge(a, [a, b], command=["drivebench", "merge"])  # OUT is a source: read before written
    runs = read_csv(a / "runs.csv")
    assert [(r["agent"], r["seed"], r["success_rate"]) for r in runs] == [
        ("ppo", "0", "0.5"),
        ("ppo", "1", "0.9"),
        ("ppo", "2", "1.0"),
        ("coast", "0", "0.1"),
    ]
    assert result["from"] == [2, 2]
    board = read_csv(a / "leaderboard.csv")
    expected = leaderboard([_row("ppo", 0, 0.5), _row("ppo", 1, 0.9), _row("ppo", 2, 1.0), _row("coast", 0, 0.1)])
    assert [r["value"] for r in board] == [str(r["value"]) for r in expected]
    manifest = json.loads((a / "manifest.json").read_text())
    assert manifest["invocations"] == [{"run": "a"}, {"run": "b"}]
    assert [s["rows_kept"] for s in manifest["merges"][-1]["sources"]] == [2, 2]
    md = (a / "leaderboard.md").read_text()
    assert md.count("| ppo |") == md.count("| agent |")  # one row in each table (IQMs, CIs, worst seeds)
    assert (a / "plots").is_dir()


def test_merge_cli_and_errors(tmp_path, capsys):
    a = _sweep(tmp_path / "a", [_row("ppo", 0, 0.5)], {"run": "a"})
    assert main(["merge", str(a), "--out", str(tmp_path / "out")]) == 0
    assert "1 run rows kept" in capsys.readouterr().out
    with pytest.raises(ConfigError, match="has no runs.csv"):
        merge(tmp_path / "out2", [tmp_path / "missing"])
    with pytest.raises(ConfigError, match="at least one source"):
        merge(tmp_path / "out3", [])


def test_columns_a_source_lacks_are_not_metrics(tmp_path):
    racing = {k: v for k, v in _row("heuristic", 0, 1.0).items() if k in ("env", "agent", "seed", "status", "error")}
    racing.update(env="racing/Oval-v0", race_time_s=120.0, dnf_rate=0.0)
    a = _sweep(tmp_path / "a", [_row("ppo", 0, 0.5), racing], {"run": "a"})
    merge(tmp_path / "out", [a])
    metrics = {(r["env"], r["metric"]) for r in read_csv(tmp_path / "out" / "leaderboard.csv")}
    assert ("racing/Oval-v0", "race_time_s") in metrics and ("racing/Oval-v0", "success_rate") not in metrics
    assert (ENV, "race_time_s") not in metrics


def test_merging_the_published_leaderboard_into_itself_changes_nothing(tmp_path):
    from pathlib import Path

    standard = Path(__file__).resolve().parents[2] / "docs" / "results" / "standard"
    merge(tmp_path, [standard])
    for name in ("runs.csv", "leaderboard.csv", "leaderboard.md"):
        assert (tmp_path / name).read_bytes() == (standard / name).read_bytes(), name


def test_envs_and_agents_keep_only_those_rows_and_unknown_names_are_refused(tmp_path):
    racing = {**_row("heuristic", 0, 1.0), "env": "racing/Oval-v0"}
    a = _sweep(tmp_path / "a", [_row("ppo", 0, 0.5), _row("coast", 0, 0.1), _row("coast", 1, 0.2), racing], {"r": 1})
    out = tmp_path / "out"
    assert main(["merge", str(a), "--envs", ENV, "--agents", "coast", "--out", str(out)]) == 0
    assert [(r["agent"], r["seed"]) for r in read_csv(out / "runs.csv")] == [("coast", "0"), ("coast", "1")]
    record = json.loads((out / "manifest.json").read_text())["merges"][-1]
    assert record["envs"] == [ENV] and record["agents"] == ["coast"] and "--agents" in record["command"]
    with pytest.raises(ConfigError, match=r"--agents 'nope'.*no source has a row"):
        merge(tmp_path / "o2", [a], agents=["coast", "nope"])
    with pytest.raises(ConfigError, match=r"--envs 'x/Y-v0'"):
        merge(tmp_path / "o3", [a], envs=["x/Y-v0"])
