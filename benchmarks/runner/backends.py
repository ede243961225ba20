"""Where cells run: a local process pool, or Ray (local or a cluster via ``RAY_ADDRESS``).

Both call :func:`benchmarks.runner.cells.run_cell` and report each result as soon as
it is known. Workers run with one torch/BLAS thread each.
"""

from __future__ import annotations

import io
import multiprocessing as mp
import os
import queue as _queue
import shutil
import signal
import sys
import tarfile
import tempfile
import uuid
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import Any

from benchmarks.errors import missing_extra
from benchmarks.runner.cells import (
    CELLS_DIR,
    PARTIAL_DIR,
    Cell,
    CellEvent,
    CellResult,
    install,
    limit_threads,
    run_cell,
)

OnResult = Callable[[CellResult], None]
BACKENDS: tuple[str, ...] = ("local", "ray")
THREAD_ENV = {v: "1" for v in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS", "NUMEXPR_NUM_THREADS")}
MAX_ATTEMPTS = 2
"""Times a cell is submitted again after its worker process died (segfault, OOM kill)."""

# ------------------------------------------------------------------ local pool
_EVENTS: Any = None


def _init_worker(events: Any) -> None:
    global _EVENTS
    _EVENTS = events
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the driver's: it stops the workers
    limit_threads()


def _queue_event(kind: str, cell_id: str, data: Any) -> None:
    if _EVENTS is not None:
        _EVENTS.put((kind, cell_id, dict(data)))


def _pool_cell(cell: Cell, out: str) -> CellResult:
    return run_cell(cell, out, _queue_event)


def run_local(cells: Sequence[Cell], out: str | Path, workers: int, event: CellEvent, on_result: OnResult) -> None:
    """Run ``cells`` on ``workers`` processes (in this process if ``workers == 1``).

    The pool forks where the platform allows it, so agents registered in this
    process (e.g. from a script or a notebook) exist in the workers too.
    """
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers!r}")
    limit_threads()
    if workers == 1:
        for cell in cells:
            on_result(run_cell(cell, out, event))
        return
    method = "fork" if "fork" in mp.get_all_start_methods() else "spawn"
    ctx = mp.get_context(method)
    attempts = {cell.id: 0 for cell in cells}
    todo = list(cells)
    while todo:
        events = ctx.Queue()
        pool = ProcessPoolExecutor(
            max_workers=min(workers, len(todo)), mp_context=ctx, initializer=_init_worker, initargs=(events,)
        )
        futures = {pool.submit(_pool_cell, cell, str(out)): cell for cell in todo}
        todo = []
        try:
            pending = set(futures)
            while pending:
                finished, pending = wait(pending, timeout=0.2, return_when=FIRST_COMPLETED)
                _drain(events, event)
                for future in finished:
                    cell = futures[future]
                    try:
                        on_result(future.result())
                    except BrokenProcessPool:
                        attempts[cell.id] += 1
                        if attempts[cell.id] < MAX_ATTEMPTS:
                            todo.append(cell)
                        else:
                            on_result(
                                CellResult(
                                    cell.id,
                                    "failed",
                                    "BrokenProcessPool: a worker process died (killed or crashed) while this cell was queued or running",
                                )
                            )
            _drain(events, event)
        except BaseException:
            # Ctrl-C or an error in the driver: stop now. Cells that were running
            # leave only debris in cells/.partial/, and a rerun redoes them.
            for process in list(getattr(pool, "_processes", {}).values()):
                process.terminate()
            pool.shutdown(wait=False, cancel_futures=True)
            raise
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
            events.close()


def _drain(events: Any, event: CellEvent) -> None:
    while True:
        try:
            kind, cell_id, data = events.get_nowait()
        except (_queue.Empty, OSError, ValueError):
            return
        event(kind, cell_id, data)


# ------------------------------------------------------------------------- ray
def _import_ray() -> Any:
    try:
        import ray
    except ImportError as exc:
        raise missing_extra("ray", "ray") from exc
    return ray


def _inputs_archive(cell: Cell, spec: Any, out: str | Path) -> bytes:
    """The models ``cell``'s trainer needs, as a tar of ``<provider cell id>/model`` (empty if it needs none).

    A Ray node may share no file system with the driver: the worker unpacks them into its
    own sweep directory, where :func:`benchmarks.runner.cells.inputs_of` finds them.
    """
    from benchmarks.runner.cells import DONE, inputs_of, provider

    needs = spec.needs_for(cell.env_id, cell.budget)
    if not needs or cell.model_source is not None:
        return b""
    buffer = io.BytesIO()
    with tarfile.open(fileobj=buffer, mode="w") as tar:
        for agent, path in inputs_of(cell, needs, out).items():
            cell_id = provider(cell, agent).id
            tar.add(path, arcname=f"{cell_id}/model")
            info = tarfile.TarInfo(f"{cell_id}/{DONE}")
            info.size = 3
            tar.addfile(info, io.BytesIO(b"ok\n"))
    return buffer.getvalue()


def _ray_cell(cell: Cell, spec: Any, inputs: bytes = b"") -> tuple[CellResult, bytes]:
    """Run one cell in a Ray worker, in a private temp dir, and return it as a tar archive."""
    from benchmarks import agents
    from benchmarks.errors import UnknownAgentError

    limit_threads()
    try:
        agents.get(cell.agent, cell.env_id)
    except UnknownAgentError:  # registered only in the driver (a script): ship it
        agents.register(
            spec.name, spec.factory, envs=spec.envs, train=spec.train, description=spec.description, needs=spec.needs
        )
    tmp = tempfile.mkdtemp(prefix="drivebench-ray-")
    try:
        if inputs:
            with tarfile.open(fileobj=io.BytesIO(inputs), mode="r") as tar:
                tar.extractall(Path(tmp) / CELLS_DIR, filter="data")
        result = run_cell(cell, tmp)
        buffer = io.BytesIO()
        with tarfile.open(fileobj=buffer, mode="w") as tar:
            tar.add(Path(tmp) / CELLS_DIR / cell.id, arcname=cell.id)
        return result, buffer.getvalue()
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _unpack(out: str | Path, cell: Cell, archive: bytes) -> None:
    partial_root = Path(out) / CELLS_DIR / PARTIAL_DIR / f"{cell.id}.{uuid.uuid4().hex[:8]}"
    partial_root.mkdir(parents=True)
    with tarfile.open(fileobj=io.BytesIO(archive), mode="r") as tar:
        tar.extractall(partial_root, filter="data")
    install(partial_root / cell.id, Path(out) / CELLS_DIR / cell.id)
    shutil.rmtree(partial_root, ignore_errors=True)


def run_ray(cells: Sequence[Cell], out: str | Path, workers: int, event: CellEvent, on_result: OnResult) -> None:
    """Run ``cells`` as Ray tasks of one CPU each.

    Connects to ``RAY_ADDRESS`` if it is set (a cluster), else starts a local Ray
    with ``workers`` CPUs. Each task writes its cell in a temp dir on its node and
    returns it as an archive, so the cluster needs no shared file system; the
    driver installs it atomically under ``out``.

    Raises:
        MissingExtraError: ray is not installed (``pip install 'drivebench[ray]'``).
    """
    from benchmarks import agents

    ray = _import_ray()
    started = False
    if not ray.is_initialized():
        runtime_env = {"env_vars": dict(THREAD_ENV)}
        if os.environ.get("RAY_ADDRESS"):
            ray.init(runtime_env=runtime_env, log_to_driver=False)
        else:
            ray.init(num_cpus=workers, include_dashboard=False, runtime_env=runtime_env, log_to_driver=False)
        started = True
    try:
        remote = ray.remote(num_cpus=1, max_retries=MAX_ATTEMPTS - 1)(_ray_cell)
        pending: dict[Any, Cell] = {}
        for cell in cells:
            spec = agents.get(cell.agent, cell.env_id)
            pending[remote.remote(cell, spec, _inputs_archive(cell, spec, out))] = cell
            event("start", cell.id, {})
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            cell = pending.pop(ready[0])
            try:
                result, archive = ray.get(ready[0])
            except Exception as exc:  # noqa: BLE001 - a lost worker fails its cell only
                on_result(CellResult(cell.id, "failed", f"{type(exc).__name__}: {exc}".splitlines()[0]))
                continue
            _unpack(out, cell, archive)
            on_result(result)
    finally:
        if started:
            ray.shutdown()


def run_backend(
    name: str, cells: Sequence[Cell], out: str | Path, workers: int, event: CellEvent, on_result: OnResult
) -> None:
    """Dispatch to :func:`run_local` or :func:`run_ray`."""
    if name == "local":
        run_local(cells, out, workers, event, on_result)
    elif name == "ray":
        run_ray(cells, out, workers, event, on_result)
    else:
        raise ValueError(f"unknown backend {name!r}; use one of {', '.join(BACKENDS)}")
    sys.stderr.flush()
