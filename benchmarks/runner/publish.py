"""``drivebench publish``: copy a sweep's trained models into a committed models directory, inference-only.

``drivebench publish RUN_DIR --agents hrl bc --to MODELS_DIR [--envs ID ...]`` copies the
``model/`` of every finished learned cell of ``RUN_DIR`` (a ``drivebench run --out``
directory) whose agent is named into ``MODELS_DIR/<agent>_s<seed>/``: the layout a suite
entry's ``models:`` key reads, so those cells are evaluated from the copy, never retrained.

What is kept is what inference and provenance need: the top-level files of the model
directory except :data:`LEFT_OUT` (demonstration arrays, SB3 zips, pickles) and no
subdirectory (checkpoints). Weights files of :data:`SHARED_MIN_BYTES` or more go once into
the content-addressed store ``MODELS_DIR/blobs/<sha256>.safetensors``
(:func:`benchmarks.learners.modelio.blob_path`): agents that share a network (the
``coil-*`` agents and the hierarchies of one seed) then share one copy, which every load
verifies against the SHA-256 its metadata records. ``provenance.json`` records the cell,
the sweep's command, commit and date, and every file's SHA-256.

An SB3 policy saved with its critics (``kind: sb3-policy`` without ``inference_only``) is
published as its inference-only export (:func:`benchmarks.learners.sb3.export_inference`:
the actor, no critics or value heads; it acts identically). Each published model is written
to a temporary directory and renamed into place, and a model over :data:`MAX_BYTES` (its
files plus its share of the store) is refused.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import shutil
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from benchmarks.errors import ConfigError

MAX_BYTES = 1_000_000
"""A published model (its files and the store entries it references) stays under 1 MB."""

SHARED_MIN_BYTES = 64 * 1024
"""Weights files this large are stored once, by digest, in ``MODELS_DIR/blobs/``."""

LEFT_OUT: tuple[str, ...] = ("*.npz", "*.zip", "*.pkl", "*.pt", "*.pth")
"""Files no agent reads at inference: demonstration arrays and foreign or pickled formats."""

PROVENANCE = "provenance.json"


@dataclass(frozen=True)
class Published:
    """One published model: its name, directory, size in bytes and the store entries it references."""

    name: str
    path: Path
    bytes: int
    shared: tuple[str, ...]


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _left_out(name: str) -> bool:
    from fnmatch import fnmatch

    return any(fnmatch(name, pattern) for pattern in LEFT_OUT)


def _model_metadata(model_dir: Path) -> list[tuple[Path, dict]]:
    """``(path, metadata)`` of every drivebench model JSON in ``model_dir`` (other JSON files are skipped)."""
    found = []
    for meta_path in sorted(model_dir.glob("*.json")):
        try:
            meta = json.loads(meta_path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue
        if isinstance(meta, dict) and meta.get("format") == "drivebench-model":
            found.append((meta_path, meta))
    return found


def _shared_weights(model_dir: Path) -> dict[str, str]:
    """``{weights file name: sha256}`` of the model files large enough for the store, verified against their JSON."""
    out: dict[str, str] = {}
    for meta_path, meta in _model_metadata(model_dir):
        weights = model_dir / str(meta.get("weights", ""))
        if not weights.is_file() or weights.stat().st_size < SHARED_MIN_BYTES:
            continue
        digest = _sha256(weights)
        if digest != meta.get("sha256"):
            raise ConfigError(
                f"{weights} does not match the sha256 in {meta_path.name}: the model is corrupt or was modified; "
                "retrain it rather than publish it"
            )
        out[weights.name] = digest
    return out


def _full_sb3_policies(model_dir: Path) -> list[str]:
    """The names (``<name>.json``) of the SB3 policies in ``model_dir`` saved with critics an export can drop."""
    from benchmarks.learners.sb3 import INFERENCE_PREFIXES, KIND

    names = []
    for meta_path, meta in _model_metadata(model_dir):
        config = meta.get("config") or {}
        if meta.get("kind") == KIND and config.get("algo") in INFERENCE_PREFIXES and not config.get("inference_only"):
            names.append(meta_path.stem)
    return names


def _inference_copy(model_dir: Path, staging: Path) -> Path:
    """``model_dir`` with each full SB3 policy replaced by its inference-only export, in ``staging``
    (``model_dir`` itself when it holds none)."""
    from benchmarks.learners.sb3 import export_inference

    full = _full_sb3_policies(model_dir)
    if not full:
        return model_dir
    staging.mkdir(parents=True)
    for f in model_dir.iterdir():
        if f.is_file() and not _left_out(f.name) and f.name != PROVENANCE:
            shutil.copy2(f, staging / f.name)
    for name in full:
        for suffix in (".json", ".safetensors"):
            (staging / f"{name}{suffix}").unlink(missing_ok=True)
        export_inference(model_dir, staging, name)
    return staging


def publish_model(model_dir: str | Path, models: str | Path, name: str, provenance: dict) -> Published:
    """Publish one trained model directory as ``models/name/`` (replacing it), sharing large weights by digest.

    Raises:
        ConfigError: ``model_dir`` is not a directory, a weights file fails its checksum, or the
            published model would exceed :data:`MAX_BYTES`.
    """
    import tempfile

    model_dir = Path(model_dir)
    if not model_dir.is_dir():
        raise ConfigError(f"{model_dir} is not a model directory; pass a finished cell's model/")
    with tempfile.TemporaryDirectory(prefix="drivebench-publish-") as tmp:
        return _publish_model(_inference_copy(model_dir, Path(tmp) / "model"), models, name, provenance)


def _publish_model(model_dir: Path, models: str | Path, name: str, provenance: dict) -> Published:
    from benchmarks.io import atomic_write_bytes, atomic_write_json
    from benchmarks.learners.modelio import blob_path

    models = Path(models)
    shared = _shared_weights(model_dir)
    files = sorted(f for f in model_dir.iterdir() if f.is_file() and not _left_out(f.name) and f.name != PROVENANCE)
    size = sum(f.stat().st_size for f in files)
    if size > MAX_BYTES:
        raise ConfigError(
            f"{model_dir} would publish {size:,} bytes as {name}, over {MAX_BYTES:,}; published models stay under "
            "1 MB (leave such a model out and document the command that rebuilds it)"
        )
    dest = models / name
    tmp = models / f".{name}.tmp{os.getpid()}"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    try:
        for f in files:
            if f.name in shared:
                target = blob_path(models, shared[f.name])
                if not target.is_file():
                    atomic_write_bytes(target, f.read_bytes())
                continue
            shutil.copy2(f, tmp / f.name)
        record = {
            **provenance,
            "name": name,
            "files": {f.name: _sha256(tmp / f.name) for f in sorted(tmp.iterdir())},
            "shared": {file: f"blobs/{digest}.safetensors" for file, digest in sorted(shared.items())},
        }
        atomic_write_json(tmp / PROVENANCE, record)
        shutil.rmtree(dest, ignore_errors=True)
        os.replace(tmp, dest)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return Published(name, dest, size, tuple(sorted(shared.values())))


def copy_model(source: str | Path, dest: str | Path) -> None:
    """Copy a published model directory to ``dest`` as a self-contained one: its shared weights come along
    from the models directory's store (the runner evaluates a cell's own copy)."""
    source, dest = Path(source), Path(dest)
    shutil.copytree(source, dest)
    provenance = source / PROVENANCE
    if provenance.is_file():
        for name, blob in (json.loads(provenance.read_text(encoding="utf-8")).get("shared") or {}).items():
            shutil.copy2(source.parent / blob, dest / name)


def _sweep_provenance(run_dir: Path) -> dict:
    """The sweep's last invocation (command, commit, date) from its ``manifest.json``."""
    manifest_path = run_dir / "manifest.json"
    if not manifest_path.is_file():
        return {}
    manifest = json.loads(manifest_path.read_text(encoding="utf-8"))
    last = (manifest.get("invocations") or [{}])[-1]
    return {
        "command": last.get("command"),
        "commit": (last.get("git") or {}).get("commit"),
        "trained_at": last.get("end") or last.get("start"),
    }


def finished_models(
    run_dir: str | Path, agents: Iterable[str], envs: Sequence[str] | None = None, only: str | None = None
) -> list[Path]:
    """The finished cells of ``run_dir`` with a ``model/`` whose agent is one of ``agents`` (and env one of ``envs``;
    the cell ``only``, if given).

    Raises:
        ConfigError: ``run_dir`` has no ``cells/``; an agent has no such cell; or two envs would publish
            the same ``<agent>_s<seed>`` (name the env with ``envs``).
    """
    from benchmarks.runner.cells import CELLS_DIR, DONE

    cells = Path(run_dir) / CELLS_DIR
    if not cells.is_dir():
        raise ConfigError(f"{run_dir} has no {CELLS_DIR}/ directory; pass the --out directory of a `drivebench run`")
    wanted = list(agents)
    found: dict[str, Path] = {}
    envs_of: dict[str, str] = {}
    for cell in sorted(cells.iterdir()):
        if only is not None and cell.name != only:
            continue
        if not (cell / DONE).is_file() or not (cell / "model").is_dir():
            continue
        meta = json.loads((cell / "cell.json").read_text(encoding="utf-8"))
        if meta["agent"] not in wanted or (envs is not None and meta["env_id"] not in envs):
            continue
        if meta.get("model_digest"):  # evaluated from a published model: nothing new to publish
            continue
        name = f"{meta['agent']}_s{meta['seed']}"
        if name in found and envs_of[name] != meta["env_id"]:
            raise ConfigError(
                f"{run_dir} has {name} on {envs_of[name]} and {meta['env_id']}; a models directory serves one env: "
                "pick it with --envs"
            )
        found[name], envs_of[name] = cell, meta["env_id"]
    missing = [a for a in wanted if not any(n.rsplit("_s", 1)[0] == a for n in found)]
    if missing:
        raise ConfigError(
            f"{run_dir} has no finished, trained cell of {', '.join(map(repr, missing))}"
            + (f" on {', '.join(envs)}" if envs else "")
            + "; check the agent names (`drivebench list`) or finish the sweep first"
        )
    return [found[n] for n in sorted(found)]


def publish(
    run_dir: str | Path,
    agents: Iterable[str],
    models: str | Path,
    envs: Sequence[str] | None = None,
    only: str | None = None,
) -> list[Published]:
    """Publish the trained models of ``agents`` in ``run_dir`` into ``models`` (only the cell id ``only``, if given)."""
    run_dir = Path(run_dir)
    sweep = _sweep_provenance(run_dir)
    out = []
    for cell in finished_models(run_dir, agents, envs, only):
        meta = json.loads((cell / "cell.json").read_text(encoding="utf-8"))
        provenance = {
            "env_id": meta["env_id"],
            "agent": meta["agent"],
            "seed": meta["seed"],
            "budget": meta["budget"],
            "cell": meta["id"],
            **sweep,
        }
        out.append(publish_model(cell / "model", models, f"{meta['agent']}_s{meta['seed']}", provenance))
    return out


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of ``drivebench publish``."""
    p.add_argument("run_dir", type=Path, help="a `drivebench run --out` directory")
    p.add_argument("--agents", nargs="+", required=True, metavar="NAME", help="the learned agents to publish")
    p.add_argument("--to", type=Path, required=True, metavar="MODELS_DIR", help="e.g. docs/results/nearaccident/models")
    p.add_argument("--envs", nargs="+", metavar="ID", help="only these env IDs (needed if several envs trained them)")


def main(args: argparse.Namespace) -> int:
    """Run ``drivebench publish``; prints one line per published model."""
    for p in publish(args.run_dir, args.agents, args.to, args.envs):
        store = f", sharing {len(p.shared)} weights file(s) from {args.to / 'blobs'}" if p.shared else ""
        print(f"published {p.path} ({p.bytes:,} bytes{store})")
    return 0
