"""Progress reporting from trainers.

A trainer may accept ``progress``, a callable ``progress(done, total, phase)`` that it
calls as work advances (``done`` and ``total`` in the phase's own units, e.g. env
steps or epochs; ``phase`` a short name such as ``"expert data"`` or ``"ppo"``). The
CLI passes a :class:`TqdmProgress`; the runner passes one that feeds its display.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

Progress = Callable[[int, int, str], None]


def null_progress(done: int, total: int, phase: str) -> None:
    """A progress callback that ignores everything."""


class TqdmProgress:
    """One tqdm bar per phase, for the terminal."""

    def __init__(self) -> None:
        self._bar: Any = None
        self._phase: str | None = None

    def __call__(self, done: int, total: int, phase: str) -> None:
        from tqdm import tqdm

        if phase != self._phase:
            self.close()
            self._phase = phase
            self._bar = tqdm(total=total, desc=phase, unit="", dynamic_ncols=True, leave=True)
        self._bar.total = total
        self._bar.n = min(done, total)
        self._bar.refresh()

    def close(self) -> None:
        """Finish the current bar."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def __enter__(self) -> TqdmProgress:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
