"""Do the racers finish tracks they never saw? The generalisation table.

Every model of :data:`TRAINED_ON` (``sac`` and ``ppo`` trained on the oval with
observation v0, the published Table I models; and trained on ``racing/Procedural-v1``
with observation v1, at the ``general`` budget) races with the paper's protocol
(:mod:`racing.protocol`: 5 cars driven by the model, 5 laps, 0.5 m start jitter,
protocol seed ``10000 + training seed``) on :data:`RACED_ON`:

- ``heldout``: the 20 generated tracks :data:`racing.trackgen.GENERALISATION_TRACK_SEEDS`
  (held-out seeds, never trained on), one race each;
- ``oval``: 20 races (the procedural models never saw it);
- ``circuit``: 20 races (no model ever saw it).

The ``heuristic`` races the same races (the same reset seeds, so the same grid and
jitter), and every race time is divided by the heuristic's on the same race.

Run (resumable: one file per model and track set under ``OUT/parts/``)::

    python -m racing.generalisation --train runs/general --out docs/results/racing/generalisation --workers 2

``--train RUNS`` first trains every procedural (agent, seed) without a finished run in
``RUNS/<agent>_s<seed>/`` (``python -m racing.training AGENT --env racing/Procedural-v1
--budget general --seed S --threads 1``, :func:`train_general`) and publishes them,
inference-only, into ``docs/results/racing/models-general/``
(:func:`racing.experiments.publish`). Without it the published models are raced.

It writes ``per_race.csv`` (one row per trained-on, agent, seed, raced-on, race),
``per_seed.csv`` (one row per trained-on, agent, seed, raced-on) and
``summary.csv`` / ``summary.md`` (mean and 95 % t-interval over the training seeds).
Columns of the table:

| column | per seed |
|---|---|
| ``all_finished`` | share of races in which every car finished |
| ``dnf`` | cars that did not finish, per race (of 5) |
| ``border_per_lap`` | border contact begins per completed car-lap |
| ``car_per_lap`` | car-car contact begins per completed car-lap |
| ``time_ratio`` | race time over the heuristic's on the same race, mean over races with a finisher |
| ``races_timed`` | races with at least one finisher (the ratio's sample) |
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.errors import ConfigError
from benchmarks.stats import t_interval
from racing.catalogue import PROCEDURAL_ENV_ID, env_id

PROJECT_ROOT = Path(__file__).resolve().parents[1]
TRAINED_ON: dict[str, tuple[str, str]] = {
    "oval-v0": (env_id("oval"), "docs/results/racing/models"),
    "procedural-v1": (PROCEDURAL_ENV_ID, "docs/results/racing/models-general"),
}
"""Name -> (the env the models were trained on, where they are published, relative to the project)."""
RACED_ON: tuple[str, ...] = ("heldout", "oval", "circuit")
AGENTS: tuple[str, ...] = ("sac", "ppo")
SEEDS: tuple[int, ...] = (0, 1, 2)
RACES = 20
MAX_STEPS = 12_000
"""[control steps] 600 s per race: the longest generated track's 5 laps take the heuristic ~330 s."""
HEURISTIC = "heuristic"
COLUMNS = ("all_finished", "dnf", "border_per_lap", "car_per_lap", "time_ratio", "races_timed")


def tracks_of(raced_on: str) -> list[Any]:
    """The tracks of a track set, one per race."""
    from racing.protocol import RACES as PROTOCOL_RACES
    from racing.trackgen import GENERALISATION_TRACK_SEEDS, check_heldout, generate_track

    if raced_on == "heldout":
        return [generate_track(check_heldout(s)) for s in GENERALISATION_TRACK_SEEDS]
    if raced_on in ("oval", "circuit"):
        return [raced_on] * PROTOCOL_RACES
    raise ConfigError(f"unknown track set {raced_on!r}; use one of {RACED_ON}")


def race_tracks(trained_on: str, agent: str, seed: int, tracks: Sequence[Any], models: str) -> list[dict[str, Any]]:
    """The table's races of one model (or the heuristic) on ``tracks``: one protocol row per track.

    The protocol's 5 laps, protocol seed ``10000 + seed`` and the table's step limit; a model
    is ``models/<agent>_s<seed>``, driving the observation of the env it was trained on.
    """
    from racing import protocol
    from racing.heuristic import HeuristicDriver
    from racing.training import make_policy, observation_of

    kw = {"laps": protocol.LAPS, "seed": protocol.EVAL_SEED_OFFSET + seed, "max_steps": MAX_STEPS}
    if agent == HEURISTIC:  # built for each track: it reads the width
        return protocol.evaluate_tracks(None, tracks, agent_for_track=HeuristicDriver.for_track, **kw)
    env = TRAINED_ON[trained_on][0]
    policy = make_policy(Path(models) / f"{agent}_s{seed}", env)
    return protocol.evaluate_tracks(policy, tracks, observation=observation_of(env), **kw)


def _race_job(job: tuple[str, str, int, str, str]) -> list[dict[str, Any]]:
    """Race one model (or the heuristic) on one track set: one row per race."""
    import torch

    torch.set_num_threads(1)
    trained_on, agent, seed, raced_on, models = job
    tracks = tracks_of(raced_on)
    rows = race_tracks(trained_on, agent, seed, tracks, models)
    names = [t if isinstance(t, str) else t.name for t in tracks]
    return [
        {"trained_on": trained_on, "agent": agent, "seed": seed, "raced_on": raced_on, "track": n, **r}
        for n, r in zip(names, rows, strict=True)
    ]


def _part(out: Path, job: tuple[str, str, int, str, str]) -> Path:
    trained_on, agent, seed, raced_on, _ = job
    return out / "parts" / f"{trained_on}_{agent}_s{seed}_{raced_on}.json"


def _run_job(args: tuple[tuple[str, str, int, str, str], str]) -> str:
    from benchmarks.io import atomic_write_json

    job, out = args
    t0 = time.perf_counter()
    rows = _race_job(job)
    atomic_write_json(_part(Path(out), job), rows)
    return f"{_part(Path(out), job).name}: {len(rows)} races in {time.perf_counter() - t0:.0f} s"


def jobs(
    trained_on: Sequence[str] = tuple(TRAINED_ON), agents: Sequence[str] = AGENTS, seeds: Sequence[int] = SEEDS
) -> list[tuple[str, str, int, str, str]]:
    """Every (trained-on, agent, seed, raced-on, models directory), the heuristic first.

    Raises:
        ConfigError: a model is missing (the message names it and the command that makes it).
    """
    out = [(HEURISTIC, HEURISTIC, s, r, "") for s in seeds for r in RACED_ON]
    for name in trained_on:
        env, models = TRAINED_ON[name]
        for agent in agents:
            for seed in seeds:
                d = PROJECT_ROOT / models / f"{agent}_s{seed}"
                if not (d / "policy.json").is_file():
                    raise ConfigError(
                        f"no model {d}; train it with `python -m racing.training {agent} --env {env} "
                        f"--budget {'general' if name == 'procedural-v1' else 'standard'} --seed {seed} --out DIR` "
                        f"and publish it into {models}"
                    )
                out += [(name, agent, seed, r, str(PROJECT_ROOT / models)) for r in RACED_ON]
    return out


def _train_one(job: tuple[str, int, str]) -> str:
    from racing.training import train_agent

    agent, seed, runs = job
    t0 = time.perf_counter()
    train_agent(agent, PROCEDURAL_ENV_ID, seed, "general", Path(runs) / f"{agent}_s{seed}", threads=1)
    return f"trained {agent} seed {seed} on {PROCEDURAL_ENV_ID} in {time.perf_counter() - t0:.0f} s"


def train_general(runs: str | Path, agents: Sequence[str], seeds: Sequence[int], workers: int = 1) -> list[Path]:
    """Train every (agent, seed) on ``racing/Procedural-v1`` at the ``general`` budget that ``runs`` lacks, then publish.

    A run counts as finished when its ``timings.json`` exists. Returns the published directories.
    """
    from racing.experiments import _pool_map, publish

    todo = [
        (a, s, str(runs)) for s in seeds for a in agents if not (Path(runs) / f"{a}_s{s}" / "timings.json").is_file()
    ]
    _pool_map(_train_one, todo, workers)
    return publish(agents, seeds, runs, PROJECT_ROOT / TRAINED_ON["procedural-v1"][1])


def run(
    out: str | Path, todo: Sequence[tuple[str, str, int, str, str]], workers: int = 1, command: str | None = None
) -> None:
    """Race every job without a part file in ``out/parts/`` (an interrupted run resumes), then :func:`assemble`.

    ``command`` (the CLI's invocation) is recorded in ``out/manifest.json`` with the
    date, the code version, the machine and the part files it raced.
    """
    from racing.experiments import _pool_map

    out = Path(out)
    (out / "parts").mkdir(parents=True, exist_ok=True)
    missing = [(j, str(out)) for j in todo if not _part(out, j).is_file()]
    print(f"{time.strftime('%H:%M:%S')} {len(todo) - len(missing)} of {len(todo)} parts done; racing {len(missing)}")
    _pool_map(_run_job, missing, workers)
    if command:
        _record(out, command, [_part(out, j).name for j, _ in missing])
    assemble(out)


def _record(out: Path, command: str, parts: list[str]) -> None:
    import json

    import torch

    from benchmarks.io import atomic_write_json
    from benchmarks.learners.modelio import code_version
    from benchmarks.perf import machine

    path = out / "manifest.json"
    doc = json.loads(path.read_text()) if path.is_file() else {"invocations": []}
    doc["invocations"].append(
        {
            "command": command,
            "date": time.strftime("%Y-%m-%d"),
            "code_version": code_version(),
            "machine": {**machine(), "torch_cpu_capability": torch.backends.cpu.get_cpu_capability()},
            "parts": parts,
        }
    )
    atomic_write_json(path, doc)


def per_seed(rows: Sequence[dict[str, Any]], heuristic: dict[tuple[int, str, int], dict[str, Any]]) -> dict[str, Any]:
    """The table's columns (module docstring) of one model seed on one track set, from its race rows."""
    car_laps = sum(r["laps"] for r in rows) * 5
    ratios = []
    for r in rows:
        h = heuristic[(r["seed"], r["raced_on"], r["race"])]
        if math.isfinite(r["race_time_s"]) and math.isfinite(h["race_time_s"]):
            ratios.append(r["race_time_s"] / h["race_time_s"])
    return {
        "races": len(rows),
        "all_finished": float(np.mean([r["dnf"] == 0 for r in rows])),
        "dnf": float(np.mean([r["dnf"] for r in rows])),
        "border_per_lap": sum(r["border_collisions"] * 5 for r in rows) / car_laps if car_laps else float("nan"),
        "car_per_lap": sum(r["car_collisions"] * 5 for r in rows) / car_laps if car_laps else float("nan"),
        "time_ratio": float(np.mean(ratios)) if ratios else float("nan"),
        "races_timed": len(ratios),
    }


def assemble(out: str | Path) -> list[dict[str, Any]]:
    """``per_race.csv``, ``per_seed.csv``, ``summary.csv`` and ``summary.md`` from every part file in ``out/parts/``.

    The table is everything raced into ``out`` so far, by any invocation (``manifest.json`` lists them).
    """
    import json

    from benchmarks.io import atomic_write_text, write_csv

    out = Path(out)
    races = [r for part in sorted((out / "parts").glob("*.json")) for r in json.loads(part.read_text())]
    heuristic = {(r["seed"], r["raced_on"], r["race"]): r for r in races if r["agent"] == HEURISTIC}
    groups: dict[tuple[str, str, int, str], list[dict[str, Any]]] = {}
    for r in races:
        groups.setdefault((r["trained_on"], r["agent"], r["seed"], r["raced_on"]), []).append(r)
    seed_rows = [
        {"trained_on": k[0], "agent": k[1], "seed": k[2], "raced_on": k[3], **per_seed(v, heuristic)}
        for k, v in groups.items()
    ]
    summary = []
    keys = dict.fromkeys((r["trained_on"], r["agent"], r["raced_on"]) for r in seed_rows)
    for trained_on, agent, raced_on in keys:
        rows = [r for r in seed_rows if (r["trained_on"], r["agent"], r["raced_on"]) == (trained_on, agent, raced_on)]
        row: dict[str, Any] = {
            "trained_on": trained_on,
            "agent": agent,
            "raced_on": raced_on,
            "seeds": len(rows),
            "races_per_seed": rows[0]["races"],
        }
        for c in COLUMNS:
            row[c], row[f"{c}_ci95"] = t_interval([r[c] for r in rows])
        summary.append(row)
    write_csv(out / "per_race.csv", races)
    write_csv(out / "per_seed.csv", seed_rows)
    write_csv(out / "summary.csv", summary)
    atomic_write_text(out / "summary.md", markdown(summary))
    return summary


def markdown(summary: Sequence[dict[str, Any]]) -> str:
    """The generalisation table: one row per model and track set, mean ± 95 % t-half-width over seeds."""
    from racing.experiments import _fmt  # the protocol tables' "mean ± half-width" cell

    lines = [
        "| trained on | agent | raced on | seeds × races | all cars finished | DNF cars / race | "
        "border contacts / lap | car contacts / lap | race time / heuristic's |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in summary:
        lines.append(
            f"| {r['trained_on']} | {r['agent']} | {r['raced_on']} | {r['seeds']} × {r['races_per_seed']} | "
            f"{_fmt(r['all_finished'], r['all_finished_ci95'])} | {_fmt(r['dnf'], r['dnf_ci95'])} | "
            f"{_fmt(r['border_per_lap'], r['border_per_lap_ci95'], 3)} | {_fmt(r['car_per_lap'], r['car_per_lap_ci95'], 3)} | "
            f"{_fmt(r['time_ratio'], r['time_ratio_ci95'], 3)} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    """``python -m racing.generalisation --out DIR [--train RUNS] [--trained-on ...] [--agents ...] [--seeds ...] [--workers N]``."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", required=True)
    p.add_argument("--trained-on", nargs="+", default=list(TRAINED_ON), choices=list(TRAINED_ON))
    p.add_argument("--agents", nargs="+", default=list(AGENTS))
    p.add_argument("--seeds", nargs="+", type=int, default=list(SEEDS))
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--train", metavar="RUNS", help="train what RUNS lacks on racing/Procedural-v1, publish, then race")
    a = p.parse_args(argv)
    if a.train:
        train_general(a.train, a.agents, a.seeds, a.workers)
    import shlex
    import sys

    args = sys.argv[1:] if argv is None else argv
    # paths inside the project are recorded relative to it, as a user's clone would type them
    root = f"{PROJECT_ROOT.resolve()}/"
    command = "python -m racing.generalisation " + shlex.join(x.removeprefix(root) for x in args)
    run(a.out, jobs(a.trained_on, a.agents, a.seeds), a.workers, command=command)


if __name__ == "__main__":
    main()
