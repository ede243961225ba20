"""``manifest.json``: where a sweep's numbers came from."""

from __future__ import annotations

import datetime as _dt
import os
import platform
import subprocess
import sys
from importlib import metadata
from pathlib import Path
from typing import Any

PACKAGES = ("drivebench", "torch", "highway-env", "pymunk", "gymnasium", "stable-baselines3", "numpy", "scipy", "ray")


def now() -> str:
    """The current UTC time, ISO 8601 with seconds."""
    return _dt.datetime.now(_dt.UTC).replace(microsecond=0).isoformat()


def _version(package: str) -> str | None:
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return None


ROOT = Path(__file__).resolve().parents[2]
"""The drivebench checkout (paths inside it are recorded relative to it)."""


def portable(path: str | Path) -> str:
    """``path`` as a manifest records it: relative to the checkout (``runs/x``, ``.venv/bin/python3``) when it lies
    inside it, so a committed manifest names no user's home directory; otherwise as given."""
    path = Path(path)
    if path.is_absolute():
        try:
            return path.relative_to(ROOT).as_posix()
        except ValueError:
            return str(path)
    return path.as_posix()


def git_commit() -> dict[str, Any]:
    """The git commit of the drivebench source tree, and whether it had local changes."""
    root = ROOT
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, timeout=10, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=root,
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return {"commit": None, "dirty": None}
    return {"commit": commit, "dirty": bool(dirty)}


def provenance(command: list[str]) -> dict[str, Any]:
    """The provenance block of one invocation (without its end time)."""
    return {
        "command": command,
        "versions": {"python": platform.python_version(), **{p: _version(p) for p in PACKAGES}},
        "git": git_commit(),
        "machine": {
            "cpu_count": os.cpu_count(),
            "platform": platform.platform(),
            "processor": platform.machine(),
        },
        "executable": portable(sys.executable),
    }
