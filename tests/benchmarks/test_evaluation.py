"""benchmarks.evaluate and the eval/list/perf CLI, end to end."""

import csv
import datetime
import json
import statistics

import numpy as np
import pytest

from benchmarks import agents, evaluate
from benchmarks.cli import main
from benchmarks.evaluation import episode_seed, summarize

ENV_ID = "nearaccident/Intersection-v0"


def test_evaluate_is_reproducible_and_episode_seeds_differ():
    space = __import__("gymnasium").spaces.Box(-1, 1, (1,), np.float32)
    a = evaluate(ENV_ID, agents.make("random", ENV_ID, seed=3, action_space=space), 5, seed=11)
    b = evaluate(ENV_ID, agents.make("random", ENV_ID, seed=3, action_space=space), 5, seed=11)
    assert a == b
    assert len({r["episode_seed"] for r in a}) == 5
    assert {"outcome", "steps", "return", "time_s"} <= set(a[0])
    assert episode_seed(11, 2) == a[2]["episode_seed"]


def test_episode_can_be_replayed_alone():
    full = evaluate(ENV_ID, agents.make("coast", ENV_ID), 4, seed=2)
    import gymnasium as gym

    env = gym.make(ENV_ID)
    env.reset(seed=full[3]["episode_seed"])
    steps = 0
    while True:
        _, _, te, tr, info = env.step(np.array([0.0]))
        steps += 1
        if te or tr:
            break
    assert (info["outcome"], steps) == (full[3]["outcome"], full[3]["steps"])


def test_summarize_reports_every_outcome():
    records = [{"episode": 0, "outcome": "success", "steps": 10, "return": 1.0}]
    summary = summarize(records, outcomes=("success", "collision", "timeout"))
    assert summary["collision_rate"] == 0.0 and summary["success_rate"] == 1.0
    assert summary["mean_steps"] == 10.0


def test_cli_eval_writes_episodes_csv(tmp_path, capsys):
    assert (
        main(["eval", ENV_ID, "--agent", "full-throttle", "--episodes", "6", "--seed", "1", "--out", str(tmp_path)])
        == 0
    )
    out = capsys.readouterr().out
    assert "success_rate" in out and "collision_rate" in out and "timeout_rate" in out
    rows = list(csv.DictReader(open(tmp_path / "episodes.csv")))
    assert len(rows) == 6
    assert rows[0]["agent"] == "full-throttle" and rows[0]["env"] == ENV_ID
    assert not list(tmp_path.glob("*.tmp"))


def test_cli_unknown_agent_exits_with_error(capsys):
    assert main(["eval", ENV_ID, "--agent", "nope", "--episodes", "1"]) == 2
    assert "no agent 'nope'" in capsys.readouterr().err


def test_cli_list(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    assert ENV_ID in out and "full-throttle" in out


def test_console_script_is_python_m_benchmarks():
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-m", "benchmarks", "list"], capture_output=True, text=True)
    assert out.returncode == 0 and ENV_ID in out.stdout


def test_perf_nearaccident_writes_the_figures_it_prints(tmp_path, capsys):
    """The JSON's medians and ratio follow from its own samples, and are what was printed."""
    path = tmp_path / "perf" / "nearaccident.json"
    argv = ["perf", "nearaccident", "--steps", "100", "--repeats", "3", "--out", str(path)]
    assert main(argv) == 0
    printed = capsys.readouterr().out
    doc = json.loads(path.read_text())
    assert (doc["suite"], doc["command"], doc["repeats"]) == ("nearaccident", "drivebench " + " ".join(argv), 3)
    assert datetime.datetime.fromisoformat(doc["date"]).tzinfo is not None
    assert doc["machine"]["cpus"] >= 1 and len(doc["machine"]["loadavg"]) == 3
    rows = {r["name"]: r for r in doc["rows"]}
    from nearaccident import FAMILY_ENV_IDS

    assert set(rows) == {"ours", "stock", *FAMILY_ENV_IDS}  # every family scenario beside the seed env
    for row in rows.values():
        assert row["unit"] == "env-steps/s" and len(row["samples"]) == 3 and min(row["samples"]) > 0
        assert row["steps_per_s"] == statistics.median(row["samples"])
        assert f"{row['label']}" in printed and f"{row['steps_per_s']:.0f} env-steps/s" in printed
    ratios = {r["numerator"]: r for r in doc["ratios"]}
    assert set(ratios) == set(rows) - {"stock"}
    for ratio in ratios.values():
        ours, stock = rows[ratio["numerator"]], rows[ratio["denominator"]]
        assert stock["name"] == "stock"
        per_repeat = [a / b for a, b in zip(ours["samples"], stock["samples"], strict=True)]
        assert ratio["per_repeat"] == pytest.approx(per_repeat, rel=1e-12)
        assert ratio["median"] == pytest.approx(statistics.median(per_repeat), rel=1e-12)
    assert f"{ratio['median']:.1f}x" in printed
    assert not list(path.parent.glob("*.tmp"))


@pytest.mark.parametrize("episodes", [0, -1])
def test_evaluate_rejects_bad_episode_counts(episodes):
    with pytest.raises(ValueError, match="episodes"):
        evaluate(ENV_ID, agents.make("coast", ENV_ID), episodes, seed=0)


def test_atomic_writes_get_normal_permissions(tmp_path):
    import os

    from benchmarks.io import atomic_write_text

    path = atomic_write_text(tmp_path / "a.txt", "x")
    mask = os.umask(0)
    os.umask(mask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~mask


def test_evaluate_runs_torch_on_one_thread_and_restores_it():
    import torch

    seen = []

    class Probe:
        def predict(self, observation, state=None, episode_start=None, deterministic=True):
            seen.append(torch.get_num_threads())
            return np.array([1.0], dtype=np.float32), state

    before = torch.get_num_threads()
    torch.set_num_threads(2)
    try:
        evaluate(ENV_ID, Probe(), episodes=1, seed=0)
        assert set(seen) == {1} and torch.get_num_threads() == 2
        seen.clear()
        evaluate(ENV_ID, Probe(), episodes=1, seed=0, torch_threads=None)
        assert set(seen) == {2}
        with pytest.raises(ValueError, match="torch_threads"):
            evaluate(ENV_ID, Probe(), episodes=1, seed=0, torch_threads=0)
    finally:
        torch.set_num_threads(before)
