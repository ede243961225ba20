"""The sweep's progress display: cells done and running, and the current training progress."""

from __future__ import annotations

import sys
import time
from collections.abc import Mapping
from typing import Any, TextIO

from benchmarks.runner.cells import CellResult


class SweepDisplay:
    """Prints one line per finished cell; on a terminal also a live status line.

    Args:
        total: number of cells in the sweep.
        skipped: cells already done before this run.
        stream: where to write (stderr by default).
        enabled: ``False`` silences it entirely.
    """

    def __init__(self, total: int, skipped: int = 0, stream: TextIO | None = None, enabled: bool = True) -> None:
        self.total = total
        self.done = skipped
        self.failed = 0
        self.running: dict[str, str] = {}
        self.stream = stream or sys.stderr
        self.enabled = enabled
        self.live = enabled and getattr(self.stream, "isatty", lambda: False)()
        self._last = 0.0
        if enabled:
            self._print(f"{total} cells, {skipped} already done, {total - skipped} to run")

    def _print(self, line: str) -> None:
        if self.live:
            self.stream.write("\r\x1b[2K")
        self.stream.write(line + "\n")
        self.stream.flush()
        self._status(force=True)

    def _status(self, force: bool = False) -> None:
        if not self.live:
            return
        now = time.monotonic()
        if not force and now - self._last < 0.2:
            return
        self._last = now
        running = "; ".join(f"{cid} {text}".strip() for cid, text in list(self.running.items())[:3])
        line = f"[{self.done}/{self.total} done, {self.failed} failed, {len(self.running)} running] {running}"
        width = 160
        self.stream.write("\r\x1b[2K" + line[:width])
        self.stream.flush()

    def event(self, kind: str, cell_id: str, data: Mapping[str, Any]) -> None:
        """A cell started (``"start"``) or reported training progress (``"progress"``)."""
        if not self.enabled:
            return
        if kind == "start":
            self.running[cell_id] = ""
        elif kind == "progress":
            total = max(int(data.get("total", 0)), 1)
            self.running[cell_id] = f"{data.get('phase', 'train')} {int(data.get('done', 0))}/{total}"
        self._status()

    def finished(self, result: CellResult) -> None:
        """A cell finished, successfully or not."""
        self.running.pop(result.cell_id, None)
        self.done += 1
        if result.status == "failed":
            self.failed += 1
        if not self.enabled:
            return
        if result.status == "ok":
            timing = f"train {result.train_s:.1f} s, eval {result.eval_s:.1f} s"
            self._print(f"  ok     [{self.done}/{self.total}] {result.cell_id} ({timing})")
        else:
            self._print(f"  FAILED [{self.done}/{self.total}] {result.cell_id}: {result.error}")

    def close(self) -> None:
        """End the live line."""
        if self.live:
            self.stream.write("\r\x1b[2K")
            self.stream.flush()
