"""Statistics, comparisons and verdicts on the scenario family, from the runner's outputs.

Everything here reads the rows of a results directory's ``leaderboard.csv`` (the
runner's IQM over seeds with its stratified-bootstrap 95 % CI) and ``runs.csv`` (one
row per run), keeps the family's scenarios (:data:`nearaccident.family.FAMILY_ENV_IDS`)
and returns numbers and verdicts; ``nearaccident.report.family`` places them in pages
and ``nearaccident.family.plots`` draws them.

- :func:`read_board`: every (scenario, agent) with its metrics and episode count.
- :func:`score_at`: the score at another collision cost, per seed from ``runs.csv``, with
  the leaderboard's own statistic (at the scenario's cost it is the leaderboard's score).
- :func:`scripted_checks`: what each scenario was designed to show with the scripted agents.
- :func:`learned_checks`: ``hrl`` against the baselines, its collision target, timid's
  time, its mode shares, and the price of not knowing the hidden state.
- :func:`hreil_rows`: ours beside H-ReIL's Fig. 3 (:mod:`nearaccident.papers`).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

from nearaccident.papers import HREIL_AGENTS, HREIL_FIG3, HREIL_SYSTEMS

Rows = Iterable[Mapping[str, str]]

SCRIPTED = ("expert-timid", "expert-aggressive", "expert-switch", "switch-rule", "oracle")
"""The family's scripted agents, in table order."""
LEARNED = ("coil-timid", "coil-aggressive", "bc", "ppo", "hrl-1", "hrl")
"""The family's learned agents, in table order."""
AGENT_ORDER = SCRIPTED + LEARNED
SWITCHERS = ("expert-switch", "switch-rule", "hrl-1", "hrl")
"""Agents that change mode, whose mode shares mean something."""
BASELINES = ("expert-timid", "expert-aggressive", "expert-switch", "bc", "ppo")
"""The agents ``hrl`` must beat on score with the CIs apart."""
LAMBDA_FACTORS = (0.5, 1.0, 2.0)
"""The collision costs the tables show, as multiples of the scenario's ``collision_cost_s``."""

OWN_COLLISION_TARGET = {"nearaccident/HiddenIntent-v0": 0.02}
"""``hrl``'s collision target on the scenarios H-ReIL has no figure for."""
COLLISION_FLOOR = 0.01
"""H-ReIL's collision rates are read off a plot: one that reads ~0 (Merge) is read as at most this."""
MAX_SHARE = 0.95
"""Above this share of steps in one mode, ``hrl`` has not really switched."""

TIMID_MAX_COLLISION = 0.01
AGGRESSIVE_MIN_COLLISION = 0.15
AGGRESSIVE_MAX_TIME_RATIO = 0.8
"""A scenario's design targets: timid almost never collides; aggressive often does, in at most 0.8x timid's time."""


class Estimate(NamedTuple):
    """One metric of one (scenario, agent): IQM over seeds, its 95 % CI, and the number of runs."""

    value: float
    low: float
    high: float
    n: int


def _float(value: str | None) -> float:
    return float(value) if value not in (None, "") else math.nan


@dataclass
class Board:
    """The family's rows of a results directory."""

    metrics: dict[tuple[str, str], dict[str, Estimate]] = field(default_factory=dict)
    """``{(env, agent): {metric: estimate}}`` from ``leaderboard.csv``."""
    episodes: dict[tuple[str, str], int] = field(default_factory=dict)
    """Evaluation episodes of each (env, agent), summed over its successful runs."""

    def envs(self) -> list[str]:
        """The scenarios with at least one row, sorted."""
        return sorted({env for env, _ in self.metrics})

    def agents(self, env: str) -> list[str]:
        """The agents with rows on ``env``: :data:`AGENT_ORDER` first, then any other in name order."""
        mine = {a for e, a in self.metrics if e == env}
        return [a for a in AGENT_ORDER if a in mine] + sorted(mine - set(AGENT_ORDER))

    def of(self, env: str) -> dict[str, dict[str, Estimate]]:
        """``{agent: {metric: estimate}}`` of one scenario, in :meth:`agents` order."""
        return {a: self.metrics[(env, a)] for a in self.agents(env)}


def read_board(leaderboard: Rows, runs: Rows) -> Board:
    """The family's rows of a leaderboard and its runs (other envs' rows are ignored)."""
    from nearaccident.family import FAMILY_ENV_IDS

    board = Board()
    for row in leaderboard:
        if row["env"] in FAMILY_ENV_IDS:
            value = Estimate(_float(row["value"]), _float(row["ci_low"]), _float(row["ci_high"]), int(row["n_runs"]))
            board.metrics.setdefault((row["env"], row["agent"]), {})[row["metric"]] = value
    for row in runs:
        if row["status"] == "ok" and row["env"] in FAMILY_ENV_IDS:
            key = (row["env"], row["agent"])
            board.episodes[key] = board.episodes.get(key, 0) + int(row["episodes"])
    return board


def per_seed_scores(runs: Rows, env: str, agent: str, collision_cost_s: float) -> list[float]:
    """Per successful run of (env, agent), in seed order: ``-mean_time_s - collision_cost_s x collision_rate``."""
    mine = sorted(
        (r for r in runs if r["env"] == env and r["agent"] == agent and r["status"] == "ok"),
        key=lambda r: int(r["seed"]),
    )
    return [-_float(r["mean_time_s"]) - collision_cost_s * _float(r["collision_rate"]) for r in mine]


def score_at(runs: Rows, env: str, agent: str, collision_cost_s: float) -> Estimate:
    """The score of (env, agent) at ``collision_cost_s``: IQM over seeds with the leaderboard's bootstrap CI.

    A run's score is the mean over its episodes of ``-time - cost x collision``, which is
    ``-mean_time_s - cost x collision_rate``; at the scenario's own cost this gives the
    leaderboard's ``score`` row back (to float rounding).
    """
    from benchmarks.stats import iqm, stratified_bootstrap_ci

    values = [v for v in per_seed_scores(runs, env, agent, collision_cost_s) if not math.isnan(v)]
    if not values:
        return Estimate(math.nan, math.nan, math.nan, 0)
    low, high = stratified_bootstrap_ci(values, iqm)
    return Estimate(iqm(values), low, high, len(values))


class Check(NamedTuple):
    """One verdict: what was compared, and whether it held (``None``: not measured, or information only)."""

    text: str
    met: bool | None


def _overlap(a: Estimate, b: Estimate) -> bool:
    return a.low <= b.high and b.low <= a.high


def scripted_checks(agents: Mapping[str, Mapping[str, Estimate]]) -> list[Check]:
    """A scenario's design targets at its collision cost, from its scripted agents' estimates.

    Timid at most 1 % collisions; aggressive at least 15 %, in at most 0.8x timid's time;
    the switch rule's score CI above both modes'; the oracle collision-free, the best
    score and the fastest of the collision-free scripted agents; and the collision cost
    itself: the two modes' score CIs overlap at it, so neither mode alone is best.
    """
    missing = [a for a in SCRIPTED if a not in agents]
    if missing:
        return [Check(f"not measured: no cell of {', '.join(missing)}", None)]
    t, g, r, o = (agents[a] for a in ("expert-timid", "expert-aggressive", "switch-rule", "oracle"))
    scripted = [agents[a] for a in SCRIPTED]
    safe = [m for m in scripted if m["collision_rate"].value == 0.0]
    ts, gs = t["score"], g["score"]
    return [
        Check(
            f"timid collisions {t['collision_rate'].value:.3f} <= {TIMID_MAX_COLLISION}",
            t["collision_rate"].value <= TIMID_MAX_COLLISION,
        ),
        Check(
            f"aggressive collisions {g['collision_rate'].value:.3f} >= {AGGRESSIVE_MIN_COLLISION}",
            g["collision_rate"].value >= AGGRESSIVE_MIN_COLLISION,
        ),
        Check(
            f"aggressive time {g['mean_time_s'].value:.2f} s <= {AGGRESSIVE_MAX_TIME_RATIO} x timid's "
            f"{t['mean_time_s'].value:.2f} s",
            g["mean_time_s"].value <= AGGRESSIVE_MAX_TIME_RATIO * t["mean_time_s"].value,
        ),
        Check(
            f"switch-rule score CI low {r['score'].low:.2f} above timid's high {ts.high:.2f} and aggressive's "
            f"{gs.high:.2f}",
            r["score"].low > max(ts.high, gs.high),
        ),
        Check(f"oracle collisions {o['collision_rate'].value:.3f} == 0", o["collision_rate"].value == 0.0),
        Check(
            f"oracle score {o['score'].value:.2f} the best of the scripted agents",
            o["score"].value >= max(m["score"].value for m in scripted),
        ),
        Check(
            f"oracle time {o['mean_time_s'].value:.2f} s the lowest of the collision-free scripted agents",
            bool(safe) and o["mean_time_s"].value <= min(m["mean_time_s"].value for m in safe),
        ),
        Check(
            f"neither mode best: timid's score CI [{ts.low:.2f}, {ts.high:.2f}] and aggressive's "
            f"[{gs.low:.2f}, {gs.high:.2f}] " + ("overlap" if _overlap(ts, gs) else "do not overlap"),
            _overlap(ts, gs),
        ),
    ]


def collision_target(env: str) -> float | None:
    """``hrl``'s collision-rate target: H-ReIL's own rate on the scenario (at least :data:`COLLISION_FLOOR`)."""
    if env in HREIL_FIG3:
        return max(HREIL_FIG3[env].of("H-ReIL")[0], COLLISION_FLOOR)
    return OWN_COLLISION_TARGET.get(env)


def learned_checks(env: str, agents: Mapping[str, Mapping[str, Estimate]]) -> list[Check]:
    """``hrl`` on one scenario: beats each baseline with the CIs apart, its collision target, faster than timid,
    switches, then (information) the every-step ``hrl-1`` and the price of not knowing (ratios to the oracle)."""
    if "hrl" not in agents:
        return [Check("no `hrl` cell finished on this scenario", None)]
    hrl = agents["hrl"]
    out = []
    for b in BASELINES:
        if b not in agents:
            out.append(Check(f"hrl vs {b}: not measured (no {b} cell finished on this scenario)", None))
            continue
        out.append(
            Check(
                f"hrl score {hrl['score'].value:.2f} above {b}'s {agents[b]['score'].value:.2f}, CIs apart",
                hrl["score"].low > agents[b]["score"].high,
            )
        )
    target = collision_target(env)
    if target is not None:
        rate = hrl["collision_rate"].value
        out.append(Check(f"hrl collision rate {rate:.3f} <= {target}", rate <= target))
    if "expert-timid" in agents:
        mine, timid = hrl["mean_time_s"].value, agents["expert-timid"]["mean_time_s"].value
        out.append(Check(f"hrl mean time {mine:.2f} s < timid's {timid:.2f} s", mine < timid))
    if "mode_share_timid" in hrl:
        top = max(hrl["mode_share_timid"].value, hrl["mode_share_aggressive"].value)
        out.append(Check(f"hrl switches (largest mode share {top:.2f} <= {MAX_SHARE})", top <= MAX_SHARE))
    if "hrl-1" in agents:
        h1 = agents["hrl-1"]
        out.append(
            Check(
                f"interval: hrl-1 (every 0.1 s, {h1['score'].n} seed(s)) score {h1['score'].value:.2f}, "
                f"collision {h1['collision_rate'].value:.3f}, time {h1['mean_time_s'].value:.2f} s",
                None,
            )
        )
    if "oracle" in agents:
        o = agents["oracle"]
        out.append(
            Check(
                f"price of not knowing: hrl score / oracle score = {hrl['score'].value / o['score'].value:.2f}, "
                f"hrl time / oracle time = {hrl['mean_time_s'].value / o['mean_time_s'].value:.2f}",
                None,
            )
        )
    return out


class HReILRow(NamedTuple):
    """One system on one of H-ReIL's scenarios: theirs and ours (``None`` where we have no cell)."""

    system: str
    agent: str
    theirs: tuple[float, float]
    """H-ReIL's (collision rate, time [s])."""
    ours: tuple[float, float] | None
    """Our agent's IQM (collision rate, mean time [s])."""


def hreil_rows(env: str, agents: Mapping[str, Mapping[str, Estimate]]) -> list[HReILRow]:
    """Each of H-ReIL's systems on ``env`` (one of :data:`HREIL_FIG3`'s) beside our agent for it."""
    scenario = HREIL_FIG3[env]
    out = []
    for system in HREIL_SYSTEMS:
        agent = HREIL_AGENTS[system]
        m = agents.get(agent)
        ours = None if m is None else (m["collision_rate"].value, m["mean_time_s"].value)
        out.append(HReILRow(system, agent, scenario.of(system), ours))
    return out


def time_ratio(rows: Sequence[HReILRow], which: str) -> float:
    """Aggressive's time over timid's, H-ReIL's (``which="theirs"``) or ours (NaN without both cells)."""
    by = {r.system: getattr(r, which) for r in rows}
    if by["Timid"] is None or by["Aggressive"] is None:
        return math.nan
    return by["Aggressive"][1] / by["Timid"][1]


@dataclass(frozen=True)
class HrlRecord:
    """``hrl`` over the scenarios that have its cell: where each comparison holds (scenario lists, sorted)."""

    scenarios: list[str]
    """Every scenario with an ``hrl`` cell."""
    beats: dict[str, list[str]]
    """Per baseline of :data:`BASELINES`, and ``switch-rule``: the scenarios where ``hrl``'s score CI is above its."""
    below: dict[str, list[str]]
    """Per agent of :attr:`beats`: the scenarios where ``hrl``'s score CI is below its (the rest overlap)."""
    collision_met: list[str]
    """The scenarios where ``hrl``'s collision rate meets :func:`collision_target`."""
    faster_than_timid: list[str]
    """The scenarios where ``hrl``'s mean time is below timid's."""
    largest_share: float
    """``hrl``'s largest mode share on any scenario."""
    every_step_lower: list[str]
    """The scenarios where ``hrl-1``'s score IQM is below ``hrl``'s."""


def hrl_record(board: Board) -> HrlRecord:
    """Where ``hrl`` holds up against each comparison, over the family's scenarios (for the results' summary)."""
    scenarios = [env for env in board.envs() if (env, "hrl") in board.metrics]
    others = (*BASELINES, "switch-rule")
    beats: dict[str, list[str]] = {b: [] for b in others}
    below: dict[str, list[str]] = {b: [] for b in others}
    collision_met, faster, lower, shares = [], [], [], []
    for env in scenarios:
        agents = board.of(env)
        hrl = agents["hrl"]
        for b in others:
            if b in agents and hrl["score"].low > agents[b]["score"].high:
                beats[b].append(env)
            elif b in agents and hrl["score"].high < agents[b]["score"].low:
                below[b].append(env)
        target = collision_target(env)
        if target is not None and hrl["collision_rate"].value <= target:
            collision_met.append(env)
        if "expert-timid" in agents and hrl["mean_time_s"].value < agents["expert-timid"]["mean_time_s"].value:
            faster.append(env)
        if "hrl-1" in agents and agents["hrl-1"]["score"].value < hrl["score"].value:
            lower.append(env)
        if "mode_share_timid" in hrl:
            shares.append(max(hrl["mode_share_timid"].value, hrl["mode_share_aggressive"].value))
    return HrlRecord(scenarios, beats, below, collision_met, faster, max(shares, default=math.nan), lower)
