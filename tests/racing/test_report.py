"""The racing suite's report sections (racing.report), on hand-made runner outputs."""

import json
import math
from pathlib import Path

from benchmarks.runner import report

ROOT = Path(__file__).resolve().parents[2]
STANDARD = "docs/results/standard"


def test_sac_ppo_ratio_is_per_seed_race_time_over_the_same_seed(repo):
    from benchmarks.io import write_csv

    def row(agent, seed, race_time):
        return {
            "env": "racing/Oval-v0",
            "agent": agent,
            "seed": seed,
            "episodes": 20,
            "status": "ok",
            "race_time_s": race_time,
        }

    write_csv(
        repo / STANDARD / "runs.csv",
        [
            row("sac", 0, 100.0),
            row("sac", 1, 110.0),
            row("sac", 2, float("nan")),
            row("ppo", 0, 125.0),
            row("ppo", 1, 100.0),
            row("ppo", 2, 120.0),
        ],
    )
    text = report.compute(report.load_sections(), "racing-ratio", report.Sources(repo))
    assert "| 0 | 0.800 |" in text and "| 1 | 1.100 |" in text and "| 2 |" not in text  # seed 2: no sac race finished
    half = 12.7062 * (0.3 / math.sqrt(2)) / math.sqrt(2)
    assert f"**0.950 ± {half:.3f}**" in text and "includes 1" in text


PROTOCOL = "docs/results/racing/protocol"


def _protocol_outputs(root, runs, episodes):
    from benchmarks.io import write_csv

    write_csv(root / PROTOCOL / "runs.csv", runs)
    write_csv(root / PROTOCOL / "episodes.csv", episodes)
    invocation = {"command": ["drivebench", "run", "--out", PROTOCOL], "end": "2026-12-21T00:00:00", "git": {"commit": "abcdef0"}, "ran": 3}  # fmt: skip
    (root / PROTOCOL / "manifest.json").write_text(json.dumps({"invocations": [invocation, {**invocation, "ran": 0}]}))


def test_protocol_extras_are_the_protocol_suites_rows_and_name_its_invocations(repo):
    def row(agent, seed, **m):
        return {"env": "racing/Oval-v0", "agent": agent, "seed": seed, "episodes": 20, "status": "ok", **m}

    runs = [row("sac", s, all_finished_rate=f, border_per_lap=0.1, car_per_lap=0.2, overtakes=3.0, gap_m=g) for s, f, g in ((0, 1.0, 10.0), (1, 0.9, 14.0))]  # fmt: skip
    runs.append({**row("ppo", 0), "status": "failed"})
    _protocol_outputs(repo, runs, [])
    text = report.compute(report.load_sections(), "racing-protocol-extras", report.Sources(repo))
    half = 12.7062 * 5 * math.sqrt(2) / math.sqrt(2) / 100  # t(0.975, 1) * sd of (100, 90) / sqrt(2), in %
    assert f"| sac | 2 | 20 | 95.0 ± {100 * half:.1f} |" in text
    assert "| 12.0 ± 25.4 |" in text and "ppo" not in text.split("Source:")[0]
    assert (
        text.count("`drivebench run --out docs/results/racing/protocol` (2026-12-21, commit `abcdef0`)") == 1
    )  # a rerun: once


def test_the_generalisation_table_divides_by_the_heuristic_on_the_same_race(repo):
    from benchmarks.io import write_csv

    runs, episodes = [], []
    envs = ("racing/Procedural-v1", "racing/Procedural-v2", "racing/Oval-v1", "racing/Circuit-v1", "racing/Oval-v0", "racing/Circuit-v0")  # fmt: skip
    for env in envs:
        for agent, times in (("heuristic", (100.0, 200.0)), ("sac", (90.0, 240.0))):
            runs.append({"env": env, "agent": agent, "seed": 0, "episodes": 2, "status": "ok", "dnf_rate": 0.0, "all_finished_rate": 1.0, "border_per_lap": 0.0, "car_per_lap": 0.0})  # fmt: skip
            episodes += [{"env": env, "agent": agent, "seed": 0, "episode_seed": k, "race_time_s": t} for k, t in enumerate(times)]  # fmt: skip
    for env, times in (("racing/Procedural-v2", (80.0, 180.0)), ("racing/Circuit-v1", (95.0, 200.0))):  # dagger
        runs.append({"env": env, "agent": "dagger", "seed": 0, "episodes": 2, "status": "ok", "dnf_rate": 0.02, "all_finished_rate": 0.9, "border_per_lap": 0.1, "car_per_lap": 0.0})  # fmt: skip
        episodes += [{"env": env, "agent": "dagger", "seed": 0, "episode_seed": k, "race_time_s": t} for k, t in enumerate(times)]  # fmt: skip
    _protocol_outputs(repo, runs, episodes)
    for agent, seconds in (("sac", 3000.0), ("dagger", 1800.0)):
        write_csv(repo / f"docs/results/racing/models-general/{agent}_s0/training_curve.csv", [{"timesteps": 1}])
        (repo / f"docs/results/racing/models-general/{agent}_s0/timings.json").write_text(json.dumps({"total_s": seconds}))  # fmt: skip
    text = report.compute(report.load_sections(), "racing-generalisation", report.Sources(repo))
    ratio = (0.9 + 1.2) / 2
    assert f"| procedural, obs v1 | sac | held-out generated | 1 | 1.000 | 1.00 | 0.000 | 0.000 | {ratio:.3f} |" in text
    assert "| (scripted) | heuristic | oval | 1 | 1.000 | 1.00 | 0.000 | 0.000 | 1.000 |" in text
    assert "Not raced by any env: oval, obs v0 on held-out generated; oval, obs v0 on 100 held-out full-shape." in text
    assert "Not raced by the runner yet: `ppo` (oval, obs v0) on oval (`racing/Oval-v0`);" in text
    assert "`sac` (procedural" not in text.split("Not raced by the runner yet")[1]
    assert "| training and selection within 60 min on the 2-core machine | 50.0 min (per seed 50.0) | yes |" in text
    # the learners of the heuristic: their rows and targets (0.85 and 0.975 x the heuristic's time on the same races)
    assert "| procedural full shapes, obs v1 | dagger | 100 held-out full-shape | 1 | 0.980 | 0.90 | 0.100 | 0.000 | 0.850 |" in text  # fmt: skip
    assert "| `dagger` | at least 97% of cars finish (100 held-out full-shape tracks) | 0.980 | yes |" in text
    assert (
        "| `dagger` | race time at most 0.95 x the heuristic's (100 held-out full-shape tracks) | 0.850 | yes |" in text
    )
    assert "| `dagger` | race time at most 0.95 x the heuristic's (circuit) | 0.975 | **no** |" in text
    assert "| `dagger` | training and selection within 45 min per seed | 30.0 min | yes |" in text
    assert "| `residual-sac` | every target | not raced yet | **no** |" in text
    assert "`dagger` (procedural full shapes, obs v1) on oval (`racing/Oval-v1`)" in text  # in the suite, not raced
    assert "`dagger-plr` (procedural" not in text  # not in the protocol suite (the curriculum suite races it)


def test_the_same_cells_of_two_sweeps_are_compared_figure_for_figure(repo):
    from benchmarks.io import write_csv

    def row(agent, seed, time, border=0.0):
        return {"env": "racing/Oval-v0", "agent": agent, "seed": seed, "episodes": 20, "status": "ok", "race_time_s": time, "border_collisions": border, "car_collisions": 0.0, "dnf_rate": 0.0}  # fmt: skip

    write_csv(
        repo / STANDARD / "runs.csv", [row("heuristic", 0, 134.0), row("sac", 0, 116.5, 0.68), row("ppo", 0, 120.0)]
    )
    _protocol_outputs(repo, [row("heuristic", 0, 134.0), row("sac", 0, 116.0, 0.76), {**row("ppo", 0, 1.0), "status": "failed"}], [])  # fmt: skip
    text = report.compute(report.load_sections(), "racing-same-cells", report.Sources(repo))
    assert "| `racing/Oval-v0` | heuristic | 0 | 134.000 | 134.000 | +0.000 | 0.00 / 0.00 | 0.00 / 0.00 | yes |" in text
    assert "| `racing/Oval-v0` | sac | 0 | 116.500 | 116.000 | -0.500 | 0.68 / 0.76 | 0.00 / 0.00 | no |" in text
    assert "| ppo |" not in text  # a failed cell is not a row
    assert "the scripted rows 1 of 1, the learned rows 0 of 1" in text


def test_the_curriculum_block_compares_uniform_and_plr_once_raced(repo):
    from benchmarks.io import write_csv

    text = report.compute(report.load_sections(), "racing-curriculum", report.Sources(repo))
    assert text.startswith("Not raced yet: `drivebench run --suite racing/suites/curriculum.yaml")
    out = repo / "docs/results/racing/curriculum"
    runs, episodes = [], []
    for agent, dnf, times in (("heuristic", 0.0, (100.0, 200.0)), ("dagger", 0.2, (90.0, 210.0)), ("dagger-plr", 0.1, (95.0, 190.0))):  # fmt: skip
        runs.append({"env": "racing/Procedural-v2", "agent": agent, "seed": 0, "episodes": 2, "status": "ok", "dnf_rate": dnf, "all_finished_rate": 0.5, "border_per_lap": 0.2, "car_per_lap": 0.0})  # fmt: skip
        episodes += [{"env": "racing/Procedural-v2", "agent": agent, "seed": 0, "episode_seed": k, "race_time_s": t, "dnf": dnf * 2 * k} for k, t in enumerate(times)]  # fmt: skip
    write_csv(out / "runs.csv", runs)
    write_csv(out / "episodes.csv", episodes)
    command = ["drivebench", "run", "--suite", "racing/suites/curriculum.yaml"]
    (out / "manifest.json").write_text(json.dumps({"invocations": [{"command": command}]}))
    text = report.compute(report.load_sections(), "racing-curriculum", report.Sources(repo))
    assert "| `dagger` | 0 | 0.800 | 0.500 | 0.200 | 0.975 | 1 of 2 |" in text  # (0.9 + 1.05) / 2
    assert "| `dagger-plr` | 0 | 0.900 | 0.500 | 0.200 | 0.950 | 1 of 2 |" in text
    assert "written by `drivebench run --suite racing/suites/curriculum.yaml`" in text
