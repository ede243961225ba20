"""The family's tools: choosing lambda, the scenario frames, the rerun check."""

import math

import pytest

from nearaccident.family import choose_lambda, frames, rerun_check

ENV = "nearaccident/HiddenIntent-v0"


def test_break_even_lambda_by_hand():
    p = choose_lambda.Pilot(ENV, timid=(8.0, 0.0), aggressive=(4.0, 0.3))
    assert p.break_even == pytest.approx(40 / 3)  # (8 - 4) / (0.3 - 0)
    assert p.collision_cost_s == 13
    # At the break-even both modes score alike: -8 = -4 - lambda * 0.3.
    assert -8.0 == pytest.approx(-4.0 - p.break_even * 0.3)
    assert p.line().endswith("break-even lambda 13.33 s -> collision_cost_s 13")


def test_pilot_runs_both_modes_on_its_own_seed():
    p = choose_lambda.pilot(ENV, 3)
    assert p.timid[1] == 0.0 and p.timid[0] > p.aggressive[0] > 0  # timid slower, never collides
    assert choose_lambda.pilot(ENV, 3) == p  # seeded
    assert choose_lambda.pilot(ENV, 3, seed=5) != p


def test_a_frame_shows_the_scene(monkeypatch):
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    rgb, info = frames.frame(ENV)
    assert rgb.ndim == 3 and rgb.shape[2] == 3 and float(rgb.std()) > 10  # not a blank frame
    assert info["ado_behaviour"] != "absent"


def _row(agent, seed, episodes, eval_seed):
    return {"env": ENV, "agent": agent, "seed": str(seed), "episodes": str(episodes), "eval_seed": str(eval_seed)}


def test_rerun_check_finds_equal_and_changed_metrics():
    row = _row("expert-timid", 0, 2, 10_000)
    fresh = rerun_check.rerun(row)
    committed = row | {k: repr(v) for k, v in fresh.items()}  # as the runner writes runs.csv
    assert rerun_check.differences(committed, rerun_check.rerun(row)) == []
    changed = committed | {"mean_time_s": repr(fresh["mean_time_s"] + 1e-9)}
    assert [d.split(":")[0] for d in rerun_check.differences(changed, fresh)] == ["mean_time_s"]
    assert rerun_check.differences({"score": "nan"}, {"score": math.nan}) == []


def test_rerun_check_refuses_a_trained_agent():
    with pytest.raises(ValueError, match="only scripted cells"):
        rerun_check.rerun(_row("hrl", 0, 2, 10_000))


def test_rerun_check_fails_when_no_cell_matches(tmp_path, capsys):
    from benchmarks.io import write_csv

    write_csv(tmp_path / "runs.csv", [_row("oracle", 0, 2, 10_000) | {"status": "ok"}])
    assert rerun_check.main(["--results", str(tmp_path), "--envs", ENV, "--agents", "expert-timid"]) == 1
    assert "0 cells" in capsys.readouterr().out


def test_the_score_collision_plot_has_one_panel_per_scenario_of_the_committed_run(tmp_path):
    from pathlib import Path

    from nearaccident.family import plots

    results = Path(__file__).resolve().parents[2] / "docs/results/standard"
    envs = plots.score_plot(results, tmp_path / "p.png")
    assert envs == plots.board_of(results).envs() and len(envs) == 6
    assert (tmp_path / "p.png").stat().st_size > 10_000


def test_choose_lambda_prints_one_line_per_scenario(capsys):
    choose_lambda.main(["--episodes", "2", "--env", ENV])
    (line,) = capsys.readouterr().out.splitlines()
    assert line.startswith(f"{ENV}: timid ") and "-> collision_cost_s " in line
