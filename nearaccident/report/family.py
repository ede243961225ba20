"""``drivebench report`` sections of the near-accident scenario family.

Every figure comes from the standard run's ``docs/results/standard/leaderboard.csv``
and ``runs.csv`` through :mod:`nearaccident.family.analysis`; these sections only place
its numbers and verdicts. The one family table (:func:`family_table`) shows every agent
with a cell on each scenario, scripted and learned.
"""

from __future__ import annotations

import math

from benchmarks.report import STANDARD, ReportError, Sources, section, source_line, table
from nearaccident.family import analysis
from nearaccident.family.analysis import Board, Check, Estimate
from nearaccident.papers import HREIL_FIG3

SOURCES = f"`{STANDARD}/leaderboard.csv` and `runs.csv`"


def _costs() -> dict[str, float]:
    """Family env ID -> ``collision_cost_s`` [s] (the scenario file's), in registration order."""
    from nearaccident.family import FAMILY_ENV_IDS
    from nearaccident.family.config import env_config

    return {env: float(env_config(env)["collision_cost_s"]) for env in FAMILY_ENV_IDS}


def _board(src: Sources) -> Board:
    board = analysis.read_board(src.csv(f"{STANDARD}/leaderboard.csv"), src.csv(f"{STANDARD}/runs.csv"))
    if not board.metrics:
        raise ReportError(f"{STANDARD}/leaderboard.csv has no row of the family; run the standard suite's family envs")
    return board


def _ci(m: Estimate | None, digits: int) -> str:
    if m is None or math.isnan(m.value):
        return "-"
    return f"{m.value:.{digits}f} [{m.low:.{digits}f}, {m.high:.{digits}f}]"


def _check(c: Check) -> str:
    return f"- {c.text}" if c.met is None else f"- {c.text}: {'met' if c.met else 'MISSED'}"


@section("family-table")
def family_table(src: Sources) -> str:
    """Per scenario, every agent: success, collision, time, score at lambda/2, lambda and 2 lambda, mode shares."""
    board, all_runs, costs = _board(src), src.csv(f"{STANDARD}/runs.csv"), _costs()
    lines = [
        "Each cell: the IQM over training seeds of the per-seed value, with the runner's stratified-bootstrap "
        "95 % CI over seeds; with one seed the interval is that seed's value. Every agent of a seed is "
        "evaluated on the same start states (the runner's evaluation seed of that seed). Score in seconds: "
        "`-time - lambda x collision` (higher is better), lambda = the scenario file's `collision_cost_s`; at "
        "lambda/2 and 2 lambda it is recomputed per seed from the mean time and collision rate. Mode shares: "
        "fraction of steps in each mode, for the agents that switch.",
        "",
    ]
    for env, lam in costs.items():
        agents = board.of(env)
        if not agents:
            raise ReportError(f"{STANDARD}/leaderboard.csv has no row of {env}; run the standard suite's family envs")
        body = []
        for agent, m in agents.items():
            scores = {f: analysis.score_at(all_runs, env, agent, f * lam) for f in analysis.LAMBDA_FACTORS}
            at = scores[1.0]
            if not all(
                math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-9) for a, b in zip(at[:3], m["score"][:3], strict=True)
            ):
                raise ReportError(f"{env} {agent}: runs.csv's -mean_time_s - {lam:g} x collision_rate is not the score")
            shares = (
                f"{m['mode_share_timid'].value:.2f} / {m['mode_share_aggressive'].value:.2f}"
                if agent in analysis.SWITCHERS and "mode_share_timid" in m
                else "-"
            )
            n = m["score"].n
            body.append(
                [
                    f"`{agent}`",
                    f"{n} x {board.episodes[(env, agent)] // max(n, 1)}",
                    _ci(m.get("success_rate"), 3),
                    _ci(m.get("collision_rate"), 3),
                    _ci(m.get("mean_time_s"), 2),
                    _ci(scores[0.5], 2),
                    f"**{_ci(at, 2)}**",
                    _ci(scores[2.0], 2),
                    shares,
                ]
            )
        header = ["agent", "seeds x episodes", "success", "collision", "mean time [s]"]
        header += [f"score, lambda/2 = {lam / 2:g} s", f"score, lambda = {lam:g} s", f"score, 2 lambda = {2 * lam:g} s"]
        lines += [f"#### {env}", "", *table([*header, "mode shares (timid / aggressive)"], body), ""]
    lines.append(source_line(src, SOURCES))
    return "\n".join(lines)


@section("family-scripted-checks")
def family_scripted_checks(src: Sources) -> str:
    """Per scenario, what its design promised of the scripted agents, each marked met or MISSED."""
    board = _board(src)
    lines = [
        "At each scenario's `collision_cost_s`, from the IQMs and CIs over seeds of the family table: timid at "
        f"most {analysis.TIMID_MAX_COLLISION} collisions, aggressive at least {analysis.AGGRESSIVE_MIN_COLLISION} "
        f"in at most {analysis.AGGRESSIVE_MAX_TIME_RATIO}x timid's time, the switch rule's score CI above both "
        "modes', the oracle collision-free, best and fastest, and the two modes' score CIs overlapping (neither "
        "alone is best).",
        "",
    ]
    for env in _costs():
        lines += [f"**{env}**", "", *map(_check, analysis.scripted_checks(board.of(env))), ""]
    lines.append(source_line(src, SOURCES))
    return "\n".join(lines)


@section("family-learned-checks")
def family_learned_checks(src: Sources) -> str:
    """Per scenario, ``hrl`` against the baselines and its targets, each marked met or MISSED."""
    board = _board(src)
    lines = [
        "Per scenario, from the family table: `hrl`'s score against each baseline's (met when the CIs are "
        "apart), its collision rate against H-ReIL's own on the scenario (Fig. 3; at least "
        f"{analysis.COLLISION_FLOOR}), its time against timid's, and its largest mode share (at most "
        f"{analysis.MAX_SHARE}); then the every-step `hrl-1` and the price of not knowing the hidden state.",
        "",
    ]
    for env in _costs():
        lines += [f"**{env}**", "", *map(_check, analysis.learned_checks(env, board.of(env))), ""]
    lines.append(source_line(src, SOURCES))
    return "\n".join(lines)


@section("family-hreil")
def family_hreil(src: Sources) -> str:
    """Our agent for each of H-ReIL's systems beside its Fig. 3, per scenario H-ReIL has."""
    board = _board(src)
    body = []
    for env, scenario in HREIL_FIG3.items():
        rows = analysis.hreil_rows(env, board.of(env))
        for r in rows:
            body.append(
                [
                    f"{scenario.name} (`{env}`)",
                    f"{r.system} (`{r.agent}`)",
                    f"{r.theirs[0]:.2f}",
                    "-" if r.ours is None else f"{r.ours[0]:.3f}",
                    f"{r.theirs[1]:.1f}",
                    "-" if r.ours is None else f"{r.ours[1]:.2f}",
                ]
            )
        theirs, ours = analysis.time_ratio(rows, "theirs"), analysis.time_ratio(rows, "ours")
        body.append([f"{scenario.name}", "time ratio aggressive / timid", "", "", f"{theirs:.2f}", f"{ours:.2f}"])
    lines = [
        "H-ReIL's figures are from CARLA with other parameters, read off its Fig. 3 (approximate; "
        '`docs/provenance.md`, "H-ReIL"): compare patterns and ratios, not seconds. Ours: the IQM over seeds '
        "of the family table.",
        "",
        *table(["scenario", "system (our agent)", "H-ReIL collision", "ours", "H-ReIL time [s]", "ours [s]"], body),
        "",
        source_line(src, SOURCES),
    ]
    return "\n".join(lines)


def _names(envs: list[str]) -> str:
    return ", ".join(env.split("/")[1].removesuffix("-v0") for env in envs) or "none"


@section("family-learned-summary")
def family_learned_summary(src: Sources) -> str:
    """Over the scenarios: where ``hrl`` beats each baseline, meets its collision target, is faster than timid."""
    r = analysis.hrl_record(_board(src))
    n = len(r.scenarios)

    def against(agent: str) -> str:
        beats, below = r.beats[agent], r.below[agent]
        overlap = [e for e in r.scenarios if e not in beats and e not in below]
        text = f"`{agent}`: above on {len(beats)} of {n}"
        if overlap:
            text += f", intervals overlapping on {_names(overlap)}"
        if below:
            text += f", below on {_names(below)}"
        return text

    lines = [
        "- `hrl`'s score CI against each baseline's: " + "; ".join(against(b) for b in analysis.BASELINES) + ".",
        f"- Against the hand-written rule: {against('switch-rule')}.",
        f"- Collision rate within H-ReIL's on the scenario (HiddenIntent: its own target) on {len(r.collision_met)} "
        f"of {n}: {_names(r.collision_met)}; not on {_names([e for e in r.scenarios if e not in r.collision_met])}.",
        f"- Mean time below timid's on {len(r.faster_than_timid)} of {n}; largest mode share on any scenario "
        f"{r.largest_share:.2f}.",
        f"- `hrl-1` (a mode every step) has a lower score IQM than `hrl` on {len(r.every_step_lower)} of {n}: "
        f"{_names(r.every_step_lower)}.",
        "",
        source_line(src, SOURCES),
    ]
    return "\n".join(lines)


@section("family-learned-readme")
def family_learned_readme(src: Sources) -> str:
    """README lead of the near-accident results: hrl on every measured scenario of the family."""
    board = _board(src)
    out = []
    costs = _costs()
    for env in costs:
        agents = board.of(env)
        if "hrl" not in agents:
            continue
        hrl = agents["hrl"]
        mode = max(("expert-timid", "expert-aggressive"), key=lambda a: agents[a]["score"].value)
        base = max((b for b in analysis.BASELINES if b in agents), key=lambda b: agents[b]["score"].value)
        checks = [c for c in analysis.learned_checks(env, agents) if c.met is not None]
        missed = [c.text for c in checks if not c.met]
        unmeasured = [b for b in analysis.BASELINES if b not in agents]
        n = hrl["score"].n
        out.append(
            f"- **{env}**: `hrl` score {_ci(hrl['score'], 2)} s against the best single mode "
            f"(`{mode}`) {_ci(agents[mode]['score'], 2)} and the best baseline (`{base}`) "
            f"{_ci(agents[base]['score'], 2)}; collision rate {hrl['collision_rate'].value:.3f}, timid "
            f"{hrl['mode_share_timid'].value:.0%} of the time; {n} seeds x "
            f"{board.episodes[(env, 'hrl')] // max(n, 1)} episodes. Targets: {len(checks) - len(missed)} of "
            f"{len(checks)} met"
            + (f" (missed: {'; '.join(missed)})" if missed else "")
            + (f"; not measured: {', '.join(f'`{b}`' for b in unmeasured)}." if unmeasured else ".")
        )
    if not out:
        raise ReportError(f"{STANDARD} has no hrl cell of the family; run the standard suite's family envs")
    missing = [env for env in costs if "hrl" not in board.of(env)]
    if missing:
        out.append(
            f"- Not yet measured ({len(missing)} of {len(costs)} scenarios): "
            + ", ".join(f"`{env}`" for env in missing)
            + "."
        )
    return (
        "\n".join(out) + "\n\nIQM over training seeds with the runner's stratified-bootstrap 95 % CI; score = -time - "
        "collision_cost_s x collision [s]. Tables, target checks and H-ReIL's Fig. 3 beside them: "
        f"`docs/results/nearaccident.md` (how they were run: `docs/results/family-learned.md`), generated from "
        f"`{STANDARD}/leaderboard.csv`."
    )
