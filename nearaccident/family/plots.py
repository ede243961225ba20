"""The family's figures: score against collision rate per agent, and one ``hrl`` episode's mode trace.

    python -m nearaccident.family.plots docs/results/standard [--trace SWEEP] [--img DIR]

draws score against collision rate per agent, one panel per scenario (H-ReIL's Fig. 3
style), from a results directory's ``leaderboard.csv`` and ``runs.csv`` into
``DIR/score-collision.png`` (default ``docs/results/family-learned``). ``--trace SWEEP``
also plays one evaluation episode of the ``hrl`` of seed 0 of each scenario from that
sweep's cell directories (the first episode in which the ado is present and ``hrl``
switches) and draws the scene when the mode last changes beside the mode and speed
over time into ``DIR/hrl-trace-<scenario>.png``.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from nearaccident.family.analysis import AGENT_ORDER, LEARNED, Board, read_board


def board_of(results: Path) -> Board:
    """The family's rows of the results directory ``results`` (its ``leaderboard.csv`` and ``runs.csv``)."""
    from benchmarks.io import read_csv

    return read_board(read_csv(results / "leaderboard.csv"), read_csv(results / "runs.csv"))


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
    fig.savefig(png, dpi=90)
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

    board = board_of(results).metrics
    envs = sorted({e for e, _ in board})
    columns = min(3, len(envs))  # a grid, read at the size it is shown: not one strip of six
    lines = -(-len(envs) // columns)
    fig, axes = plt.subplots(lines, columns, figsize=(6.0 * columns, 5.0 * lines), squeeze=False)
    for ax in list(axes.flat)[len(envs) :]:
        ax.set_visible(False)
    for ax, env in zip(axes.flat, envs, strict=False):
        for agent in (a for a in AGENT_ORDER if (env, a) in board):
            m = board[(env, agent)]
            (c, c_lo, c_hi, _), (v, v_lo, v_hi, n) = m["collision_rate"], m["score"]
            learned = agent in LEARNED
            ax.errorbar(
                c,
                v,
                xerr=[[c - c_lo], [c_hi - c]],
                yerr=[[v - v_lo], [v_hi - v]],
                fmt="o" if learned else "s",
                color="C3" if agent.startswith("hrl") else ("C0" if learned else "0.45"),
                capsize=3,
            )
            ax.annotate(f"{agent} ({n})", (c, v), textcoords="offset points", xytext=(5, 4), fontsize=8)
        ax.set_title(env.split("/")[1], fontsize=10)
        ax.set_xlabel("collision rate")
        ax.grid(alpha=0.3)
    for row in axes:
        row[0].set_ylabel("score [s] (higher is better)")
    fig.suptitle("Score against collision rate (IQM over seeds, 95 % CI; runs in brackets; squares: scripted)")
    fig.tight_layout()
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, dpi=80)
    plt.close(fig)
    return envs


def main(argv: list[str] | None = None) -> None:
    """Draw the score-collision plot; with ``--trace``, the mode traces."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", type=Path, help="directory holding runs.csv and leaderboard.csv")
    parser.add_argument("--trace", type=Path, help="sweep directory whose hrl seed-0 cells to trace")
    parser.add_argument("--img", type=Path, default=Path("docs/results/family-learned"))
    args = parser.parse_args(argv)
    print(f"{args.img / 'score-collision.png'}: {score_plot(args.results, args.img / 'score-collision.png')}")
    if args.trace is not None:
        import nearaccident.agents  # noqa: F401

        board = board_of(args.results).metrics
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
