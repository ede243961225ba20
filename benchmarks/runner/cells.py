"""Cells: one (env, agent, seed), trained if needed, then evaluated, written atomically.

A cell's directory ``DIR/cells/<env>__<agent>__<seed>/`` holds:

- ``cell.json``: what the cell is (env, agent, seed, budget, episodes, eval seed, and the
  SHA-256 of the published model it evaluates, ``model_digest``);
- ``model/``: the trainer's output directory (learned agents only; an agent that
  ``needs`` others' models gets them as ``inputs``: :func:`inputs_of`), including
  ``training_curve.csv`` if the trainer writes one (see docs/csv-schemas.md); or,
  if the cell names a ``models`` directory holding ``<agent>_s<seed>/``, a copy of
  that model, which is then evaluated instead of trained (``timing.json`` says
  ``model_source``);
- ``episodes.csv``: one row per evaluation episode;
- ``metrics.json``: the run-level metrics (:mod:`benchmarks.metrics`);
- ``timing.json``: wall-clock seconds of training and evaluation (never compared);
- ``error.json``: type, message and traceback, if the cell failed;
- ``done``: written last, only if the cell succeeded.

All of it is built in ``DIR/cells/.partial/<id>.<random>/`` and renamed into place
when complete, so a cell killed halfway leaves nothing that looks finished: only a
directory with a ``done`` file counts.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import time
import traceback
import uuid
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

EVAL_SEED_OFFSET = 10_000
"""Evaluation episodes of seed ``s`` use run seed ``s + EVAL_SEED_OFFSET``, so they are
never the episodes a trainer seeded ``s`` would draw with the same derivation."""

CELLS_DIR = "cells"
PARTIAL_DIR = ".partial"
DONE = "done"

CellEvent = Callable[[str, str, Mapping[str, Any]], None]
"""``event(kind, cell_id, data)``: ``kind`` is ``"start"`` or ``"progress"``."""


@dataclass(frozen=True)
class Cell:
    """One (env, agent, seed) of a sweep, with its training budget and episodes."""

    env_id: str
    agent: str
    seed: int
    budget: str = "quick"
    episodes: int = 10
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)
    models: str | None = None

    @property
    def id(self) -> str:
        """Directory name: ``<env with / as ->__<agent>__<seed>``."""
        return f"{self.env_id.replace('/', '-')}__{self.agent}__{self.seed}"

    @property
    def eval_seed(self) -> int:
        """Run seed passed to :func:`benchmarks.evaluation.evaluate`."""
        return self.seed + EVAL_SEED_OFFSET

    @property
    def model_source(self) -> Path | None:
        """The published model this cell evaluates instead of training: ``models/<agent>_s<seed>/``, if it exists."""
        if self.models is None:
            return None
        source = Path(self.models) / f"{self.agent}_s{self.seed}"
        return source if source.is_dir() else None

    def to_json(self) -> dict[str, Any]:
        """The cell as a JSON-ready dict (written to ``cell.json``)."""
        data = asdict(self)
        data["env_kwargs"] = dict(self.env_kwargs)
        data["eval_seed"] = self.eval_seed
        data["id"] = self.id
        source = self.model_source
        data["model_digest"] = model_digest(source) if source is not None else None
        return data


def model_digest(directory: str | Path) -> str:
    """SHA-256 over a model directory's files (relative paths and contents, in sorted order).

    Part of a cell's definition: a published model that was replaced (retrained, re-selected) under
    the same ``<agent>_s<seed>`` name is a different cell, so its old results are never reused."""
    root = Path(directory)
    h = hashlib.sha256()
    for path in sorted(p for p in root.rglob("*") if p.is_file()):
        rel = path.relative_to(root).as_posix().encode()
        h.update(len(rel).to_bytes(8, "little") + rel)
        data = path.read_bytes()
        h.update(len(data).to_bytes(8, "little") + data)
    return h.hexdigest()


@dataclass(frozen=True)
class CellResult:
    """What running a cell returned to the sweep."""

    cell_id: str
    status: str  # "ok", "failed" or "skipped" (already done)
    error: str = ""
    train_s: float = 0.0
    eval_s: float = 0.0


def cell_dir(out: str | Path, cell: Cell) -> Path:
    """Final directory of ``cell`` under sweep directory ``out``."""
    return Path(out) / CELLS_DIR / cell.id


DEFINING_FIELDS = ("env_id", "agent", "seed", "budget", "episodes", "env_kwargs", "models", "model_digest", "eval_seed")
"""What a cell's results depend on: a finished cell is reused only if all of them match."""


def is_done(out: str | Path, cell: Cell) -> bool:
    """Whether ``cell`` finished successfully in a previous run.

    Raises:
        ConfigError: the finished cell was defined differently (another budget, number of
            episodes, ``env_kwargs``, ``models``, or a published model whose files have changed
            since: ``model_digest``): its results would be reported for a cell they do not
            belong to. The message names the fields and the fix.
    """
    from benchmarks.errors import ConfigError

    d = cell_dir(out, cell)
    if not (d / DONE).is_file():
        return False
    try:
        stored = json.loads((d / "cell.json").read_text())
    except (OSError, ValueError) as e:
        raise ConfigError(f"finished cell {d} has no readable cell.json ({e}); delete the directory to rerun it") from e
    now = cell.to_json()
    changed = {k: (stored.get(k), now[k]) for k in DEFINING_FIELDS if stored.get(k) != now[k]}
    if changed:
        diff = "; ".join(f"{k}: finished with {old!r}, the suite now asks {new!r}" for k, (old, new) in changed.items())
        raise ConfigError(
            f"cell {cell.id} in {out} finished with another definition ({diff}). Its results would be "
            f"reported for a cell they do not belong to: delete {d} to rerun it, or use another --out"
        )
    return True


def limit_threads() -> None:
    """One torch/BLAS thread in this process: env vars for libraries not yet imported."""
    for var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS", "NUMEXPR_NUM_THREADS"):
        os.environ[var] = "1"
    import sys

    if "torch" in sys.modules:
        sys.modules["torch"].set_num_threads(1)


def provider(cell: Cell, agent: str) -> Cell:
    """The cell of ``agent`` whose trained model ``cell`` reads: same env, seed, budget and models directory."""
    return Cell(cell.env_id, agent, cell.seed, cell.budget, cell.episodes, cell.env_kwargs, cell.models)


def inputs_of(cell: Cell, needs: tuple[str, ...], out: str | Path) -> dict[str, Path]:
    """``{agent: model directory}`` of what ``cell``'s trainer reads: each needed agent's published model, else its
    finished cell's ``model/`` in ``out``.

    Raises:
        ConfigError: a needed model is in neither place; the message names the fix.
    """
    from benchmarks.errors import ConfigError

    found: dict[str, Path] = {}
    for agent in needs:
        need = provider(cell, agent)
        published = need.model_source
        trained = cell_dir(out, need) / "model"
        if published is not None:
            found[agent] = published
        elif (cell_dir(out, need) / DONE).is_file() and trained.is_dir():
            found[agent] = trained
        else:
            raise ConfigError(
                f"{cell.agent} on {cell.env_id} (seed {cell.seed}) trains from {agent}'s model of the same seed, which is "
                f"neither published ({cell.models or 'the env has no models: directory'}) nor finished in {out}: "
                f"add {agent} to the sweep (--agents ... {agent}) or publish its model"
            )
    return found


def _train(cell: Cell, spec: Any, model_dir: Path, event: CellEvent | None, out: str | Path) -> None:
    from benchmarks.agents import accepted_kwargs

    limit_threads()
    import torch

    torch.set_num_threads(1)
    model_dir.mkdir(parents=True, exist_ok=True)
    last = [0.0]

    def progress(done: int, total: int, phase: str) -> None:
        now = time.monotonic()
        if event is not None and (now - last[0] > 0.25 or done >= total):
            last[0] = now
            event("progress", cell.id, {"done": int(done), "total": int(total), "phase": str(phase)})

    offered = {
        "env_id": cell.env_id,
        "seed": cell.seed,
        "budget": cell.budget,
        "out_dir": model_dir,
        "progress": progress,
    }
    needs = spec.needs_for(cell.env_id, cell.budget)
    if needs:
        offered["inputs"] = inputs_of(cell, needs, out)
    spec.train(**accepted_kwargs(spec.train, offered))


def _evaluate(cell: Cell, spec: Any, model_dir: Path | None) -> list[dict[str, Any]]:
    from benchmarks import agents, envs
    from benchmarks.evaluation import evaluate

    probe = envs.make(cell.env_id, **dict(cell.env_kwargs))
    action_space = probe.action_space
    probe.close()
    agent = agents.make(cell.agent, cell.env_id, model_dir=model_dir, seed=cell.seed, action_space=action_space)
    records = evaluate(cell.env_id, agent, cell.episodes, cell.eval_seed, env_kwargs=cell.env_kwargs)
    return [{"env": cell.env_id, "agent": cell.agent, "seed": cell.seed, **r} for r in records]


def run_cell(cell: Cell, out: str | Path, event: CellEvent | None = None) -> CellResult:
    """Train (if the agent is learned) and evaluate ``cell``, writing its directory atomically.

    A cell already done is skipped. Any exception inside the cell is caught and
    recorded in ``error.json``; the cell is then not done, so a rerun retries it.

    Args:
        cell: the cell.
        out: the sweep directory.
        event: optional ``event(kind, cell_id, data)`` callback for the display.

    Returns:
        The cell's status, error (``"Type: message"``) and timings.
    """
    from benchmarks import agents
    from benchmarks.io import atomic_write_json, atomic_write_text, write_csv
    from benchmarks.metrics import run_metrics
    from benchmarks.plugins import metrics_for

    final = cell_dir(out, cell)
    if (final / DONE).is_file():
        return CellResult(cell.id, "skipped")
    partial = Path(out) / CELLS_DIR / PARTIAL_DIR / f"{cell.id}.{uuid.uuid4().hex[:8]}"
    partial.mkdir(parents=True)
    if event is not None:
        event("start", cell.id, {})
    atomic_write_json(partial / "cell.json", cell.to_json())
    train_s = eval_s = 0.0
    model_source: str | None = None
    status, error = "ok", ""
    try:
        spec = agents.get(cell.agent, cell.env_id)
        model_dir = None
        source = cell.model_source
        if spec.trainable and source is not None:
            model_dir = partial / "model"
            from benchmarks.runner.publish import copy_model

            copy_model(source, model_dir)  # a published model: evaluated, not retrained
            model_source = str(source)
        elif spec.trainable:
            model_dir = partial / "model"
            t0 = time.perf_counter()
            _train(cell, spec, model_dir, event, out)
            train_s = time.perf_counter() - t0
        t0 = time.perf_counter()
        records = _evaluate(cell, spec, model_dir)
        eval_s = time.perf_counter() - t0
        write_csv(partial / "episodes.csv", records)
        # Not key-sorted: the metric spec's display order is the column order of runs.csv.
        metrics = json.dumps(run_metrics(records, metrics_for(cell.env_id)), indent=2)
        atomic_write_text(partial / "metrics.json", metrics + "\n")
    except Exception as exc:  # noqa: BLE001 - a failing cell must never stop the sweep
        status, error = "failed", f"{type(exc).__name__}: {exc}"
        atomic_write_json(
            partial / "error.json",
            {"type": type(exc).__name__, "message": str(exc), "traceback": traceback.format_exc()},
        )
    timing: dict[str, Any] = {"train_s": train_s, "eval_s": eval_s, "pid": os.getpid()}
    if model_source is not None:
        timing["model_source"] = model_source
    atomic_write_json(partial / "timing.json", timing)
    if status == "ok":
        atomic_write_text(partial / DONE, "ok\n")
    install(partial, final)
    return CellResult(cell.id, status, error, train_s, eval_s)


def install(partial: str | Path, final: str | Path) -> None:
    """Move a complete cell directory into place, replacing a failed earlier attempt."""
    final = Path(final)
    if final.exists():
        shutil.rmtree(final)  # a failed attempt (never a done one: those are skipped)
    os.replace(partial, final)
    _fsync_dir(final.parent)


def _fsync_dir(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def read_cell(out: str | Path, cell: Cell) -> dict[str, Any] | None:
    """The recorded state of ``cell``: ``None`` if never run, else status, metrics, error, timing."""
    from benchmarks.io import read_csv

    d = cell_dir(out, cell)
    if not d.is_dir():
        return None
    timing = json.loads((d / "timing.json").read_text()) if (d / "timing.json").is_file() else {}
    if (d / DONE).is_file():
        return {
            "status": "ok",
            "metrics": json.loads((d / "metrics.json").read_text()),
            "episodes": read_csv(d / "episodes.csv"),
            "timing": timing,
            "error": "",
        }
    if (d / "error.json").is_file():
        err = json.loads((d / "error.json").read_text())
        return {
            "status": "failed",
            "metrics": {},
            "episodes": [],
            "timing": timing,
            "error": f"{err['type']}: {err['message']}",
        }
    return None
