"""Tables and a mode-trace plot of the family's learned agents, generated from a sweep's CSVs.

    python -m nearaccident.family.learned_report docs/results/standard [--trace runs/family-learned]

reads the family's rows of ``runs.csv`` and ``leaderboard.csv`` of a results directory (the
standard leaderboard, into which the sweeps of ``nearaccident/suites/family.yaml`` are
merged, or such a sweep) and prints, per scenario: one row per agent with
success, collision rate, mean time and score (means over seeds with the runner's 95 %
CIs over seeds), mode shares and episode counts; H-ReIL's Fig. 3 row where the scenario
is one of its five (approximate, read off a figure: docs/provenance.md, "H-ReIL"); the
price of not knowing (``hrl``'s score and time as ratios to ``oracle``'s); and issue 17's
targets, each marked met or missed. ``--trace SWEEP`` also draws one evaluation episode
of ``hrl`` seed 0 per scenario (the scene when the mode last changes, beside the mode and
speed over time) into ``docs/results/family-learned/hrl-trace-<scenario>.png``. It always
draws score against collision rate per agent, one panel per scenario (H-ReIL's Fig. 3
style), into ``docs/results/family-learned/score-collision.png``.
"""

from __future__ import annotations

import argparse
import csv
from collections import defaultdict
from pathlib import Path
from typing import Any

AGENT_ORDER = (
    "expert-timid",
    "expert-aggressive",
    "expert-switch",
    "switch-rule",
    "oracle",
    "coil-timid",
    "coil-aggressive",
    "bc",
    "ppo",
    "hrl-1",
    "hrl",
)
BASELINES = ("expert-timid", "expert-aggressive", "expert-switch", "bc", "ppo")
"""The agents ``hrl`` must beat on score with non-overlapping CIs (issue 17)."""

HREIL_FIG3 = {
    # Timid / Aggressive / Random / IL / H-ReIL: collision rate, completion time [s] (approximate).
    "nearaccident/CrossTraffic-v0": ((0.0, 0.57, 0.26, 0.17, 0.07), (27.5, 14.8, 27.5, 24.5, 18.4)),
    "nearaccident/HaltingCar-v0": ((0.0, 0.41, 0.04, 0.09, 0.02), (19.7, 11.9, 15.0, 14.4, 15.3)),
    "nearaccident/WrongDirection-v0": ((0.0, 0.45, 0.10, 0.08, 0.05), (22.8, 13.6, 18.6, 19.4, 18.5)),
    "nearaccident/UnprotectedTurn-v0": ((0.0, 0.82, 0.71, 0.66, 0.30), (14.2, 7.2, 8.6, 13.2, 10.8)),
    "nearaccident/Merge-v0": ((0.0, 0.54, 0.06, 0.13, 0.0), (10.8, 9.5, 10.1, 11.8, 9.1)),
}
COLLISION_TARGET = {
    "nearaccident/HiddenIntent-v0": 0.02,  # issue 17's own target
    "nearaccident/CrossTraffic-v0": 0.07,
    "nearaccident/HaltingCar-v0": 0.02,
    "nearaccident/WrongDirection-v0": 0.05,
    "nearaccident/UnprotectedTurn-v0": 0.30,
    "nearaccident/Merge-v0": 0.01,  # H-ReIL's ~0, read as <= 0.01
}
MAX_SHARE = 0.95  # above this, hrl has not really switched


def read(sweep: Path) -> tuple[dict[tuple[str, str], dict[str, tuple[float, float, float, int]]], dict]:
    """``{(env, agent): {metric: (value, ci_low, ci_high, n_runs)}}`` and ``{(env, agent): episodes}``.

    Only the family's scenarios (:data:`nearaccident.family.FAMILY_ENV_IDS`) are read, so
    ``sweep`` may be a leaderboard of other envs too (the standard one).
    """
    from nearaccident.family import FAMILY_ENV_IDS

    board: dict[tuple[str, str], dict[str, tuple[float, float, float, int]]] = defaultdict(dict)
    with (sweep / "leaderboard.csv").open() as f:
        for row in csv.DictReader(f):
            if row["env"] not in FAMILY_ENV_IDS:
                continue
            value = tuple(float(row[k]) if row[k] != "" else float("nan") for k in ("value", "ci_low", "ci_high"))
            board[(row["env"], row["agent"])][row["metric"]] = (*value, int(row["n_runs"]))
    episodes: dict[tuple[str, str], int] = defaultdict(int)
    with (sweep / "runs.csv").open() as f:
        for row in csv.DictReader(f):
            if row["status"] == "ok" and row["env"] in FAMILY_ENV_IDS:
                episodes[(row["env"], row["agent"])] += int(row["episodes"])
    return board, episodes


def _ci(m: tuple[float, float, float, int] | None, digits: int) -> str:
    if m is None:
        return "-"
    return f"{m[0]:.{digits}f} [{m[1]:.{digits}f}, {m[2]:.{digits}f}]"


def tables(sweep: Path) -> str:
    """The markdown tables and target checks of every scenario in the sweep."""
    board, episodes = read(sweep)
    envs = sorted({env for env, _ in board})
    out: list[str] = [
        "Each cell: the IQM over training seeds of the per-seed value, with the runner's stratified-bootstrap "
        "95 % CI over seeds (`leaderboard.csv`); with one seed the interval is that seed's value. "
        "Score = -time - collision_cost_s x collision [s]; mode shares: fraction of steps in each mode.",
        "",
    ]
    for env in envs:
        rows = {a: board[(env, a)] for a in AGENT_ORDER if (env, a) in board}
        out.append(f"#### {env}\n")
        out.append(
            "| agent | success | collision | mean time [s] | score [s] | mode shares (timid / aggressive) | runs x episodes |"
        )
        out.append("|---|---|---|---|---|---|---|")
        for agent, m in rows.items():
            shares = (
                f"{m['mode_share_timid'][0]:.2f} / {m['mode_share_aggressive'][0]:.2f}"
                if "mode_share_timid" in m and agent in ("hrl", "hrl-1", "expert-switch", "switch-rule")
                else "-"
            )
            n = m["score"][3]
            out.append(
                f"| {agent} | {_ci(m.get('success_rate'), 3)} | {_ci(m.get('collision_rate'), 3)} | "
                f"{_ci(m.get('mean_time_s'), 2)} | {_ci(m.get('score'), 2)} | {shares} | "
                f"{n} x {episodes[(env, agent)] // max(n, 1)} |"
            )
        if env in HREIL_FIG3:
            coll, times = HREIL_FIG3[env]
            out.append(
                "| *H-ReIL Fig. 3 (CARLA, approximate): Timid / Aggressive / Random / IL / H-ReIL* | | "
                f"{' / '.join(f'{c:.2f}' for c in coll)} | {' / '.join(f'{t:.1f}' for t in times)} | | | |"
            )
        out.append("")
        out.extend(_targets(env, rows))
        out.append("")
    return "\n".join(out)


def summary(sweep: Path) -> str:
    """README bullets: per scenario, ``hrl`` against the best single mode and the best baseline, and its targets."""
    board, episodes = read(sweep)
    envs = sorted({env for env, _ in board})
    out = []
    for env in envs:
        rows = {a: board[(env, a)] for a in AGENT_ORDER if (env, a) in board}
        if "hrl" not in rows:
            continue
        hrl = rows["hrl"]
        mode = max(("expert-timid", "expert-aggressive"), key=lambda a: rows[a]["score"][0])
        base = max((b for b in BASELINES if b in rows), key=lambda b: rows[b]["score"][0])
        checks = [line for line in _targets(env, rows) if line.endswith(("met", "met (CIs apart)")) or "MISSED" in line]
        met = sum("MISSED" not in line for line in checks)
        missed = [line.removeprefix("- ").split(":")[0] for line in checks if "MISSED" in line]
        unmeasured = [b for b in BASELINES if b not in rows]
        out.append(
            f"- **{env}**: `hrl` score {_ci(hrl['score'], 2)} s against the best single mode "
            f"(`{mode}`) {_ci(rows[mode]['score'], 2)} and the best baseline (`{base}`) "
            f"{_ci(rows[base]['score'], 2)}; collision rate {hrl['collision_rate'][0]:.3f}, timid "
            f"{hrl['mode_share_timid'][0]:.0%} of the time; {hrl['score'][3]} seeds x "
            f"{episodes[(env, 'hrl')] // max(hrl['score'][3], 1)} episodes. Targets: {met} of {len(checks)} met"
            + (f" (missed: {'; '.join(missed)})" if missed else "")
            + (f"; not measured: {', '.join(f'`{b}`' for b in unmeasured)}." if unmeasured else ".")
        )
    return "\n".join(out)


def _targets(env: str, rows: dict[str, dict[str, tuple[float, float, float, int]]]) -> list[str]:
    if "hrl" not in rows:
        return ["No `hrl` cell finished on this scenario."]
    hrl = rows["hrl"]
    lines = []
    for b in BASELINES:
        if b in rows:
            ok = hrl["score"][1] > rows[b]["score"][2]
            lines.append(
                f"- hrl score {hrl['score'][0]:.2f} vs {b} {rows[b]['score'][0]:.2f}: "
                f"{'met (CIs apart)' if ok else 'MISSED (CIs overlap or hrl below)'}"
            )
        else:
            lines.append(f"- hrl vs {b}: not measured (no {b} cell finished on this scenario)")
    target = COLLISION_TARGET.get(env)
    if target is not None:
        ok = hrl["collision_rate"][0] <= target
        lines.append(f"- hrl collision rate {hrl['collision_rate'][0]:.3f} <= {target}: {'met' if ok else 'MISSED'}")
    if "expert-timid" in rows:
        ok = hrl["mean_time_s"][0] < rows["expert-timid"]["mean_time_s"][0]
        lines.append(
            f"- hrl mean time {hrl['mean_time_s'][0]:.2f} s < timid's {rows['expert-timid']['mean_time_s'][0]:.2f} s: "
            f"{'met' if ok else 'MISSED'}"
        )
    if "mode_share_timid" in hrl:
        top = max(hrl["mode_share_timid"][0], hrl["mode_share_aggressive"][0])
        lines.append(
            f"- hrl switches (largest mode share {top:.2f} <= {MAX_SHARE}): {'met' if top <= MAX_SHARE else 'MISSED'}"
        )
    if "hrl-1" in rows:
        h1 = rows["hrl-1"]
        lines.append(
            f"- interval: hrl-1 (every 0.1 s, {h1['score'][3]} seed(s)) score {h1['score'][0]:.2f}, "
            f"collision {h1['collision_rate'][0]:.3f}, time {h1['mean_time_s'][0]:.2f} s"
        )
    if "oracle" in rows:
        o = rows["oracle"]
        lines.append(
            f"- price of not knowing: hrl score / oracle score = {hrl['score'][0] / o['score'][0]:.2f}, "
            f"hrl time / oracle time = {hrl['mean_time_s'][0] / o['mean_time_s'][0]:.2f}"
        )
    return lines


def trace(model_dir: Path, env_id: str, eval_seed: int, episode: int, png: Path) -> dict[str, Any]:
    """Draw one evaluation episode of the ``hrl`` in ``model_dir``: the scene beside its mode and speed over time.

    The episode is the one :func:`benchmarks.evaluation.evaluate` plays as episode
    ``episode`` of run seed ``eval_seed`` (same reset seed, same agent).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from benchmarks import agents, envs
    from benchmarks.evaluation import episode_seed

    agent = agents.make("hrl", env_id, model_dir=model_dir, seed=0)
    env = envs.make(env_id, render_mode="rgb_array")
    obs, info = env.reset(seed=episode_seed(eval_seed, episode))
    agent.reset()
    modes, speeds, frames, done = [], [], [], False
    while not done:
        action, _ = agent.predict(obs, deterministic=True)
        modes.append(agent._mode)
        frames.append(env.render())
        obs, _, terminated, truncated, info = env.step(action)
        speeds.append(info["ego_speed"])
        done = terminated or truncated
    env.close()
    changes = [i for i in range(1, len(modes)) if modes[i] != modes[i - 1]]
    shown = changes[-1] if changes else len(frames) // 2
    t = np.arange(len(modes)) * 0.1
    fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(11, 4.2), gridspec_kw={"width_ratios": [1, 1.4]})
    ax0.imshow(frames[shown])
    ax0.set_axis_off()
    ax0.set_title(f"t = {shown * 0.1:.1f} s ({agent.modes[modes[shown]]})")
    ax1.step(t, modes, where="post", color="tab:red", label="mode")
    ax1.set_yticks(range(len(agent.modes)), agent.modes)
    ax1.set_xlabel("time [s]")
    ax2 = ax1.twinx()
    ax2.plot(t, speeds, color="tab:blue", label="ego speed")
    ax2.set_ylabel("ego speed [m/s]")
    ax1.axvline(shown * 0.1, color="grey", lw=0.8, ls="--")
    ax1.set_title(f"{env_id} hrl seed 0, eval episode {episode}: {info['outcome']}, ado {info['ado_behaviour']}")
    fig.tight_layout()
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, dpi=80)
    plt.close(fig)
    return {"steps": len(modes), "changes": len(changes), "outcome": info["outcome"], "ado": info["ado_behaviour"]}


def score_plot(results: Path, png: Path) -> list[str]:
    """Score against collision rate, one point per agent with its CIs over seeds, one panel per scenario.

    H-ReIL's Fig. 3 style (their efficiency against safety); their points are not drawn,
    since they have no score (CARLA seconds, no λ). Returns the scenarios drawn.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    board, _ = read(results)
    envs = sorted({e for e, _ in board})
    fig, axes = plt.subplots(1, len(envs), figsize=(5.2 * len(envs), 4.4), squeeze=False)
    for ax, env in zip(axes[0], envs, strict=True):
        for agent in (a for a in AGENT_ORDER if (env, a) in board):
            m = board[(env, agent)]
            (c, c_lo, c_hi, _), (v, v_lo, v_hi, n) = m["collision_rate"], m["score"]
            learned = agent in ("coil-timid", "coil-aggressive", "bc", "ppo", "hrl", "hrl-1")
            ax.errorbar(
                c,
                v,
                xerr=[[c - c_lo], [c_hi - c]],
                yerr=[[v - v_lo], [v_hi - v]],
                fmt="o" if learned else "s",
                color="C3" if agent.startswith("hrl") else ("C0" if learned else "0.45"),
                capsize=3,
            )
            ax.annotate(f"{agent} ({n})", (c, v), textcoords="offset points", xytext=(5, 4), fontsize=7)
        ax.set_title(env.split("/")[1], fontsize=10)
        ax.set_xlabel("collision rate")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("score [s] (higher is better)")
    fig.suptitle("Score against collision rate (IQM over seeds, 95 % CI; runs in brackets; squares: scripted)")
    fig.tight_layout()
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, dpi=80)
    plt.close(fig)
    return envs


def main(argv: list[str] | None = None) -> None:
    """Print the tables; with ``--trace``, draw the mode traces."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", type=Path, help="directory holding runs.csv and leaderboard.csv")
    parser.add_argument("--trace", type=Path, help="sweep directory whose hrl seed-0 cells to trace")
    parser.add_argument("--img", type=Path, default=Path("docs/results/family-learned"))
    args = parser.parse_args(argv)
    print(tables(args.results))
    print(f"{args.img / 'score-collision.png'}: {score_plot(args.results, args.img / 'score-collision.png')}")
    if args.trace is not None:
        import nearaccident.agents  # noqa: F401

        board, _ = read(args.results)
        for env in sorted({e for e, a in board if a == "hrl"}):
            cell = args.trace / "cells" / f"{env.replace('/', '-')}__hrl__0"
            name = env.split("/")[1].split("-")[0].lower()
            if not (cell / "model").exists():  # a sweep run in pieces: this scenario's trace stays as drawn
                print(f"{cell}: no model, hrl-trace-{name}.png left as it is")
                continue
            for episode in range(30):  # the first episode in which the ado is present and hrl switches
                png = args.img / f"hrl-trace-{name}.png"
                got = trace(cell / "model", env, 10_000, episode, png)
                if got["changes"] > 0 and got["ado"] != "absent":
                    print(f"{png}: episode {episode}, {got}")
                    break


if __name__ == "__main__":
    main()
