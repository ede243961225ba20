"""Publish the imitation retrain (issue 20): its kept runs replace the defective GAIL/BC models.

The standard suite's eight GAIL/BC agents (``racing/Oval-v0`` in benchmarks/suites/standard.yaml)
are evaluated from ``docs/results/racing/models/<agent>_s<seed>/``. This keeps the defective GAIL/BC
as a labelled history in ``docs/results/racing/history/imitation-v1/``: their standard-run rows
(``runs.csv``, copied from ``docs/results/standard/runs.csv`` before the merge below replaces them)
and their models (``models/``, moved there), then copies each retrained run kept in
``results-artefacts/racing/imitation-v2/`` in its place: the files a published model has (the
inference-only policy, config, demonstrations' provenance, selection, timings, training curve), not
the protocol races, which stay with the kept run. It refuses unless every (agent, seed) is kept and
raced with the protocol, and it is idempotent: a model already published from its kept run is left
alone. The controls (``ppo-offset-*``) and the centred variants (``ppo-gail-logit-*``) are not in the
standard suite and are not published; they stay in the kept runs. Then re-evaluate and merge:

    python scripts/racing/publish_imitation.py
    drivebench run --suite standard --envs racing/Oval-v0 --agents sac-gail-0.1 sac-gail-0.5 \\
        ppo-gail-0.1 ppo-gail-0.5 ppo-gail-bc-0.1 ppo-gail-bc-0.5 sac-gail-bc-0.1 sac-gail-bc-0.5 \\
        --out runs/standard-imitation-v2 --workers 2
    drivebench merge docs/results/standard docs/results/standard runs/standard-imitation-v2 \\
        --out docs/results/standard
    drivebench report

(The runner defines a cell by the published model's files too, ``model_digest``, so a sweep
directory that evaluated the old models refuses the new ones instead of reusing their results.)
"""

from __future__ import annotations

import argparse
import shutil
import sys
from collections.abc import Sequence
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
AGENTS = (
    "sac-gail-0.1", "sac-gail-0.5", "ppo-gail-0.1", "ppo-gail-0.5",
    "ppo-gail-bc-0.1", "ppo-gail-bc-0.5", "sac-gail-bc-0.1", "sac-gail-bc-0.5",
)  # fmt: skip
SEEDS = (0, 1, 2)
ENV = "racing/Oval-v0"
PUBLISHED_FILES = (
    "config.yaml", "demos.json", "policy.json", "policy.safetensors", "selection.json", "timings.json",
    "training_curve.csv",
)  # fmt: skip
"""What a published model directory holds (racing.experiments --publish writes the same)."""


class PublishError(RuntimeError):
    """The kept runs are not ready to publish; the message names what is missing."""


def _same(a: Path, b: Path) -> bool:
    return all(
        (a / f).is_file() == (b / f).is_file()
        and (not (a / f).is_file() or (a / f).read_bytes() == (b / f).read_bytes())
        for f in PUBLISHED_FILES
    )


def freeze_history(standard_runs: Path, history: Path, agents: Sequence[str] = AGENTS) -> str | None:
    """Copy the old models' ``racing/Oval-v0`` rows of the standard run to ``history/runs.csv``, with
    where they came from in ``history/source.json``; None if they are frozen already. Run it before the
    merge that replaces those rows (``publish`` does, and ``--freeze-history`` alone)."""
    from benchmarks.io import atomic_write_json, read_csv, write_csv
    from benchmarks.runner.manifest import git_commit, now

    if (history / "runs.csv").is_file():
        return None
    old = [row for row in read_csv(standard_runs) if row["env"] == ENV and row["agent"] in agents]
    if sorted({row["agent"] for row in old}) != sorted(agents):
        raise PublishError(f"{standard_runs} lacks {ENV} rows of {sorted(set(agents) - {r['agent'] for r in old})}")
    history.mkdir(parents=True, exist_ok=True)
    write_csv(history / "runs.csv", old)  # atomic
    path = standard_runs.resolve()
    copied_from = str(path.relative_to(ROOT)) if path.is_relative_to(ROOT) else str(path)
    source = {"copied_from": copied_from, "env": ENV, "agents": list(agents), "rows": len(old)}
    atomic_write_json(history / "source.json", {**source, "date": now(), "git": git_commit()})
    return f"{len(old)} standard-run rows of the old models frozen in {history / 'runs.csv'}"


def publish(
    kept: Path,
    published: Path,
    history: Path,
    standard_runs: Path,
    agents: Sequence[str] = AGENTS,
    seeds: Sequence[int] = SEEDS,
) -> list[str]:
    """Freeze the old models' standard rows in ``history/runs.csv``, move each old model to
    ``history/models/`` and copy its kept run into ``published``; returns what was done.

    Raises:
        PublishError: a kept run is missing, unfinished or not raced with the protocol; nothing is moved.
    """
    runs = [f"{a}_s{s}" for a in agents for s in seeds]
    missing = [
        r for r in runs if not all((kept / r / f).is_file() for f in (*PUBLISHED_FILES, "protocol-summary.json"))
    ]  # every file it copies, before anything moves
    if missing:
        raise PublishError(
            f"{len(missing)} of {len(runs)} runs in {kept} are not finished, kept with demos.json, and raced with the "
            f"protocol: {', '.join(missing)}. Finish them (scripts/retrain_imitation.sh, then "
            "scripts/racing/protocol_kept.sh) before publishing"
        )
    frozen = freeze_history(standard_runs, history, agents)
    done = [frozen] if frozen else []
    for r in runs:
        target = published / r
        if target.is_dir() and _same(kept / r, target):
            done.append(f"{r}: already published")
            continue
        if target.is_dir():
            old = history / "models" / r
            if old.exists():
                raise PublishError(f"{old} exists and {target} is not the kept run: resolve by hand")
            old.parent.mkdir(parents=True, exist_ok=True)
            target.rename(old)
            done.append(f"{r}: old model moved to {old}")
        partial = published / f".{r}.partial"
        shutil.rmtree(partial, ignore_errors=True)
        partial.mkdir(parents=True)
        for f in PUBLISHED_FILES:
            shutil.copy2(kept / r / f, partial / f)
        partial.rename(target)
        done.append(f"{r}: published from {kept / r}")
    return done


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--kept", default=str(ROOT / "results-artefacts/racing/imitation-v2"))
    p.add_argument("--published", default=str(ROOT / "docs/results/racing/models"))
    p.add_argument("--history", default=str(ROOT / "docs/results/racing/history/imitation-v1"))
    p.add_argument("--standard-runs", default=str(ROOT / "docs/results/standard/runs.csv"))
    p.add_argument(
        "--freeze-history", action="store_true", help="only copy the old models' standard rows to the history"
    )
    a = p.parse_args(argv)
    try:
        if a.freeze_history:
            print(freeze_history(Path(a.standard_runs), Path(a.history)) or "already frozen")
            return 0
        for line in publish(Path(a.kept), Path(a.published), Path(a.history), Path(a.standard_runs)):
            print(line)
    except PublishError as e:
        print(f"publish_imitation: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
