"""``drivebench report`` sections of the seed scenario's results (``nearaccident/Intersection-v0``).

Every figure comes from the standard run's ``docs/results/standard/runs.csv``
(``drivebench run --suite standard``). The leaderboard's headline figure is the IQM
over seeds; these sections add the mean over seeds with its 95 % t-interval, from the
same runs, and say which statistic each column is.
"""

from __future__ import annotations

import math

from benchmarks.report import (
    STANDARD,
    ReportError,
    Sources,
    agents_of,
    by_agent,
    column,
    iqm,
    mean,
    number,
    pct,
    per_seed,
    pm,
    runs,
    section,
    source_line,
    table,
)
from nearaccident.analysis import HRL_TIME_RATIO_TARGET, counts, hrl_target, same_outcome_seeds, same_runs, time_ratios
from nearaccident.papers import REPORT_CLAIMS, REPORT_FIGURES

NEAR = "nearaccident/Intersection-v0"


@section("nearaccident-hrl")
def nearaccident_hrl(src: Sources) -> str:
    """The sentence that says whether ``hrl`` equals ``coil-aggressive`` on the standard run."""
    rows = runs(src, NEAR)
    hrl, aggressive = by_agent(rows, "hrl"), by_agent(rows, "coil-aggressive")
    share = mean(column(hrl, "mode_share_aggressive"))
    same = same_runs(hrl, aggressive)
    verdict = (
        f"`hrl` equals `coil-aggressive`: on all {len(hrl)} seeds its success, collision and timeout rates, "
        "mean time and mean return are identical to `coil-aggressive`'s"
        if same
        else "`hrl` differs from `coil-aggressive` on at least one seed"
    )
    return (
        f"On {NEAR}, {verdict}; its PPO high level chose the aggressive mode in {pct(share)} of steps "
        f"(mean over seeds). Leaderboard mean time (IQM): `hrl` {iqm(src, NEAR, 'hrl', 'mean_time_s'):.2f} s, "
        f"`coil-aggressive` {iqm(src, NEAR, 'coil-aggressive', 'mean_time_s'):.2f} s, `oracle` "
        f"{iqm(src, NEAR, 'oracle', 'mean_time_s'):.2f} s. {source_line(src, f'`{STANDARD}/runs.csv`')}"
    )


@section("nearaccident-seeds")
def nearaccident_seeds(src: Sources) -> str:
    """Per-seed t-intervals of every near-accident agent, from ``runs.csv``."""
    rows = runs(src, NEAR)
    body = []
    for agent in agents_of(rows):
        rs = by_agent(rows, agent)
        k = counts(rs)
        shares = [mean(column(rs, f"mode_share_{m}")) for m in ("timid", "normal", "aggressive")]
        body.append(
            [
                agent,
                str(len(rs)),
                pm(column(rs, "success_rate"), 1, 100),
                pm(column(rs, "collision_rate"), 1, 100),
                pm(column(rs, "timeout_rate"), 1, 100),
                f"{k.episodes} ({k.successes}/{k.collisions}/{k.timeouts})",
                f"{100 * min(column(rs, 'success_rate')):.1f} / {100 * max(column(rs, 'collision_rate')):.1f}",
                pm(column(rs, "mean_time_s")),
                pm(time_ratios(rows, agent)),
                pm(column(rs, "mean_return")),
                "–" if all(math.isnan(x) for x in shares) else "/".join(f"{x:.2f}" for x in shares),
            ]
        )
    lines = [
        "Columns 3-5 and 8-10: mean over seeds ± half-width of the 95 % Student-t interval (t with seeds - 1 "
        'degrees of freedom; "± 0.0" means every seed gave the same value). "episodes": pooled over seeds '
        '(successes/collisions/timeouts). "worst seed": the lowest success and highest collision rate of one '
        "seed. \"time / oracle\": per seed, the agent's mean time over the oracle's mean time on the same start "
        "states (all episodes). Mode shares: mean fraction of steps in timid/normal/aggressive. The leaderboard's "
        "headline figures are IQMs of the same runs.",
        "",
        *table(
            [
                "agent",
                "seeds",
                "success %",
                "collision %",
                "timeout %",
                "episodes (succ/coll/timeout)",
                "worst seed succ % / coll %",
                "mean time s",
                "time / oracle",
                "return",
                "mode shares T/N/A",
            ],
            body,
        ),
        "",
        source_line(src, f"`{STANDARD}/runs.csv`"),
    ]
    return "\n".join(lines)


@section("nearaccident-targets")
def nearaccident_targets(src: Sources) -> str:
    """``hrl`` against its targets: collisions per seed, pooled upper bound, time ratio per seed."""
    rows = runs(src, NEAR)
    hrl = by_agent(rows, "hrl")
    got = hrl_target(rows)
    k = got.counts
    lines = [
        f"- **`hrl`: {'met on every seed' if got.met else 'not met on every seed'}.** {k.successes} successes and "
        f"{k.collisions} collisions in {k.episodes} episodes ({len(hrl)} seeds; one-sided Clopper-Pearson 95 % upper "
        f"bound on the collision rate {pct(got.collision_bound)}). Time ratio to the oracle per seed: "
        f"{per_seed(got.ratios)} (mean ± 95 % t half-width {pm(got.ratios)}; target {HRL_TIME_RATIO_TARGET}).",
    ]
    hrl1 = by_agent(rows, "hrl-1")
    lines.append(
        "- `hrl-1` (a mode every step, the seed report's system) gives "
        + ("the same numbers on every seed." if same_runs(hrl, hrl1) else "different numbers: see the table.")
    )
    lines += ["", source_line(src, f"`{STANDARD}/runs.csv`")]
    return "\n".join(lines)


@section("nearaccident-vs-report")
def nearaccident_vs_report(src: Sources) -> str:
    """The seed report's claims beside our measurement of the matching agent."""
    rows = runs(src, NEAR)
    body = []
    for claim in REPORT_CLAIMS:
        rs = by_agent(rows, claim.agent)
        k = counts(rs)
        ours = "/".join(f"{100 * mean(column(rs, k)):.1f}" for k in ("success_rate", "collision_rate", "timeout_rate"))
        body.append(
            [
                claim.system,
                claim.claim,
                f"`{claim.agent}` {ours} ({k.successes}/{k.collisions}/{k.timeouts} of {k.episodes})",
                f"{mean(column(rs, 'mean_time_s')):.2f}",
            ]
        )
    lines = [
        "The report's figures are its own claims (each with its source in `nearaccident/papers.py`, see "
        "`docs/provenance.md`); ours are "
        "means over seeds of the standard run, with pooled episode counts.",
        "",
        *table(
            [
                "system",
                "report: success / collision / timeout %",
                "ours: success / collision / timeout % (episodes)",
                "ours: mean time s",
            ],
            body,
        ),
        "",
        source_line(src, f"`{STANDARD}/runs.csv`"),
    ]
    return "\n".join(lines)


@section("nearaccident-findings")
def nearaccident_findings(src: Sources) -> str:
    """The numbers the "where we disagree" list rests on, each computed from ``runs.csv``."""
    rows = runs(src, NEAR)

    def m(agent: str, col: str) -> float:
        return mean(column(by_agent(rows, agent), col))

    ppo_is_ft = same_runs(by_agent(rows, "ppo"), by_agent(rows, "full-throttle"))
    scratch, ft = by_agent(rows, "hrl-scratch"), by_agent(rows, "full-throttle")
    same_outcomes = same_outcome_seeds(scratch, ft)
    oracle = counts(by_agent(rows, "oracle"))
    claimed_time = next(c.time for c in REPORT_CLAIMS if c.agent == "hrl-1")
    lines = [
        f"- Mean times (means over seeds): `hrl` {m('hrl', 'mean_time_s'):.2f} s, `hrl-1` (the report's system) "
        f"{m('hrl-1', 'mean_time_s'):.2f} s, `expert-normal` "
        f"{m('expert-normal', 'mean_time_s'):.2f} s, `oracle` {m('oracle', 'mean_time_s'):.2f} s; the report "
        f"claims {claimed_time} for its system.",
        f"- `ppo` ({pct(m('ppo', 'success_rate'))} success, {pct(m('ppo', 'collision_rate'))} collisions) "
        + ("is identical to `full-throttle` on every seed." if ppo_is_ft else "differs from `full-throttle`."),
        f"- `hrl-scratch` ({pct(m('hrl-scratch', 'success_rate'))} success, "
        f"{pct(m('hrl-scratch', 'collision_rate'))} collisions) has `full-throttle`'s success and collision rates "
        f"on {same_outcomes} of {len(ft)} seeds; its high level chose timid in "
        f"{pct(m('hrl-scratch', 'mode_share_timid'))} of steps.",
        f"- `oracle`: {oracle.successes} of {oracle.episodes} episodes succeed, {m('oracle', 'mean_time_s'):.2f} s; `full-throttle`: "
        f"{pct(m('full-throttle', 'success_rate'))} success, {m('full-throttle', 'mean_time_s'):.2f} s.",
        "",
        source_line(src, f"`{STANDARD}/runs.csv`"),
    ]
    return "\n".join(lines)


NEAR_MODELS = "docs/results/nearaccident/models/Intersection-v0"


def _hrl_models(src: Sources) -> list[tuple[str, dict, list[dict[str, str]]]]:
    """Per published ``hrl`` seed, in seed order: (seed, its ``expert_data.json``, its ``coil_loss.csv`` rows)."""
    import re

    models = sorted(
        (p for p in src.path(NEAR_MODELS).glob("hrl_s*") if re.fullmatch(r"hrl_s\d+", p.name)),
        key=lambda p: int(p.name[5:]),
    )
    if not models:
        raise ReportError(f"{NEAR_MODELS} has no hrl_s<seed> model directory")
    out = []
    for model in models:
        rel = f"{NEAR_MODELS}/{model.name}"
        data = src.json(f"{rel}/expert_data.json")
        losses = src.csv(f"{rel}/coil_loss.csv")
        if not isinstance(data, dict) or not losses:
            raise ReportError(f"{rel}: expert_data.json must be an object and coil_loss.csv have rows")
        out.append((model.name[5:], data, losses))
    return out


@section("nearaccident-report-figures")
def nearaccident_report_figures(src: Sources) -> str:
    """The seed report's other figures about its system beside ours, where the committed outputs give one."""
    models = _hrl_models(src)
    hrl1 = by_agent(runs(src, NEAR), "hrl-1")  # the report's system: a mode every step
    best = [min(number(r["val_loss"]) for r in losses) for _, _, losses in models]
    ours = {
        "samples": f"{mean([d['samples'] for _, d, _ in models]):,.0f} (mean over the {len(models)} published seeds)",
        "coil_mse": f"{mean(best):.3f} (best epoch, mean over seeds; our labels)",
        "timid_share": f"{pct(mean(column(hrl1, 'mode_share_timid')))} (`hrl-1`, mean over seeds)",
        "pipeline_time": "not in the committed outputs (see Compute below)",
    }
    body = [[f.what, f.value, ours[f.key], f.source] for f in REPORT_FIGURES]
    lines = [
        *table(["figure", "the report", "ours", "where the report states it"], body),
        "",
        f"Source: `{NEAR_MODELS}/hrl_s*/` (`expert_data.json`, `coil_loss.csv`) and `{STANDARD}/runs.csv`; "
        "the report's figures from `nearaccident/papers.py`.",
    ]
    return "\n".join(lines)


@section("nearaccident-expert-data")
def nearaccident_expert_data(src: Sources) -> str:
    """Per seed: the expert data and the CoIL fit of the published ``hrl`` models."""
    body = []
    for seed, data, losses in _hrl_models(src):
        outcomes = data.get("rollout_outcomes", {})
        best = min(losses, key=lambda r: number(r["val_loss"]))
        body.append(
            [
                seed,
                str(data["episodes"]),
                f"{data['episode_samples']:,}",
                f"{data.get('synthetic_samples', 0):,}",
                f"{data['samples']:,}",
                "/".join(str(outcomes.get(k, 0)) for k in ("success", "collision", "timeout")),
                str(len(losses)),
                f"{number(best['val_loss']):.3f} (epoch {best['epoch']})",
                f"{number(best['const_val_loss']):.3f}",
            ]
        )
    lines = [
        "Per seed, from each published `hrl` model's `expert_data.json` and `coil_loss.csv` (every seed "
        "published so far):",
        "",
        *table(
            [
                "seed",
                "episodes",
                "episode samples",
                "synthetic samples",
                "samples",
                "rollouts succ/coll/timeout",
                "CoIL epochs",
                "best validation MSE",
                "constant predictor's MSE",
            ],
            body,
        ),
        "",
        f"Source: `{NEAR_MODELS}/hrl_s*/`, trained by the standard near-accident sweep and published by "
        f"`drivebench publish` (commands in `docs/results/nearaccident/models/README.md`, each model's own in its "
        "`provenance.json`).",
    ]
    return "\n".join(lines)
