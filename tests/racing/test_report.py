"""The racing suite's report sections (racing.report), on hand-made runner outputs."""

import json
import math
import shutil
from pathlib import Path

import pytest

from benchmarks.runner import report
from benchmarks.runner.report import main

ROOT = Path(__file__).resolve().parents[2]
STANDARD = "docs/results/standard"


@pytest.fixture
def repo(tmp_path):
    """A minimal repository: the committed standard outputs and a README with a leaderboard block."""
    (tmp_path / STANDARD).mkdir(parents=True)
    for name in ("leaderboard.csv", "runs.csv", "manifest.json"):
        shutil.copy(ROOT / STANDARD / name, tmp_path / STANDARD / name)
    (tmp_path / "docs").mkdir(exist_ok=True)
    (tmp_path / "README.md").write_text(
        "# title\n\ntext\n\n<!-- report:leaderboard -->\n<!-- /report:leaderboard -->\n\nend\n"
    )
    assert main(["--root", str(tmp_path)]) == 0
    return tmp_path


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


def test_imitation_questions_compare_same_seed_runs_and_answer_only_with_3_seeds(tmp_path):
    """The retrain's question table (racing.report), on hand-made kept runs."""
    from benchmarks.io import write_csv

    def run_dir(base, name, seed, first_lap_k, return_25, race=None, late=100):
        d = tmp_path / base / f"{name}_s{seed}"
        d.mkdir(parents=True)
        (d / "timings.json").write_text(json.dumps({"timesteps": 1_000_000}))
        rows = [
            {
                "timesteps": t,
                "mean_return": return_25 + late * (t >= 800_000),
                "mean_laps": float(t >= first_lap_k * 1000),
            }
            for t in range(0, 1_000_001, 100_000)
        ]
        write_csv(d / "training_curve.csv", rows)
        if race is not None:
            (d / "protocol-summary.json").write_text(json.dumps({"race_time_s": race[0], "dnf": race[1]}))

    never, nan = math.inf, math.nan
    published, kept = "docs/results/racing/models", "results-artefacts/racing/imitation-v2"
    for seed, ret in enumerate([40, 30, 35]):
        run_dir(published, "ppo", seed, 500, ret)
    write_csv(
        tmp_path / "docs/results/racing/per_seed.csv",
        [{"agent": "ppo", "seed": s, "race_time_s": t, "dnf": 0.0} for s, t in enumerate([120.0, 118.0, 121.0])],
    )
    for seed, (lap, ret, race) in enumerate(
        [(600, 10, (130.0, 0.4)), (never, 12, (nan, 5.0)), (700, 11, (128.0, 0.2))]
    ):
        run_dir(kept, "ppo-gail-0.1", seed, lap, ret, race, late=50)
    for seed, lap in enumerate([300, 320, 310]):
        run_dir(kept, "ppo-gail-logit-0.1", seed, lap, 20, (119.0, 0.0))
    run_dir(kept, "ppo-gail-0.5", 0, 900, 5, (140.0, 1.0))
    run_dir(kept, "ppo-gail-logit-0.5", 0, 400, 25, (125.0, 0.0))

    text = report.compute(report.load_sections(), "racing-imitation-questions", report.Sources(tmp_path))
    rows = {}
    for line in text.split("\n")[2:]:
        if line.startswith("| "):
            cells = [c.strip() for c in line.strip("|").split("|")]
            rows[(cells[1], cells[2])] = cells[3:]
    half = 4.3027 * 6.0 / math.sqrt(3)  # t(0.975, 2) * sd(-30, -18, -24) / sqrt(3)
    assert rows[("`ppo-gail-0.1` - `ppo`", "return at 25 %")] == [
        "s0: -30.00 / s1: -18.00 / s2: -24.00",
        f"-24.00 ± {half:.2f}",
        "worse (interval excludes 0); worse on 3 of 3 seeds",  # a lower return is worse
    ]
    # the last 20 % of the run (800 k to 1 M): 50 above return_25 for the model, 100 for the baseline
    assert rows[("`ppo-gail-0.1` - `ppo`", "training return, last 20 %")][0] == "s0: -80.00 / s1: -68.00 / s2: -74.00"
    lap = rows[("`ppo-gail-0.1` - `ppo`", "first finished lap [k steps]")]
    assert lap[0] == "s0: +100.00 / s1: never (baseline 500) / s2: +200.00"
    assert lap[2] == "no interval (a seed never lapped or had no finisher); worse on 3 of 3 seeds"  # never: the worst
    assert lap[1] == "-"  # not an interval over the two seeds that lapped
    time = rows[("`ppo-gail-logit-0.1` - `ppo-gail-0.1`", "protocol race time [s]")]
    assert time[0] == "s0: -11.00 / s1: baseline no finisher (119.00) / s2: -9.00"
    assert time[2] == "no interval (a seed never lapped or had no finisher); better on 3 of 3 seeds"
    assert time[1] == "-"
    dnf = rows[("`ppo-gail-logit-0.1` - `ppo-gail-0.1`", "protocol DNF cars per race")]
    # -0.4, -5.0, -0.2: fewer DNF on every seed, but too spread for an interval over 3 seeds
    assert dnf[2] == "no difference shown (interval includes 0); better on 3 of 3 seeds"
    assert rows[("`ppo-gail-logit-0.5` - `ppo-gail-0.5`", "first finished lap [k steps]")] == [
        "s0: -500.00",
        "-",
        "pending (1 of 3 seeds)",
    ]
    assert not any("sac" in model for model, _ in rows)  # no kept SAC runs: no rows

    # The answers block sums up each question's comparisons; a question with a run not yet kept is pending.
    for seed, (lap, dnf) in enumerate([(never, 5.0), (never, 5.0), (never, 5.0)]):
        run_dir(kept, "ppo-offset-0.1", seed, lap, 0, (nan, dnf))
    for seed, (lap, dnf) in enumerate([(700, 0.2), (800, 0.0), (900, 0.1)]):
        run_dir(kept, "ppo-offset-0.5", seed, lap, 0, (120.0, dnf))
    text = report.compute(report.load_sections(), "racing-imitation-answers", report.Sources(tmp_path))
    answers = {}
    for line in text.split("\n")[2:]:
        if line.startswith("| "):
            cells = [c.strip() for c in line.strip("|").split("|")]
            answers[cells[0]] = cells[1:]
    assert answers["Does GAIL help early?"][0] == "pending: a run is not kept yet"  # ppo-gail-0.5 has 1 seed
    lap_half = (
        4.302653 * 100.0 / math.sqrt(3)
    )  # t(0.975, 2) = 4.302653; first lap +200, +300, +400 k steps (the curve has a row per 100 k)
    assert answers["Does a constant offset alone stop PPO?"] == [
        "`ppo-offset-0.1` - `ppo` worse on protocol DNF cars per race: +5.00 ± 0.00; "
        f"`ppo-offset-0.5` - `ppo` worse on first finished lap [k steps]: +300.00 ± {lap_half:.2f}",
        "`ppo-offset-0.1` - `ppo` worse on first finished lap [k steps]",  # never lapped: no interval
        "1 of 4",  # ppo-offset-0.5's DNF (+0.2, 0, +0.1)
    ]

    # Once the baseline is retrained with the variants' code (3 seeds kept and raced), the comparisons use it.
    for seed in range(3):
        run_dir(kept, "ppo", seed, 400, 45, (117.0, 0.0))
    text = report.compute(report.load_sections(), "racing-imitation-questions", report.Sources(tmp_path))
    assert "s0: +200.00 / s1: never (baseline 400) / s2: +300.00" in text  # ppo-gail-0.1's first lap against it
    assert "`ppo` retrained with the variants' code" in text and "the published `sac`" in text
    # and the retrained baseline is compared with the published one; sac, not retrained, is not
    assert (
        "| `ppo` - `ppo@published` | first finished lap [k steps] | s0: -100.00 / s1: -100.00 / s2: -100.00 |" in text
    )
    assert "sac@published" not in text


def test_blocks_of_the_published_models_name_the_command_that_made_each(tmp_path):
    """A published model whose weights are the imitation retrain's kept run is credited to the retrain, and the
    protocol tables take its row from the kept runs; any other model, to the older pipeline's command."""
    from benchmarks.io import write_csv

    write_csv(
        tmp_path / "docs/results/standard/runs.csv",
        [
            {"env": "racing/Oval-v0", "agent": a, "seed": 0, "status": "ok"}
            for a in ("heuristic", "sac", "sac-gail-0.5")
        ],
    )
    timings = {"learn_s": 60, "select_s": 30, "timesteps": 300_000, "selected_timesteps": 250_000}
    for base in ("docs/results/racing/models/sac_s0", "docs/results/racing/models/sac-gail-0.5_s0"):
        (tmp_path / base).mkdir(parents=True)
        (tmp_path / base / "timings.json").write_text(json.dumps(timings))
        (tmp_path / base / "policy.safetensors").write_bytes(b"weights of " + base.encode())
    kept = tmp_path / "results-artefacts/racing/imitation-v2/sac-gail-0.5_s0"
    kept.mkdir(parents=True)
    (kept / "protocol-summary.json").write_text(
        json.dumps(
            {"races_not_finished": 2, "border_collisions_per_lap": 0.5, "overtakes": 3.0, "gap_m": 9.0}
            | {"border_collisions": 2.5, "car_collisions": 1.0, "lap_time_s": 23.0, "dnf": 0.1}
        )
    )
    old = {"border_collisions_per_lap": 0.1, "races_not_finished": 0, "overtakes": 1.0, "gap_m": 20.0}
    write_csv(
        tmp_path / "docs/results/racing/summary.csv",
        [
            {
                "track": "oval",
                "agent": a,
                "seeds": 1,
                **{k: v for name, x in old.items() for k, v in ((name, x), (f"{name}_ci95", "nan"))},
            }
            for a in ("heuristic", "sac", "sac-gail-0.5")
        ],
    )
    sections = report.load_sections()

    def blocks():
        src = report.Sources(tmp_path)
        return report.compute(sections, "racing-training", src), report.compute(sections, "racing-protocol-extras", src)

    training, extras = blocks()
    assert (
        "written for `sac`, `sac-gail-0.5` by `python -m racing.experiments" in training
    )  # not the kept run's weights
    assert "retrained" not in extras and "| sac-gail-0.5 | 1 | 0.0 | 0.100 | 1.0 | 20.0 |" in extras

    (kept / "policy.safetensors").write_bytes(b"weights of docs/results/racing/models/sac-gail-0.5_s0")
    training, extras = blocks()
    assert "written for `sac` by `python -m racing.experiments" in training
    assert "; for `sac-gail-0.5` by `scripts/retrain_imitation.sh`" in training
    assert "| sac-gail-0.5 (retrained) | 1 | 2.0 | 0.500 | 3.0 | 9.0 |" in extras
    assert "| sac | 1 | 0.0 | 0.100 | 1.0 | 20.0 |" in extras
    assert "imitation-v2/<model>_s<seed>/protocol-summary.json" in extras
