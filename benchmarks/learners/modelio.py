"""Weights-only model files: safetensors tensors plus JSON metadata.

A model ``NAME`` in a directory is two files:

- ``NAME.safetensors``: the tensors, in the `safetensors` format (a JSON header and
  raw little-endian buffers). Loading it parses data; it cannot run code.
- ``NAME.json``: ``{"format": "drivebench-model", "format_version": 2, "kind": ...,
  "config": {...}, "weights": "NAME.safetensors", "sha256": ..., "code_version": ...,
  "meta_sha256": ...}``. ``kind`` names what the tensors are (e.g. ``"coil"``,
  ``"sb3-policy"``) and ``config`` is the plain-data config needed to rebuild the
  network around them. ``sha256`` covers the weights file and ``meta_sha256`` the
  metadata itself (its canonical JSON without that field), so an edited config is
  refused as well as an edited tensor. Version 1 files (no ``meta_sha256``) still
  load; ``python -m benchmarks.learners.modelio upgrade DIR`` adds it.

Several published models may share one network (the CoIL net of a seed serves the
``coil-*`` agents and the hierarchies built on it). A published model directory then
holds only ``NAME.json``, and the tensors live once in the models directory's
content-addressed store, ``<models>/blobs/<sha256>.safetensors`` (:data:`BLOBS_DIR`),
found by the ``sha256`` the metadata records and checked against it like a local file
(:func:`weights_file`; written by ``drivebench publish``).

A loader rebuilds the network from ``config`` only after checking it against the
stored tensors: :func:`meta_state_shapes` builds the network on torch's ``meta``
device (no memory) and :func:`check_state_shapes` compares every parameter's shape.
A config edited to ask for a huge network is refused before anything is allocated.

Nothing here calls :mod:`pickle`, ``torch.load`` or SB3's zip loader (whose ``data``
entries are cloudpickled: ``stable_baselines3/common/save_util.py``, ``json_to_data``),
so a model file someone sends you can be inspected and evaluated safely. A missing,
corrupt, tampered or foreign file raises :class:`benchmarks.errors.ModelFileError`
naming the file and what was expected.
"""

from __future__ import annotations

import hashlib
import json
import struct
import subprocess
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
import torch

from benchmarks.errors import ModelFileError
from benchmarks.io import atomic_write_bytes, atomic_write_json

FORMAT = "drivebench-model"
FORMAT_VERSION = 2
READABLE_VERSIONS = (1, 2)
"""Version 2 added ``meta_sha256``; version 1 files load without that check."""
_MAX_HEADER = 100 * 1024 * 1024  # safetensors' own header limit


@dataclass(frozen=True)
class LoadedModel:
    """Tensors and metadata of one model file.

    Attributes:
        tensors: name -> tensor, on CPU.
        kind: what the tensors are, as saved.
        config: the plain-data config saved beside them.
        meta: the whole JSON metadata.
    """

    tensors: dict[str, torch.Tensor]
    kind: str
    config: dict[str, Any]
    meta: dict[str, Any]


@lru_cache(maxsize=1)
def code_version() -> str:
    """``drivebench <version>+g<commit>[-dirty]`` of the running code, as far as known."""
    from importlib import metadata

    try:
        version = metadata.version("drivebench")
    except metadata.PackageNotFoundError:
        version = "unknown"
    root = Path(__file__).resolve().parents[2]
    try:
        commit = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "--short", "HEAD"],
            capture_output=True,
            text=True,
            timeout=5,
            check=True,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            timeout=5,
            check=True,
        ).stdout.strip()
        return f"drivebench {version}+g{commit}{'-dirty' if dirty else ''}"
    except (OSError, subprocess.SubprocessError):
        return f"drivebench {version}"


BLOBS_DIR = "blobs"
"""The content-addressed store of a models directory: ``blobs/<sha256>.safetensors``."""


def blob_path(models_dir: str | Path, digest: str) -> Path:
    """Where the store of ``models_dir`` keeps the weights whose SHA-256 is ``digest``."""
    return Path(models_dir) / BLOBS_DIR / f"{digest}.safetensors"


def weights_file(directory: str | Path, name: str, meta: Mapping[str, Any]) -> Path:
    """The weights of model ``name``: ``directory/NAME.safetensors``, else the shared store's copy.

    The store is the parent directory's ``blobs/`` (a published model sits in
    ``<models>/<agent>_s<seed>/``). Either file is verified against ``meta["sha256"]`` by
    :func:`load_model`; a missing one is named with both places looked in.
    """
    local = paths(directory, name)[0]
    if local.is_file():
        return local
    digest = meta.get("sha256")
    if isinstance(digest, str) and len(digest) == 64 and all(c in "0123456789abcdef" for c in digest):
        shared = blob_path(Path(directory).parent, digest)
        if shared.is_file():
            return shared
        where = f"{local} or {shared}"
    else:
        where = str(local)
    raise ModelFileError(
        f"model {name!r} in {directory}: its weights are in neither {where}. "
        "Copy the whole models directory (with its blobs/), or re-publish it with `drivebench publish`"
    )


def paths(directory: str | Path, name: str) -> tuple[Path, Path]:
    """``(weights_path, metadata_path)`` of model ``name`` in ``directory``."""
    directory = Path(directory)
    return directory / f"{name}.safetensors", directory / f"{name}.json"


def save_model(
    directory: str | Path,
    name: str,
    tensors: Mapping[str, torch.Tensor | np.ndarray],
    *,
    kind: str,
    config: Mapping[str, Any] | None = None,
) -> Path:
    """Write model ``name`` (tensors + JSON metadata) into ``directory``, atomically.

    Args:
        directory: model directory (created if needed).
        name: file stem, e.g. ``"coil"``.
        tensors: name -> tensor or array; stored contiguous, on CPU.
        kind: what the tensors are, checked on load.
        config: plain JSON-serialisable data needed to rebuild the network.

    Returns:
        The metadata path.
    """
    from safetensors.torch import save

    weights_path, meta_path = paths(directory, name)
    flat: dict[str, torch.Tensor] = {}
    aliases: dict[str, str] = {}  # name -> stored name, for tensors sharing memory (e.g. a shared backbone)
    seen: dict[tuple[int, tuple[int, ...], tuple[int, ...]], str] = {}
    for k, v in tensors.items():
        t = torch.as_tensor(v).detach().cpu()
        key = (t.data_ptr(), tuple(t.shape), tuple(t.stride()))
        if t.numel() and key in seen:
            aliases[k] = seen[key]
            continue
        seen[key] = k
        flat[k] = t.contiguous().clone() if not t.is_contiguous() else t
    blob = _canonical_header(
        save(flat, metadata={"format": FORMAT, "format_version": str(FORMAT_VERSION), "kind": kind})
    )
    atomic_write_bytes(weights_path, blob)
    meta = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "kind": kind,
        "config": dict(config or {}),
        "weights": weights_path.name,
        "aliases": aliases,
        "sha256": hashlib.sha256(blob).hexdigest(),
        "code_version": code_version(),
    }
    meta["meta_sha256"] = meta_checksum(meta)  # also fails here, not at load time, on non-plain config
    return atomic_write_json(meta_path, meta)


def _canonical_header(blob: bytes) -> bytes:
    """``blob`` with its safetensors header's ``__metadata__`` keys sorted.

    The safetensors writer serialises the metadata from a hash map, so the same model
    saved twice gave files that differed in that order (and in their sha256). The header
    is rewritten in place: same keys, same compact JSON, so the same length and offsets.
    """
    n = int.from_bytes(blob[:8], "little")
    header = json.loads(blob[8 : 8 + n])
    if "__metadata__" in header:
        header["__metadata__"] = dict(sorted(header["__metadata__"].items()))
    text = json.dumps(header, separators=(",", ":")).encode("utf-8")
    if len(text) > n:  # cannot happen for a header safetensors wrote itself; keep its bytes then
        return blob
    return blob[:8] + text.ljust(n, b" ") + blob[8 + n :]


def meta_checksum(meta: Mapping[str, Any]) -> str:
    """sha256 of ``meta``'s canonical JSON (sorted keys, no spaces), ``meta_sha256`` left out."""
    body = {k: v for k, v in meta.items() if k != "meta_sha256"}
    return hashlib.sha256(json.dumps(body, sort_keys=True, separators=(",", ":")).encode("utf-8")).hexdigest()


def _sniff(blob: bytes, path: Path) -> None:
    """Refuse anything that is not a well-formed safetensors buffer, before parsing it.

    A safetensors file starts with an 8-byte little-endian header length followed by a
    JSON object. Pickles (``\\x80`` protocol byte) and zips (torch.save, SB3) fail
    that check and get a message saying what they look like.
    """
    header_len = struct.unpack("<Q", blob[:8])[0] if len(blob) >= 8 else -1
    if 0 < header_len <= min(_MAX_HEADER, len(blob) - 8) and blob[8:9] == b"{":
        return
    if blob[:4] == b"PK\x03\x04":
        raise ModelFileError(
            f"{path} is a zip archive (a torch.save or SB3 .zip file?). Those can carry pickled "
            "code and are not loaded; re-export the weights with benchmarks.learners.modelio.save_model"
        )
    if blob[:1] == b"\x80":
        raise ModelFileError(
            f"{path} looks like a Python pickle. drivebench model files are weights-only "
            "(safetensors) and are never unpickled; re-export the model with "
            "benchmarks.learners.modelio.save_model"
        )
    raise ModelFileError(
        f"{path} is not a safetensors file ({len(blob)} bytes, bad header): corrupt or foreign; "
        "expected a file written by benchmarks.learners.modelio.save_model"
    )


def load_model(directory: str | Path, name: str, *, kind: str | None = None) -> LoadedModel:
    """Read model ``name`` from ``directory`` without executing anything in it.

    Args:
        directory: model directory.
        name: file stem.
        kind: if given, the kind the file must hold.

    Raises:
        ModelFileError: a file is missing, corrupt, tampered with (checksum), of a
            foreign format or version, of another kind, or a pickle/zip.
    """
    from safetensors import SafetensorError
    from safetensors.torch import load

    weights_path, meta_path = paths(directory, name)
    if not meta_path.is_file():
        missing = [str(p) for p in (meta_path, weights_path) if not p.is_file()]
        raise ModelFileError(
            f"model {name!r} not found in {directory}: missing {missing}. "
            "Train one with `drivebench train ... --out DIR` and pass that DIR"
        )
    raw_meta = meta_path.read_bytes()
    _refuse_pickle_meta(raw_meta, meta_path)
    try:
        meta = json.loads(raw_meta.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ModelFileError(f"{meta_path} is not valid JSON metadata ({exc}); the file is corrupt or foreign") from exc
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        got = meta.get("format") if isinstance(meta, dict) else type(meta).__name__
        raise ModelFileError(f"{meta_path} has format {got!r}; expected {FORMAT!r} (a drivebench model file)")
    version = meta.get("format_version")
    if version not in READABLE_VERSIONS:
        raise ModelFileError(
            f"{meta_path} has format_version {version!r}; this drivebench reads versions "
            f"{list(READABLE_VERSIONS)}. Re-train or convert the model"
        )
    if version >= 2 and meta.get("meta_sha256") != meta_checksum(meta):
        raise ModelFileError(
            f"{meta_path} does not match its own checksum (meta_sha256): the metadata was edited "
            "or is corrupt. A model's config must be the one it was saved with; re-save it with "
            "benchmarks.learners.modelio.save_model"
        )
    if kind is not None and meta.get("kind") != kind:
        raise ModelFileError(f"{meta_path} holds a {meta.get('kind')!r} model; expected a {kind!r} model")
    weights_path = weights_file(directory, name, meta)
    blob = weights_path.read_bytes()
    _sniff(blob, weights_path)
    if hashlib.sha256(blob).hexdigest() != meta.get("sha256"):
        raise ModelFileError(
            f"{weights_path} does not match the checksum in {meta_path.name}: the file is corrupt or was modified"
        )
    try:
        tensors = load(blob)
    except (SafetensorError, ValueError, RuntimeError) as exc:
        raise ModelFileError(f"{weights_path} could not be parsed as safetensors: {exc}") from exc
    tensors = dict(tensors)
    aliases = meta.get("aliases", {})
    if not isinstance(aliases, dict) or any(v not in tensors for v in aliases.values()):
        raise ModelFileError(f"{meta_path}: 'aliases' must map tensor names to stored tensors")
    for alias, stored in aliases.items():
        tensors[alias] = tensors[stored]
    config = meta.get("config", {})
    if not isinstance(config, dict):
        raise ModelFileError(f"{meta_path}: 'config' must be a JSON object, got {type(config).__name__}")
    return LoadedModel(tensors=tensors, kind=str(meta["kind"]), config=config, meta=meta)


def meta_state_shapes(factory: Callable[[], torch.nn.Module]) -> dict[str, tuple[int, ...]]:
    """Parameter and buffer shapes of the module ``factory()`` builds, without allocating it.

    The module is built on torch's ``meta`` device (shapes, no storage), so a config
    asking for a 200,000 x 200,000 layer costs nothing here.
    """
    with torch.device("meta"):
        module = factory()
    return {k: tuple(v.shape) for k, v in module.state_dict().items()}


def check_state_shapes(
    expected: Mapping[str, Sequence[int]],
    tensors: Mapping[str, torch.Tensor],
    *,
    source: str,
    may_be_missing: Callable[[str], bool] | None = None,
) -> None:
    """Refuse stored ``tensors`` that do not fit the network the config describes.

    Args:
        expected: name -> shape, of the network the config rebuilds (:func:`meta_state_shapes`).
        tensors: the stored tensors, by the same names.
        source: the file named in the error.
        may_be_missing: names the file may leave out (e.g. critics of an inference-only copy).

    Raises:
        ModelFileError: a stored tensor is unexpected or has another shape, or a needed
            one is missing; the message lists the first few of each.
    """
    missing = [k for k in expected if k not in tensors and not (may_be_missing and may_be_missing(k))]
    unexpected = [k for k in tensors if k not in expected]
    wrong = [
        f"{k}: config {list(expected[k])} vs stored {list(tensors[k].shape)}"
        for k in expected
        if k in tensors and tuple(tensors[k].shape) != tuple(expected[k])
    ]
    if missing or unexpected or wrong:
        parts = [
            f"{label} {items[:4]}{' ...' if len(items) > 4 else ''}"
            for label, items in (("shape mismatches", wrong), ("missing", missing), ("unexpected", unexpected))
            if items
        ]
        raise ModelFileError(
            f"{source} does not match the network its config describes ({'; '.join(parts)}). "
            "The config or the weights were edited, or belong to different models; use the "
            "files exactly as they were saved"
        )


def upgrade(directory: str | Path, name: str) -> Path:
    """Rewrite a version 1 model's metadata as version 2 (adds ``meta_sha256``), tensors untouched.

    The weights are verified against the stored ``sha256`` first. A weights file written
    before its header's metadata was canonical (:func:`_canonical_header`) is rewritten
    with the canonical header (same tensors, same length), so equal networks become equal
    files that a models directory can store once; ``sha256`` follows.

    Raises:
        ModelFileError: the model does not load (see :func:`load_model`).
    """
    loaded = load_model(directory, name)
    meta = dict(loaded.meta)
    weights = weights_file(directory, name, meta)
    blob = weights.read_bytes()
    canonical = _canonical_header(blob)
    if canonical != blob:
        atomic_write_bytes(weights, canonical)
        meta["sha256"] = hashlib.sha256(canonical).hexdigest()
    meta["format_version"] = FORMAT_VERSION
    meta["meta_sha256"] = meta_checksum(meta)
    return atomic_write_json(paths(directory, name)[1], meta)


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m benchmarks.learners.modelio upgrade DIR [DIR ...]``: upgrade every ``*.json`` model in each DIR."""
    args = list(sys.argv[1:] if argv is None else argv)
    if len(args) < 2 or args[0] != "upgrade":
        print("usage: python -m benchmarks.learners.modelio upgrade DIR [DIR ...]", file=sys.stderr)
        return 2
    for directory in args[1:]:
        for meta_path in sorted(Path(directory).glob("*.json")):
            try:
                meta = json.loads(meta_path.read_text())
            except (OSError, json.JSONDecodeError):
                continue
            if isinstance(meta, dict) and meta.get("format") == FORMAT:
                upgrade(directory, meta_path.stem)
                print(f"upgraded {meta_path}")
    return 0


def _refuse_pickle_meta(raw: bytes, path: Path) -> None:
    if raw[:1] == b"\x80" or raw[:4] == b"PK\x03\x04":
        raise ModelFileError(f"{path} is a pickle or zip, not JSON metadata; refusing to load it")


if __name__ == "__main__":
    raise SystemExit(main())
