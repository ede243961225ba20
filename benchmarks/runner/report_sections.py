"""The sections of ``drivebench report``: each computes one generated block from committed outputs.

Every headline figure of an (env, agent) comes from the standard run
(``docs/results/standard/``, written by ``drivebench run --suite standard``). Where a
page shows a per-seed t-interval, it is computed here from the same ``runs.csv``, and
the block says which statistic each column is. Racing facts the runner does not
record (gap, overtakes, races with an unfinished car, learned models on the circuit)
are read from the committed outputs of the older protocol pipeline
(``python -m racing.experiments``) and labelled as such.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence

from benchmarks.runner.report import ReportError, Sources, section
from benchmarks.stats import t_interval

STANDARD = "docs/results/standard"
RACING_MODELS = "docs/results/racing/models"
RACING_OLD = "docs/results/racing"
RACING_OLD_COMMAND = ("python -m racing.experiments --seeds 0 1 2 --budget standard --models runs/racing-selected "
                      "--out docs/results/racing --workers 2 --publish docs/results/racing/models")
"""The command that wrote docs/results/racing/*.csv and the published models (2026-12-16, commit 6021cc1)."""
NEAR = "nearaccident/Intersection-v0"
OVAL = "racing/Oval-v0"
IMITATION_BC = ("sac-gail-bc-0.1", "sac-gail-bc-0.5", "ppo-gail-bc-0.1", "ppo-gail-bc-0.5")


# --- reading the committed outputs ------------------------------------------------------------


def _f(value: str | float | None) -> float:
    """A CSV cell as a float; empty and non-numeric cells are NaN."""
    if value is None or value == "":
        return math.nan
    try:
        return float(value)
    except ValueError:
        return math.nan


def runs(src: Sources, env: str) -> list[dict[str, str]]:
    """The successful run rows of ``env`` in ``runs.csv``, in file order."""
    rows = [r for r in src.csv(f"{STANDARD}/runs.csv") if r["env"] == env and r["status"] == "ok"]
    if not rows:
        raise ReportError(f"{STANDARD}/runs.csv has no successful run of {env}")
    return rows


def agents_of(rows: Iterable[Mapping[str, str]]) -> list[str]:
    """Agent names in first-seen order."""
    return list(dict.fromkeys(r["agent"] for r in rows))


def by_agent(rows: Sequence[Mapping[str, str]], agent: str) -> list[Mapping[str, str]]:
    """``agent``'s rows sorted by seed."""
    found = sorted((r for r in rows if r["agent"] == agent), key=lambda r: int(r["seed"]))
    if not found:
        raise ReportError(f"{STANDARD}/runs.csv has no run of agent {agent!r}; known: {', '.join(agents_of(rows))}")
    return found


def column(rows: Sequence[Mapping[str, str]], name: str) -> list[float]:
    """Column ``name`` of ``rows`` as floats."""
    return [_f(r.get(name)) for r in rows]


def command_line(src: Sources) -> str:
    """The invocation that wrote the standard outputs (the last in manifest.json), with its date and commit."""
    manifest = src.json(f"{STANDARD}/manifest.json")
    invocations = manifest.get("invocations") if isinstance(manifest, dict) else None
    if not invocations:
        raise ReportError(f"{STANDARD}/manifest.json has no invocations; it is written by `drivebench run`")
    last = invocations[-1]
    command = " ".join(last["command"])
    date = str(last.get("end") or last.get("start") or "")[:10]
    commit = str((last.get("git") or {}).get("commit", ""))[:7]
    earlier = len(invocations) - 1
    more = f"; {earlier} earlier invocation(s) into the same directory" if earlier else ""
    return f"`{command}` ({date}, commit `{commit}`{more}; all in `{STANDARD}/manifest.json`)"


def source_line(src: Sources, files: str) -> str:
    """The provenance line every standard-run block ends with."""
    return f"Source: {files}, written by {command_line(src)}."


def leaderboard_rows(src: Sources) -> list[dict[str, str]]:
    """Rows of the committed ``leaderboard.csv``."""
    return src.csv(f"{STANDARD}/leaderboard.csv")


def iqm(src: Sources, env: str, agent: str, metric: str) -> float:
    """The leaderboard value (IQM over runs) of one (env, agent, metric)."""
    for r in leaderboard_rows(src):
        if (r["env"], r["agent"], r["metric"]) == (env, agent, metric):
            return _f(r["value"])
    raise ReportError(f"{STANDARD}/leaderboard.csv has no row ({env}, {agent}, {metric})")


# --- formatting -----------------------------------------------------------------------------------


def pct(value: float, digits: int = 1) -> str:
    """A rate as a percentage, ``n/a`` for NaN."""
    return "n/a" if math.isnan(value) else f"{100 * value:.{digits}f} %"


def pm(values: Sequence[float], digits: int = 2, scale: float = 1.0) -> str:
    """``mean ± t half-width`` over the finite ``values``; one value alone has no ±, none is ``n/a``."""
    mean, half = t_interval([v * scale for v in values])
    if math.isnan(mean):
        return "n/a"
    return f"{mean:.{digits}f}" if math.isnan(half) else f"{mean:.{digits}f} ± {half:.{digits}f}"


def mean(values: Sequence[float]) -> float:
    """Mean of the finite values (NaN if none)."""
    return t_interval(values)[0]


def per_seed(values: Sequence[float], fmt: str = "{:.3f}") -> str:
    """Per-seed values joined with `` / ``."""
    return " / ".join("n/a" if math.isnan(v) else fmt.format(v) for v in values)


def table(header: Sequence[str], rows: Iterable[Sequence[str]]) -> list[str]:
    """A Markdown table."""
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(row) + " |" for row in rows]
    return out


# --- the standard leaderboard ----------------------------------------------------------------------


def _board_cell(row: Mapping[str, str]) -> str:
    metric = row["metric"]
    fmt = pct if metric.endswith("_rate") else (lambda v: "n/a" if math.isnan(v) else f"{v:.2f}")
    value, lo, hi = _f(row["value"]), _f(row["ci_low"]), _f(row["ci_high"])
    return fmt(value) if math.isnan(lo) else f"{fmt(value)} [{fmt(lo)}, {fmt(hi)}]"


@section("leaderboard")
def leaderboard(src: Sources) -> str:
    """The README's leaderboard: every env of ``leaderboard.csv`` (mode shares left to the full one)."""
    envs: dict[str, dict[str, dict[str, Mapping[str, str]]]] = {}
    for r in leaderboard_rows(src):
        if r["metric"].startswith("mode_share_"):
            continue
        envs.setdefault(r["env"], {}).setdefault(r["agent"], {})[r["metric"]] = r
    lines = ["Values are interquartile means (IQM) over runs (training seeds), with stratified-bootstrap 95 % "
             "confidence intervals in brackets (`docs/statistics.md`); `runs` is the number of seeds. Rates are of "
             "episodes; racing collisions are per car per race.", ""]
    for env, per_agent in envs.items():
        rows = runs(src, env)
        episodes = sorted({r["episodes"] for r in rows})
        unit = "races" if env.startswith("racing/") else "episodes"
        lines += [f"**{env}** ({'/'.join(episodes)} {unit} per run)", ""]
        metrics = list(dict.fromkeys(m for per in per_agent.values() for m in per))
        body = []
        for agent, per in per_agent.items():
            n = max(int(r["n_runs"]) for r in per.values())
            body.append([agent, str(n), *(_board_cell(per[m]) if m in per else "" for m in metrics)])
        lines += table(["agent", "runs", *metrics], body) + [""]
    lines.append(source_line(src, f"`{STANDARD}/leaderboard.csv`"))
    return "\n".join(lines)


# --- near-accident -----------------------------------------------------------------------------------


def _same_runs(a: Sequence[Mapping[str, str]], b: Sequence[Mapping[str, str]], metrics: Sequence[str]) -> bool:
    return len(a) == len(b) and all(
        ra["seed"] == rb["seed"] and all(_f(ra[m]) == _f(rb[m]) for m in metrics) for ra, rb in zip(a, b, strict=True))


NEAR_METRICS = ("success_rate", "collision_rate", "timeout_rate", "mean_time_s", "mean_return")


@section("nearaccident-hrl")
def nearaccident_hrl(src: Sources) -> str:
    """The sentence that says whether ``hrl`` equals ``coil-aggressive`` on the standard run."""
    rows = runs(src, NEAR)
    hrl, aggressive = by_agent(rows, "hrl"), by_agent(rows, "coil-aggressive")
    share = mean(column(hrl, "mode_share_aggressive"))
    same = _same_runs(hrl, aggressive, NEAR_METRICS)
    verdict = (f"`hrl` equals `coil-aggressive`: on all {len(hrl)} seeds its success, collision and timeout rates, "
               "mean time and mean return are identical to `coil-aggressive`'s"
               if same else "`hrl` differs from `coil-aggressive` on at least one seed")
    return (f"On {NEAR}, {verdict}; its PPO high level chose the aggressive mode in {pct(share)} of steps "
            f"(mean over seeds). Leaderboard mean time (IQM): `hrl` {iqm(src, NEAR, 'hrl', 'mean_time_s'):.2f} s, "
            f"`coil-aggressive` {iqm(src, NEAR, 'coil-aggressive', 'mean_time_s'):.2f} s, `oracle` "
            f"{iqm(src, NEAR, 'oracle', 'mean_time_s'):.2f} s. {source_line(src, f'`{STANDARD}/runs.csv`')}")


def _counts(rows: Sequence[Mapping[str, str]]) -> tuple[int, int, int, int]:
    """Pooled (episodes, successes, collisions, timeouts) over runs."""
    n = s = c = t = 0
    for r in rows:
        e = int(r["episodes"])
        n += e
        s += round(_f(r["success_rate"]) * e)
        c += round(_f(r["collision_rate"]) * e)
        t += round(_f(r["timeout_rate"]) * e)
    return n, s, c, t


def time_ratios(rows: Sequence[Mapping[str, str]], agent: str) -> list[float]:
    """Per seed, ``agent``'s mean time over the oracle's (same seed, so the same start states)."""
    oracle = {r["seed"]: _f(r["mean_time_s"]) for r in by_agent(rows, "oracle")}
    return [_f(r["mean_time_s"]) / oracle.get(r["seed"], math.nan) for r in by_agent(rows, agent)]


@section("nearaccident-seeds")
def nearaccident_seeds(src: Sources) -> str:
    """Per-seed t-intervals of every near-accident agent, from ``runs.csv``."""
    rows = runs(src, NEAR)
    body = []
    for agent in agents_of(rows):
        rs = by_agent(rows, agent)
        n, s, c, t = _counts(rs)
        shares = [mean(column(rs, f"mode_share_{m}")) for m in ("timid", "normal", "aggressive")]
        body.append([
            agent, str(len(rs)),
            pm(column(rs, "success_rate"), 1, 100), pm(column(rs, "collision_rate"), 1, 100),
            pm(column(rs, "timeout_rate"), 1, 100), f"{n} ({s}/{c}/{t})",
            f"{100 * min(column(rs, 'success_rate')):.1f} / {100 * max(column(rs, 'collision_rate')):.1f}",
            pm(column(rs, "mean_time_s")), pm(time_ratios(rows, agent)), pm(column(rs, "mean_return")),
            "–" if all(math.isnan(x) for x in shares) else "/".join(f"{x:.2f}" for x in shares),
        ])
    lines = [
        "Columns 3-5 and 8-10: mean over seeds ± half-width of the 95 % Student-t interval (t with seeds - 1 "
        "degrees of freedom; \"± 0.0\" means every seed gave the same value). \"episodes\": pooled over seeds "
        "(successes/collisions/timeouts). \"worst seed\": the lowest success and highest collision rate of one "
        "seed. \"time / oracle\": per seed, the agent's mean time over the oracle's mean time on the same start "
        "states (all episodes). Mode shares: mean fraction of steps in timid/normal/aggressive. The leaderboard's "
        "headline figures are IQMs of the same runs.", "",
        *table(["agent", "seeds", "success %", "collision %", "timeout %", "episodes (succ/coll/timeout)",
                "worst seed succ % / coll %", "mean time s", "time / oracle", "return", "mode shares T/N/A"], body),
        "", source_line(src, f"`{STANDARD}/runs.csv`"),
    ]
    return "\n".join(lines)


def collision_upper_bound(collisions: int, episodes: int, confidence: float = 0.95) -> float:
    """One-sided Clopper-Pearson upper bound on a collision rate from ``collisions`` of ``episodes``."""
    from scipy import stats

    if collisions >= episodes:
        return 1.0
    return float(stats.beta.ppf(confidence, collisions + 1, episodes - collisions))


HRL_TIME_RATIO_TARGET = 1.25
"""The project's target for ``hrl``: at most 1.25x the oracle's mean time, with no collision."""


@section("nearaccident-targets")
def nearaccident_targets(src: Sources) -> str:
    """``hrl`` against its targets: collisions per seed, pooled upper bound, time ratio per seed."""
    rows = runs(src, NEAR)
    hrl = by_agent(rows, "hrl")
    n, s, c, _ = _counts(hrl)
    ratios = time_ratios(rows, "hrl")
    met = all(_f(r["collision_rate"]) == 0 for r in hrl) and all(x <= HRL_TIME_RATIO_TARGET for x in ratios)
    seeds = len(hrl)
    lines = [
        f"- **`hrl`: {'met on every seed' if met else 'not met on every seed'}.** {s} successes and {c} collisions in "
        f"{n} episodes ({seeds} seeds; one-sided Clopper-Pearson 95 % upper bound on the collision rate "
        f"{pct(collision_upper_bound(c, n))}). Time ratio to the oracle per seed: {per_seed(ratios)} "
        f"(mean ± 95 % t half-width {pm(ratios)}; target {HRL_TIME_RATIO_TARGET}).",
    ]
    hrl5 = by_agent(rows, "hrl-5")
    lines.append("- `hrl-5` (H-ReIL's 0.5 s interval) gives " + (
        "the same numbers on every seed." if _same_runs(hrl, hrl5, NEAR_METRICS) else "different numbers: see the table."))
    lines += ["", source_line(src, f"`{STANDARD}/runs.csv`")]
    return "\n".join(lines)


@section("nearaccident-vs-report")
def nearaccident_vs_report(src: Sources) -> str:
    """The seed report's claims beside our measurement of the matching agent."""
    from nearaccident.experiments import REPORT_CLAIMS

    rows = runs(src, NEAR)
    body = []
    for claim in REPORT_CLAIMS:
        rs = by_agent(rows, claim.agent)
        n, s, c, t = _counts(rs)
        ours = "/".join(f"{100 * mean(column(rs, k)):.1f}" for k in ("success_rate", "collision_rate", "timeout_rate"))
        body.append([claim.system, claim.claim, f"`{claim.agent}` {ours} ({s}/{c}/{t} of {n})",
                     f"{mean(column(rs, 'mean_time_s')):.2f}"])
    lines = ["The report's figures are its own claims (one run of 100 episodes; see `docs/provenance.md`); ours are "
             "means over seeds of the standard run, with pooled episode counts.", "",
             *table(["system", "report: success / collision / timeout %", "ours: success / collision / timeout % "
                     "(episodes)", "ours: mean time s"], body),
             "", source_line(src, f"`{STANDARD}/runs.csv`")]
    return "\n".join(lines)


@section("nearaccident-findings")
def nearaccident_findings(src: Sources) -> str:
    """The numbers the "where we disagree" list rests on, each computed from ``runs.csv``."""
    rows = runs(src, NEAR)

    def m(agent: str, col: str) -> float:
        return mean(column(by_agent(rows, agent), col))

    ppo_is_ft = _same_runs(by_agent(rows, "ppo"), by_agent(rows, "full-throttle"), NEAR_METRICS)
    scratch, ft = by_agent(rows, "hrl-scratch"), by_agent(rows, "full-throttle")
    same_outcomes = sum(_f(a["success_rate"]) == _f(b["success_rate"]) and _f(a["collision_rate"]) == _f(b["collision_rate"])
                        for a, b in zip(scratch, ft, strict=True))
    n, s, _, _ = _counts(by_agent(rows, "oracle"))
    lines = [
        f"- Mean times (means over seeds): `hrl` {m('hrl', 'mean_time_s'):.2f} s, `expert-normal` "
        f"{m('expert-normal', 'mean_time_s'):.2f} s, `oracle` {m('oracle', 'mean_time_s'):.2f} s; the report's "
        "system claims 6.42 s.",
        f"- `ppo` ({pct(m('ppo', 'success_rate'))} success, {pct(m('ppo', 'collision_rate'))} collisions) "
        + ("is identical to `full-throttle` on every seed." if ppo_is_ft else "differs from `full-throttle`."),
        f"- `hrl-scratch` ({pct(m('hrl-scratch', 'success_rate'))} success, "
        f"{pct(m('hrl-scratch', 'collision_rate'))} collisions) has `full-throttle`'s success and collision rates "
        f"on {same_outcomes} of {len(ft)} seeds; its high level chose timid in "
        f"{pct(m('hrl-scratch', 'mode_share_timid'))} of steps.",
        f"- `oracle`: {s} of {n} episodes succeed, {m('oracle', 'mean_time_s'):.2f} s; `full-throttle`: "
        f"{pct(m('full-throttle', 'success_rate'))} success, {m('full-throttle', 'mean_time_s'):.2f} s.",
        "", source_line(src, f"`{STANDARD}/runs.csv`"),
    ]
    return "\n".join(lines)


# --- racing --------------------------------------------------------------------------------------------


def _paper(agent: str) -> str:
    from racing.experiments import PAPER_TABLE_I

    p = PAPER_TABLE_I.get(agent)
    return f"{p['border_collisions']} / {p['car_collisions']} / {p['race_time_s']} s" if p else "-"


@section("racing-table-i")
def racing_table_i(src: Sources) -> str:
    """Table I on the oval from the standard run, per-seed t-intervals, beside the paper's."""
    rows = runs(src, OVAL)
    body = []
    for agent in agents_of(rows):
        rs = by_agent(rows, agent)
        body.append([agent, str(len(rs)), pm(column(rs, "border_collisions")), pm(column(rs, "car_collisions")),
                     pm(column(rs, "race_time_s"), 1), pm(column(rs, "lap_time_s"), 1),
                     pm(column(rs, "dnf_rate"), 1, 100), pm(column(rs, "mean_return"), 1), _paper(agent)])
    episodes = "/".join(sorted({r["episodes"] for r in rows}))
    lines = [
        f"Mean over training seeds ± half-width of the 95 % Student-t interval; each seed's value is its mean over "
        f"{episodes} races of 5 laps, every car driven by the model. Collisions are per car per race. Race and lap "
        "time are means over the seeds where a car finished (a value without ± is one seed; n/a: no car finished). "
        "DNF %: cars that did not finish. With 3 seeds the mean equals the leaderboard's IQM. \"paper\": the racing "
        "paper's Table I (border / car collisions / race time, on its own track; `docs/provenance.md`).", "",
        *table(["model", "seeds", "border coll./race", "car coll./race", "race time [s]", "lap time [s]", "DNF %",
                "return", "paper: border / car / time"], body),
        "", source_line(src, f"`{STANDARD}/runs.csv`"),
    ]
    return "\n".join(lines)


def sac_ppo_ratios(src: Sources) -> tuple[list[int], list[float]]:
    """Seeds with a finished race for both, and per seed the SAC/PPO mean race-time ratio on the oval."""
    rows = runs(src, OVAL)
    sac = {int(r["seed"]): _f(r["race_time_s"]) for r in by_agent(rows, "sac")}
    ppo = {int(r["seed"]): _f(r["race_time_s"]) for r in by_agent(rows, "ppo")}
    seeds = sorted(s for s in sac if s in ppo and math.isfinite(sac[s]) and math.isfinite(ppo[s]))
    return seeds, [sac[s] / ppo[s] for s in seeds]


@section("racing-ratio")
def racing_ratio(src: Sources) -> str:
    """The SAC/PPO race-time ratio per seed and its t-interval, against the paper's."""
    from racing.experiments import PAPER_SAC_PPO_RATIO

    seeds, values = sac_ppo_ratios(src)
    m, half = t_interval(values)
    body = [[str(s), f"{v:.3f}"] for s, v in zip(seeds, values, strict=True)]
    body.append(["mean ± 95 % t half-width", f"**{m:.3f} ± {half:.3f}** (paper: {PAPER_SAC_PPO_RATIO:.3f})"])
    includes_one = m - half <= 1 <= m + half
    paper_in = m - half <= PAPER_SAC_PPO_RATIO <= m + half
    lines = [*table(["seed", "SAC / PPO race time"], body), "",
             f"The interval ({m - half:.3f}-{m + half:.3f}) {'includes' if includes_one else 'excludes'} 1 and "
             f"{'includes' if paper_in else 'excludes'} the paper's {PAPER_SAC_PPO_RATIO:.3f}. Each seed's value is "
             "`sac` seed t's mean race time over `ppo` seed t's.", "", source_line(src, f"`{STANDARD}/runs.csv`")]
    return "\n".join(lines)


def _timings(src: Sources, agent: str, seeds: Sequence[int]) -> list[dict]:
    out = []
    for s in seeds:
        doc = src.json(f"{RACING_MODELS}/{agent}_s{s}/timings.json")
        if not isinstance(doc, dict):
            raise ReportError(f"{RACING_MODELS}/{agent}_s{s}/timings.json is not a JSON object")
        out.append(doc)
    return out


def _racing_seeds(src: Sources, agent: str) -> list[int]:
    return [int(r["seed"]) for r in by_agent(runs(src, OVAL), agent)]


@section("racing-sac-bar")
def racing_sac_bar(src: Sources) -> str:
    """``sac`` against the benchmark's bar: every car finishes, at most 0.1 border contacts per lap, 30 min."""
    rs = by_agent(runs(src, OVAL), "sac")
    seeds = [int(r["seed"]) for r in rs]
    per_lap = [b / 5 for b in column(rs, "border_collisions")]  # 5-lap races
    dnf = column(rs, "dnf_rate")
    ts = _timings(src, "sac", seeds)
    learn = [t.get("learn_s", math.nan) / 60 for t in ts]
    select = [t.get("select_s", math.nan) / 60 for t in ts]
    clean = sum(x <= 0.1 for x in per_lap)
    lines = [
        f"- Cars not finishing, per seed: {per_seed(dnf, '{:.1%}')} of car-races.",
        f"- Border contacts per lap (border collisions per car per race / 5 laps), per seed: {per_seed(per_lap)}; "
        f"mean {mean(per_lap):.3f}; {clean} of {len(per_lap)} seeds at or under 0.1.",
        f"- Training time (`timings.json` of the published models), per seed: learning {per_seed(learn, '{:.1f}')} "
        f"min, checkpoint selection {per_seed(select, '{:.1f}')} min as recorded (contended: see below).",
        "", source_line(src, f"`{STANDARD}/runs.csv` and `{RACING_MODELS}/sac_s*/timings.json`"),
    ]
    return "\n".join(lines)


@section("racing-training")
def racing_training(src: Sources) -> str:
    """Per learned agent: learning and selection minutes and the checkpoint kept, from the models' ``timings.json``."""
    rows = runs(src, OVAL)
    body = []
    for agent in agents_of(rows):
        if agent in ("heuristic", "random"):
            continue
        seeds = _racing_seeds(src, agent)
        ts = _timings(src, agent, seeds)
        learn = [t.get("learn_s", math.nan) / 60 for t in ts]
        select = [t.get("select_s", math.nan) / 60 for t in ts]
        kept = " / ".join(f"{int(t['selected_timesteps']):,}" if t.get("selected_timesteps") else "final" for t in ts)
        body.append([f"`{agent}`", f"{int(ts[0].get('timesteps', 0)):,}", per_seed(learn, "{:.1f}"),
                     per_seed(select, "{:.1f}"), kept])
    lines = ["Per run, seeds 0 / 1 / 2, minutes as recorded by `racing.training.train_agent` in each published "
             "model's `timings.json` (learn = `model.learn`, select = racing the candidate checkpoints; trained two "
             "at a time on the shared 2-core machine, so the times are contended).", "",
             *table(["agent", "transitions", "learn [min]", "select [min]", "checkpoint kept"], body), "",
             f"Source: `{RACING_MODELS}/*/timings.json`, written by `{RACING_OLD_COMMAND}`."]
    return "\n".join(lines)


@section("racing-curve-phases")
def racing_curve_phases(src: Sources) -> str:
    """Training return early and late in training, mean over seeds, from the published models' curves."""
    from racing.experiments import curve_phases

    rows = runs(src, OVAL)
    body = []
    for agent in agents_of(rows):
        if agent in ("heuristic", "random"):
            continue
        phases = curve_phases([agent], _racing_seeds(src, agent), src.path(RACING_MODELS))
        if not phases:
            raise ReportError(f"{RACING_MODELS}/{agent}_s*/training_curve.csv: no training curve")
        body.append([f"`{agent}`", str(len(phases)),
                     f"{mean([p['early_return'] for p in phases]):.1f}", f"{mean([p['late_return'] for p in phases]):.1f}",
                     per_seed([p["early_return"] for p in phases], "{:.1f}"),
                     per_seed([p["late_return"] for p in phases], "{:.1f}")])
    lines = ["Training return per car-episode (extrinsic reward only) in the first third and the last fifth of each "
             "run (`racing.experiments.curve_phases`), mean over seeds and per seed.", "",
             *table(["agent", "seeds", "early", "late", "early per seed", "late per seed"], body), "",
             f"Source: `{RACING_MODELS}/*/training_curve.csv`, written by `{RACING_OLD_COMMAND}`."]
    return "\n".join(lines)


@section("racing-bc-losses")
def racing_bc_losses(src: Sources) -> str:
    """The imitation loss of the BC agents, first and last BC round, per seed."""
    seeds = _racing_seeds(src, IMITATION_BC[0])
    body = []
    for s in seeds:
        cells = [str(s)]
        for agent in IMITATION_BC:
            (t,) = _timings(src, agent, [s])
            losses = t.get("bc_losses")
            if not losses:
                raise ReportError(f"{RACING_MODELS}/{agent}_s{s}/timings.json has no bc_losses")
            cells.append(f"{losses[0]:.2f} -> {losses[-1]:.2f}")
        body.append(cells)
    lines = ["Imitation loss on the demonstrations (nats per action), first -> last BC round, from each published "
             "model's `timings.json` `bc_losses`:", "",
             *table(["seed", *(f"`{a}`" for a in IMITATION_BC)], body), "",
             f"Source: `{RACING_MODELS}/*/timings.json`, written by `{RACING_OLD_COMMAND}`."]
    return "\n".join(lines)


def _old_summary(src: Sources, track: str) -> list[dict[str, str]]:
    rows = [r for r in src.csv(f"{RACING_OLD}/summary.csv") if r["track"] == track]
    if not rows:
        raise ReportError(f"{RACING_OLD}/summary.csv has no {track} rows")
    return rows


def _old(r: Mapping[str, str], name: str, digits: int = 2) -> str:
    m, h = _f(r[name]), _f(r[f"{name}_ci95"])
    if math.isnan(m):
        return "n/a"
    return f"{m:.{digits}f}" if math.isnan(h) else f"{m:.{digits}f} ± {h:.{digits}f}"


HISTORICAL = ("**Historical, from the older protocol pipeline**: `racing.protocol` on the same published models, run "
              f"by `{RACING_OLD_COMMAND}` (2026-12-16, commit `6021cc1`), which records what the runner does not. "
              "Mean over training seeds ± 95 % t half-width. Its headline columns (race times, collisions) are not "
              "repeated here: those are Table I above, from the standard run.")


@section("racing-protocol-extras")
def racing_protocol_extras(src: Sources) -> str:
    """Gap, overtakes and races with an unfinished car on the oval, from the older protocol run."""
    body = [[r["agent"], r["seeds"], _old(r, "races_not_finished", 1), _old(r, "border_collisions_per_lap", 3),
             _old(r, "overtakes", 1), _old(r, "gap_m", 1)] for r in _old_summary(src, "oval")]
    lines = [HISTORICAL, "",
             *table(["model", "seeds", "races not finished (of 20)", "border/lap", "overtakes/race", "gap [m]"], body),
             "", f"Source: `{RACING_OLD}/summary.csv`."]
    return "\n".join(lines)


@section("racing-circuit")
def racing_circuit(src: Sources) -> str:
    """The oval-trained models raced on the circuit, from the older protocol run (the runner races only scripted agents there)."""
    rows = [r for r in _old_summary(src, "circuit") if r["agent"] != "heuristic"]
    body = [[r["agent"], r["seeds"], _old(r, "border_collisions"), _old(r, "car_collisions"), _old(r, "dnf"),
             _old(r, "races_not_finished", 1), _old(r, "lap_time_s", 1)] for r in rows]
    finished = [r["agent"] for r in rows if _f(r["dnf"]) < 5]
    verdict = ("No oval-trained model finishes a race on the circuit: every car of every model is a DNF in every race."
               if not finished else f"Models with a finishing car: {', '.join(finished)}.")
    lines = [HISTORICAL.replace("Table I above", "the leaderboard"), "",
             *table(["model", "seeds", "border coll./race", "car coll./race", "DNF cars/race (of 5)",
                     "races not finished (of 20)", "lap time [s]"], body),
             "", verdict, "", f"Source: `{RACING_OLD}/summary.csv`."]
    return "\n".join(lines)


@section("racing-readme")
def racing_readme(src: Sources) -> str:
    """The README's racing findings: leaderboard figures (IQM) and the SAC/PPO ratio."""
    rows = runs(src, OVAL)

    def v(agent: str, metric: str) -> float:
        return iqm(src, OVAL, agent, metric)

    seeds, ratios = sac_ppo_ratios(src)
    never = [a for a in agents_of(rows) if all(x == 1.0 for x in column(by_agent(rows, a), "dnf_rate"))]
    lines = [
        f"- `sac` and `ppo` both race: {v('sac', 'race_time_s'):.2f} s and {v('ppo', 'race_time_s'):.2f} s per 5-lap "
        f"race, against {v('heuristic', 'race_time_s'):.2f} s for the scripted `heuristic` (leaderboard IQMs). The "
        f"SAC/PPO race-time ratio is {pm(ratios, 3)} (per seed {per_seed(ratios)}; paper 0.906).",
        f"- Border collisions per car per race: `sac` {v('sac', 'border_collisions'):.2f}, `ppo` "
        f"{v('ppo', 'border_collisions'):.2f}; car collisions {v('sac', 'car_collisions'):.2f} and "
        f"{v('ppo', 'car_collisions'):.2f}.",
        f"- Fastest learned model: `{min((a for a in agents_of(rows) if a not in ('heuristic',)), key=lambda a: _nan_last(v(a, 'race_time_s')))}`. "
        f"No car finished a race on any seed: {', '.join(f'`{a}`' for a in never)}.",
        "", source_line(src, f"`{STANDARD}/leaderboard.csv` and `runs.csv`"),
    ]
    return "\n".join(lines)


def _nan_last(x: float) -> float:
    return math.inf if math.isnan(x) else x


# --- perf --------------------------------------------------------------------------------------------


def perf_block(src: Sources, suite: str) -> str:
    """The table of one ``drivebench perf SUITE --out docs/results/perf/SUITE.json`` file."""
    rel = f"docs/results/perf/{suite}.json"
    doc = src.json(rel)
    try:
        rows, ratios, command = doc["rows"], doc.get("ratios", []), doc["command"]  # type: ignore[index]
        date, repeats, machine = doc.get("date", ""), doc.get("repeats", ""), doc.get("machine", {})  # type: ignore[union-attr]
        body = [[f"{r['label']}", f"{float(r['steps_per_s']):,.0f}", str(r["unit"])] for r in rows]
        body += [[f"ratio: {q['name']} ({q['numerator']} / {q['denominator']})", f"**{float(q['median']):.1f}x**",
                  "per repeat " + ", ".join(f"{float(x):.1f}" for x in q.get("per_repeat", []))] for q in ratios]
    except (KeyError, TypeError, ValueError) as exc:
        raise ReportError(f"{rel} does not have the perf schema (rows with label, steps_per_s, unit; ratios with "
                          f"name, numerator, denominator, median): {exc!r}; rewrite it with `drivebench perf {suite} "
                          f"--out {rel}`") from exc
    where = ", ".join(f"{k} {v}" for k, v in machine.items()) if isinstance(machine, dict) else str(machine)
    lines = [*table(["measured", "median", "unit"], body), "",
             f"Median of {repeats} repeats, measured {str(date)[:10]} on {where or 'an unrecorded machine'} by "
             f"`{command}`. Source: `{rel}`."]
    return "\n".join(lines)


@section("perf-nearaccident")
def perf_nearaccident(src: Sources) -> str:
    """The near-accident env's speed against stock highway-env."""
    return perf_block(src, "nearaccident")


@section("perf-racing")
def perf_racing(src: Sources) -> str:
    """The racing env's speed, batched lidar against one pymunk query per ray."""
    return perf_block(src, "racing")
