"""A sweep: run every cell not yet done, then rebuild the CSVs, leaderboard, plots and manifest."""

from __future__ import annotations

import fcntl
import json
import shutil
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from benchmarks.errors import DrivebenchError
from benchmarks.runner.cells import CELLS_DIR, PARTIAL_DIR, Cell, CellResult, is_done


class SweepLockedError(DrivebenchError, RuntimeError):
    """Another sweep is writing to the same directory."""


@dataclass
class SweepResult:
    """What a sweep did.

    Attributes:
        out: the sweep directory.
        ok: cells that succeeded in this run.
        failed: ``(cell id, error)`` of the cells that failed in this run.
        skipped: cells already done before this run.
        leaderboard: the leaderboard rows (as in ``leaderboard.csv``).
        runs: the run rows (as in ``runs.csv``), of every reported cell.
        cells: ``(env, agent, seed)`` of this invocation's cells.
    """

    out: Path
    ok: list[str] = field(default_factory=list)
    failed: list[tuple[str, str]] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    leaderboard: list[dict[str, Any]] = field(default_factory=list)
    runs: list[dict[str, Any]] = field(default_factory=list)
    cells: list[tuple[str, str, int]] = field(default_factory=list)

    @property
    def exit_code(self) -> int:
        """0 if every cell of this invocation is done, 1 if any failed."""
        mine = set(self.cells)
        failed_runs = [
            r for r in self.runs if r.get("status") == "failed" and (r["env"], r["agent"], r["seed"]) in mine
        ]
        return 1 if (self.failed or failed_runs) else 0


class _Lock:
    def __init__(self, path: Path) -> None:
        self.path = path
        self.handle: Any = None

    def __enter__(self) -> _Lock:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.handle = open(self.path, "a")  # noqa: SIM115 - held for the whole sweep
        try:
            fcntl.flock(self.handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError as exc:
            self.handle.close()
            raise SweepLockedError(
                f"another drivebench run is writing to {self.path.parent}; wait for it or use another --out"
            ) from exc
        return self

    def __exit__(self, *exc: object) -> None:
        fcntl.flock(self.handle, fcntl.LOCK_UN)
        self.handle.close()


def run_sweep(
    cells: Sequence[Cell],
    out: str | Path,
    *,
    workers: int = 1,
    backend: str = "local",
    suite: str | None = None,
    command: Sequence[str] | None = None,
    display: bool = True,
    plots: bool = True,
    report_cells: Sequence[Cell] | None = None,
    publish: bool = False,
) -> SweepResult:
    """Run ``cells`` into ``out``, skipping those already done, and rebuild every output.

    Args:
        cells: the cells, in the order rows appear in the CSVs.
        out: sweep directory (created if needed).
        workers: parallel cells (processes, or Ray CPUs for a local Ray).
        backend: ``"local"`` or ``"ray"``.
        suite: suite name, for the manifest.
        command: the command line, for the manifest (default ``sys.argv``).
        display: print progress to stderr.
        plots: write ``plots/``.
        report_cells: the cells the CSVs, leaderboard and plots are rebuilt from
            (default ``cells``). The CLI passes the whole suite, so a run filtered to
            some envs or agents still reports every cell already finished in ``out``;
            cells never run are left out. ``cells`` missing from it are appended.
        publish: publish each learned cell's model into its env's ``models`` directory as
            soon as it is trained (:mod:`benchmarks.runner.publish`), so a sweep that
            outlives its ``out`` (another machine, a lost ``runs/``) resumes from the
            committed models: a rerun evaluates them instead of training again.

    Returns:
        A :class:`SweepResult`; its ``exit_code`` is non-zero if any cell failed.
    """
    from benchmarks.io import atomic_write_json
    from benchmarks.runner import manifest as mf
    from benchmarks.runner.backends import run_backend
    from benchmarks.runner.display import SweepDisplay
    from benchmarks.runner.leaderboard import write_outputs

    out = Path(out)
    ids = [c.id for c in cells]
    if len(set(ids)) != len(ids):
        raise ValueError("duplicate cells in the sweep")
    result = SweepResult(out=out, cells=[(c.env_id, c.agent, c.seed) for c in cells])
    with _Lock(out / ".lock"):
        shutil.rmtree(out / CELLS_DIR / PARTIAL_DIR, ignore_errors=True)  # debris of killed cells
        todo = [c for c in cells if not is_done(out, c)]  # refuses a finished cell defined differently
        for c in report_cells or ():
            is_done(out, c)  # so does the report, for every finished cell it would read
        waits = dependencies(todo, out)  # refuses a cell whose needed model is nowhere, before anything runs
        if publish:
            check_publishable(todo)
        manifest_path = out / "manifest.json"
        manifest = json.loads(manifest_path.read_text()) if manifest_path.is_file() else {}
        invocation = {
            **mf.provenance(list(command) if command is not None else list(sys.argv)),
            "backend": backend,
            "workers": workers,
            "start": mf.now(),
            "end": None,
        }
        manifest["suite"] = suite
        manifest["cells"] = len(cells)
        manifest.setdefault("invocations", []).append(invocation)
        atomic_write_json(manifest_path, manifest)

        result.skipped = [c.id for c in cells if c not in todo]
        screen = SweepDisplay(len(cells), len(result.skipped), enabled=display)

        by_id = {c.id: c for c in todo}

        def on_result(r: CellResult) -> None:
            if r.status == "ok" and publish:
                publish_cell(out, by_id[r.cell_id])
            screen.finished(r)
            if r.status == "ok":
                result.ok.append(r.cell_id)
            elif r.status == "failed":
                result.failed.append((r.cell_id, r.error))

        try:
            for wave in waves(todo, waits, result.failed, on_result):
                run_backend(backend, wave, out, workers, screen.event, on_result)
        finally:
            screen.close()
            try:
                (out / CELLS_DIR / PARTIAL_DIR).rmdir()  # empty unless a cell was interrupted
            except OSError:
                pass
            ids_reported = {c.id for c in report_cells or ()}
            reported = [*(report_cells or ()), *(c for c in cells if c.id not in ids_reported)]
            outputs = write_outputs(out, reported)
            result.runs, result.leaderboard = outputs["runs"], outputs["leaderboard"]
            if plots and result.runs:
                from benchmarks.runner.plots import write_plots

                write_plots(out, reported, result.leaderboard)
            invocation.update(
                end=mf.now(),
                ran=len(todo),
                ok=len(result.ok),
                failed=len(result.failed),
                skipped=len(result.skipped),
            )
            atomic_write_json(manifest_path, manifest)
    return result


def dependencies(todo: Sequence[Cell], out: str | Path) -> dict[str, list[str]]:
    """``{cell id: [ids of this sweep's cells it must wait for]}`` of the cells whose trainer ``needs`` other models.

    A needed model is a published one (the env's ``models`` directory), a finished cell in
    ``out``, or a cell of ``todo``, which then runs first.

    Raises:
        ConfigError: a needed model is in none of those places (before any cell runs).
    """
    from benchmarks import agents
    from benchmarks.runner.cells import inputs_of, provider

    ids = {c.id for c in todo}
    waits: dict[str, list[str]] = {}
    for cell in todo:
        spec = agents.get(cell.agent, cell.env_id)
        if not spec.trainable or cell.model_source is not None:
            continue  # evaluated only: it trains from nothing
        needs = spec.needs_for(cell.env_id, cell.budget)
        pending = [provider(cell, n) for n in needs]
        later = [p.id for p in pending if p.id in ids and p.model_source is None]
        rest = tuple(p.agent for p in pending if p.id not in later)
        inputs_of(cell, rest, out)  # raises, naming the fix, if a needed model is nowhere
        if later:
            waits[cell.id] = later
    return waits


def waves(todo: Sequence[Cell], waits: dict[str, list[str]], failed: list[tuple[str, str]], on_result: Any) -> Any:
    """Yield the cells of ``todo`` in waves: each wave's cells wait only for cells of earlier waves.

    A cell whose needed cell failed is failed itself (through ``on_result``), naming it.
    """
    remaining = list(todo)
    while remaining:
        failed_ids = {cell_id for cell_id, _ in failed}
        left = {c.id for c in remaining}
        ready, blocked = [], []
        for cell in remaining:
            needed = waits.get(cell.id, [])
            broken = [n for n in needed if n in failed_ids]
            if broken:
                on_result(CellResult(cell.id, "failed", f"DependencyFailed: it trains from {broken[0]}, which failed"))
            elif any(n in left for n in needed):
                blocked.append(cell)
            else:
                ready.append(cell)
        if not ready:
            for cell in blocked:  # a cycle in `needs`: refuse rather than wait forever
                on_result(CellResult(cell.id, "failed", "DependencyCycle: its agents' `needs` form a cycle"))
            return
        yield ready
        remaining = blocked


def check_publishable(todo: Sequence[Cell]) -> None:
    """Refuse ``--publish`` for a learned cell whose env names no ``models`` directory to publish into."""
    from benchmarks import agents
    from benchmarks.errors import ConfigError

    for cell in todo:
        if agents.get(cell.agent, cell.env_id).trainable and cell.models is None:
            raise ConfigError(
                f"--publish: {cell.env_id} has no `models:` directory in the suite, so {cell.agent}'s trained model "
                "has nowhere to go; add `models: DIR` to the env's entry"
            )


def publish_cell(out: str | Path, cell: Cell) -> None:
    """Publish a just-trained cell's model into ``cell.models`` and record its digest in the cell's ``cell.json``.

    The digest makes the finished cell one defined by that published model, so the same
    command run again (here, or from a fresh clone where ``out`` is gone) reuses it.
    """
    from benchmarks.io import atomic_write_json
    from benchmarks.runner.cells import cell_dir
    from benchmarks.runner.publish import publish

    d = cell_dir(out, cell)
    if cell.models is None or cell.model_source is not None or not (d / "model").is_dir():
        return  # scripted, or evaluated from a model published already
    publish(out, [cell.agent], cell.models, envs=[cell.env_id], only=cell.id)
    meta = json.loads((d / "cell.json").read_text(encoding="utf-8"))
    meta["model_digest"] = cell.to_json()["model_digest"]
    atomic_write_json(d / "cell.json", meta)
