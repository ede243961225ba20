"""``drivebench report`` sections of the near-accident scenario family (loaded by path: see benchmarks.runner.report).

Every figure comes from the standard run's ``docs/results/standard/runs.csv``: per
scenario, 5 seeds x 200 evaluation episodes of each scripted agent. Rates, times and
the score are the mean over seeds with the 95 % t-interval over seeds. The score at
lambda is the runner's ``score`` column (``-time - lambda * collision`` per episode,
lambda = the scenario file's ``collision_cost_s``); at lambda/2 and 2 lambda it is
``-mean_time_s - lambda' * collision_rate`` per seed, which at lambda must give the
runner's column back (checked).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import yaml

from benchmarks.report import STANDARD, ReportError, Sources, by_agent, column, pm, section, source_line, table

SCENARIOS = "nearaccident/scenarios"
AGENTS = ("expert-timid", "expert-aggressive", "expert-switch", "switch-rule", "oracle")


def _scenarios(src: Sources) -> dict[str, float]:
    """Family env ID -> lambda [s], from the scenario files, in file order."""
    out = {}
    for path in sorted(Path(src.path(SCENARIOS)).glob("*.yaml")):
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
        out[data["id"]] = float(data["config"]["collision_cost_s"])
    return out


def _scores(rows: Sequence[Mapping[str, str]], lam: float) -> list[float]:
    return [-t - lam * c for t, c in zip(column(rows, "mean_time_s"), column(rows, "collision_rate"), strict=True)]


@section("family-table")
def family_table(src: Sources) -> str:
    """Per scenario: success, collision, time and score (at lambda/2, lambda, 2 lambda) of the scripted agents."""
    all_runs = [r for r in src.csv(f"{STANDARD}/runs.csv") if r["status"] == "ok"]
    lines = [
        "Mean over 5 seeds with the 95 % t-interval over seeds; each seed is 200 evaluation episodes "
        "(evaluation seed 10000 + seed, the same start states for every agent). Score in seconds: "
        "`-time - lambda x collision` per episode (higher is better), lambda from the scenario file.",
        "",
    ]
    for env, lam in _scenarios(src).items():
        rows = [r for r in all_runs if r["env"] == env]
        if not rows:
            raise ReportError(f"{STANDARD}/runs.csv has no run of {env}; run the standard suite's family envs")
        body = []
        for agent in AGENTS:
            mine = by_agent(rows, agent)
            at_lam = _scores(mine, lam)
            if any(not math.isclose(a, b, abs_tol=1e-9) for a, b in zip(at_lam, column(mine, "score"), strict=True)):
                raise ReportError(f"{env} {agent}: score is not -mean_time_s - {lam} x collision_rate per seed")
            episodes = sum(int(r["episodes"]) for r in mine)
            body.append(
                [
                    f"`{agent}`",
                    f"{len(mine)} x {episodes // len(mine)}",
                    pm(column(mine, "success_rate"), 3),
                    pm(column(mine, "collision_rate"), 3),
                    pm(column(mine, "mean_time_s")),
                    pm(_scores(mine, lam / 2)),
                    f"**{pm(at_lam)}**",
                    pm(_scores(mine, 2 * lam)),
                ]
            )
        header = ["agent", "seeds x episodes", "success", "collision", "mean time [s]"]
        header += [f"score, lambda/2 = {lam / 2:g} s", f"score, lambda = {lam:g} s", f"score, 2 lambda = {2 * lam:g} s"]
        lines += [f"**{env}**", "", *table(header, body), ""]
    lines.append(source_line(src, f"`{STANDARD}/runs.csv`"))
    return "\n".join(lines)


@section("family-learned")
def family_learned(src: Sources) -> str:
    """The learned agents on the family: tables and target checks from the standard leaderboard's family rows."""
    from nearaccident.family.learned_report import tables

    return (tables(src.path(STANDARD)).rstrip() + "\n\n" + source_line(src, f"`{STANDARD}/leaderboard.csv`")).rstrip()


@section("family-summary")
def family_summary(src: Sources) -> str:
    """The family's scripted agents per scenario at lambda/2, lambda and 2 lambda, and beside H-ReIL's Fig. 3."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("family_table", src.path("scripts/family_table.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.markdown(src.path("docs/results/family/summary.csv"))


@section("family-learned-readme")
def family_learned_readme(src: Sources) -> str:
    """README lead of the near-accident results: hrl on every measured scenario of the family."""
    from nearaccident.family.learned_report import summary

    body = summary(src.path(STANDARD))
    if not body:
        raise ReportError(f"{STANDARD} has no hrl cell of the family; run the standard suite's family envs")
    measured = {line.split("**")[1] for line in body.splitlines()}
    missing = [env for env in _scenarios(src) if env not in measured]
    if missing:
        body += (
            f"\n- Not yet measured ({len(missing)} of {len(measured) + len(missing)} scenarios): "
            + ", ".join(f"`{env}`" for env in missing)
            + "."
        )
    return (
        body + "\n\nIQM over training seeds with the runner's stratified-bootstrap 95 % CI; score = -time - "
        "collision_cost_s x collision [s]. Tables, ablations and H-ReIL's Fig. 3 beside them: "
        f"`docs/results/nearaccident.md` (how they were run: `docs/results/family-learned.md`), generated from `{STANDARD}/leaderboard.csv`."
    )
