"""Progress reporting from trainers.

A trainer may accept ``progress``, a callable ``progress(done, total, phase)`` that it
calls as work advances (``done`` and ``total`` in the phase's own units, e.g. env
steps or epochs; ``phase`` a short name such as ``"expert data"`` or ``"ppo"``). The
CLI passes a :class:`TqdmProgress`; the runner passes one that feeds its display.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import Any, TextIO

Progress = Callable[[int, int, str], None]


def null_progress(done: int, total: int, phase: str) -> None:
    """A progress callback that ignores everything."""


class TqdmProgress:
    """One tqdm bar per phase on a terminal; one line per phase anywhere else (a log file, a pipe).

    A bar redrawn into a file is hundreds of ``\r`` frames on one line, so when ``stream``
    is not a TTY each phase logs ``phase: N/N in S s`` once, when it ends.

    Args:
        stream: where to write (stderr by default).
    """

    def __init__(self, stream: TextIO | None = None) -> None:
        self.stream = stream or sys.stderr
        self.live = bool(getattr(self.stream, "isatty", lambda: False)())
        self._bar: Any = None
        self._phase: str | None = None
        self._state = (0, 0)
        self._start = 0.0

    def __call__(self, done: int, total: int, phase: str) -> None:
        if phase != self._phase:
            self.close()
            self._phase, self._start = phase, time.monotonic()
            if self.live:
                from tqdm import tqdm

                self._bar = tqdm(total=total, desc=phase, unit="", dynamic_ncols=True, leave=True, file=self.stream)
        self._state = (min(done, total), total)
        if self._bar is not None:
            self._bar.total = total
            self._bar.n = min(done, total)
            self._bar.refresh()

    def close(self) -> None:
        """Finish the current phase: close its bar, or log its one line."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None
        elif self._phase is not None:
            done, total = self._state
            self.stream.write(f"{self._phase}: {done:,}/{total:,} in {time.monotonic() - self._start:.1f} s\n")
            self.stream.flush()
        self._phase = None

    def __enter__(self) -> TqdmProgress:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
