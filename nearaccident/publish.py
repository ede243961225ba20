"""Publish the near-accident models of a finished sweep, small and weights-only.

``python -m nearaccident.publish SWEEP_DIR OUT_DIR`` copies the model directory of every
finished learned near-accident cell of ``SWEEP_DIR`` (a ``drivebench run --out`` directory)
into ``OUT_DIR/<agent>_s<seed>/``, the layout a suite's ``models:`` key reads
(docs/results/nearaccident/models/README.md). It keeps what inference and provenance
need (weights, their JSON, the recipe, losses and curves, timings, the dataset's
metadata) and leaves out the demonstrations' arrays (``expert_data.npz``), which no
agent reads. It refuses a model over :data:`MAX_BYTES`.
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

from benchmarks.errors import ConfigError

LEARNED: tuple[str, ...] = ("bc", "coil-timid", "coil-normal", "coil-aggressive", "hrl", "hrl-5", "hrl-scratch", "ppo")
LEFT_OUT: tuple[str, ...] = ("expert_data.npz",)
MAX_BYTES = 1_000_000


def publish_cell(model_dir: str | Path, dest: str | Path) -> int:
    """Copy one trained model directory to ``dest`` (replaced if it exists); returns its size in bytes.

    Raises:
        ConfigError: the published copy would exceed :data:`MAX_BYTES`.
    """
    model_dir, dest = Path(model_dir), Path(dest)
    files = sorted(f for f in model_dir.iterdir() if f.is_file() and f.name not in LEFT_OUT)
    size = sum(f.stat().st_size for f in files)
    if size > MAX_BYTES:
        raise ConfigError(f"{model_dir} would publish {size} bytes, over {MAX_BYTES}; published models stay under 1 MB")
    tmp = dest.with_name(dest.name + ".tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    for f in files:
        shutil.copy2(f, tmp / f.name)
    shutil.rmtree(dest, ignore_errors=True)
    tmp.rename(dest)
    return size


def publish(sweep: str | Path, out: str | Path, env_id: str = "nearaccident/Intersection-v0") -> list[str]:
    """Publish every finished learned cell of ``env_id`` in ``sweep``; returns the ``<agent>_s<seed>`` names."""
    cells = Path(sweep) / "cells"
    if not cells.is_dir():
        raise ConfigError(f"{sweep} has no cells/ directory; pass the --out directory of a `drivebench run`")
    done = []
    for cell in sorted(cells.iterdir()):
        if not (cell / "done").is_file() or not (cell / "model").is_dir():
            continue
        meta = json.loads((cell / "cell.json").read_text())
        if meta["env_id"] != env_id or meta["agent"] not in LEARNED:
            continue
        name = f"{meta['agent']}_s{meta['seed']}"
        publish_cell(cell / "model", Path(out) / name)
        done.append(name)
    return done


def main(argv: list[str] | None = None) -> None:
    """Command line: ``python -m nearaccident.publish SWEEP_DIR OUT_DIR``."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("sweep", help="a `drivebench run --out` directory")
    p.add_argument("out", help="e.g. docs/results/nearaccident/models")
    a = p.parse_args(argv)
    for name in publish(a.sweep, a.out):
        print(name)


if __name__ == "__main__":
    main()
