"""A content-addressed cache of training artefacts that several learned agents share.

The ``coil-*``, ``bc``, ``hrl`` and ``hrl-1`` recipes of one seed collect the same
expert data, and ``coil-*``, ``hrl`` and ``hrl-1`` train the same CoIL net on it
(:mod:`nearaccident.training`). Each artefact is built once and kept under a key:

- the key is the sha256 of a canonical JSON document naming everything the artefact
  depends on: its kind, the env ID and full scenario config, the seed, the stage's
  config (``DataConfig``, ``CoILConfig``, number of branches), the key of its input, the
  sha256 of the source files that compute it, and the versions of the libraries whose
  arithmetic it goes through. Change any of them and the key changes;
- an entry is a directory ``ROOT/<kind>/<key>/`` holding the artefact's files, the key
  document (``key.json``) and a ``done`` marker written last;
- it is built in a temporary sibling directory and renamed into place, so a build
  killed halfway leaves nothing that looks finished (resuming rebuilds it);
- builders of the same key take an exclusive ``fcntl`` lock first, so when two
  processes race for an entry, one builds it and the other waits and reads it. Where
  ``fcntl`` does not exist, both build and the first rename wins (the artefacts are
  deterministic, so either copy is the same).

``ROOT`` is, in order: the ``cache_dir`` a trainer is given, the environment variable
``DRIVEBENCH_CACHE_DIR`` (``off`` disables the cache), or ``$XDG_CACHE_HOME/drivebench``
(``~/.cache/drivebench``). Deleting it is always safe.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
import uuid
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from benchmarks.errors import ConfigError

ENV_VAR = "DRIVEBENCH_CACHE_DIR"
DISABLED = "off"
DONE = "done"
KEY_FILE = "key.json"
FORMAT_VERSION = 1


def default_root() -> Path | None:
    """The cache root when a trainer is given none (see the module docstring); ``None``: disabled."""
    value = os.environ.get(ENV_VAR)
    if value is not None:
        if value.strip().lower() == DISABLED:
            return None
        if not value.strip():
            raise ConfigError(
                f"{ENV_VAR} is set but empty; set it to a directory, or to {DISABLED!r} to disable the cache"
            )
        return Path(value).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "drivebench"


def source_digest(*modules: Any) -> dict[str, str]:
    """``{module name: sha256 of its source file}`` of the modules an artefact's code lives in."""
    out = {}
    for module in modules:
        path = Path(module.__file__)
        out[module.__name__] = hashlib.sha256(path.read_bytes()).hexdigest()
    return out


def library_versions(*names: str) -> dict[str, str]:
    """Installed versions of the distributions ``names`` (``"absent"`` if not installed)."""
    from importlib import metadata

    out = {}
    for name in names:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "absent"
    return out


def key_of(document: Mapping[str, Any]) -> str:
    """sha256 of ``document`` as canonical JSON (sorted keys, no spaces)."""
    text = json.dumps(document, sort_keys=True, separators=(",", ":"), default=plain)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def plain(value: Any) -> Any:
    """``value`` as plain JSON data: dicts (string keys), lists, strings, numbers, booleans, ``None``.

    Tuples and sets become lists, paths strings and numpy scalars Python numbers.

    Raises:
        TypeError: anything else (cache key documents and metadata hold plain data only).
    """
    if isinstance(value, Mapping):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple | set | frozenset):
        return [plain(v) for v in value]
    if isinstance(value, Path):
        return str(value)
    if value is None or isinstance(value, str | int | float | bool):
        return value
    if hasattr(value, "item") and type(value).__module__ == "numpy" and getattr(value, "ndim", None) == 0:
        return value.item()
    raise TypeError(f"cache key documents hold plain data only; got {type(value).__name__}: {value!r}")


def code_closure(*names: str) -> list[Any]:
    """The modules ``names`` and every ``nearaccident`` module they import at module level, transitively.

    What a cache key hashes as the code that computes an artefact (:func:`source_digest`):
    the modules that simulate a scenario and label its data, not the whole package.
    Imports inside functions are not followed (they are rendering, tools or lazy
    dispatch, not the simulation).
    """
    import ast
    import importlib

    seen: dict[str, Any] = {}
    todo = list(names)
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        module = importlib.import_module(name)
        seen[name] = module
        tree = ast.parse(Path(module.__file__).read_text(encoding="utf-8"))
        for node in tree.body:
            if isinstance(node, ast.Import):
                todo += [a.name for a in node.names if a.name.split(".")[0] == "nearaccident"]
            elif (
                isinstance(node, ast.ImportFrom)
                and node.level == 0
                and (node.module or "").split(".")[0] == "nearaccident"
            ):
                subs = [f"{node.module}.{a.name}" for a in node.names if _is_module(f"{node.module}.{a.name}")]
                todo += subs or [node.module]
    return [seen[n] for n in sorted(seen)]


def _is_module(name: str) -> bool:
    import importlib.util

    try:
        return importlib.util.find_spec(name) is not None
    except ModuleNotFoundError:
        return False


@dataclass(frozen=True)
class Entry:
    """A cache entry: where its files are and whether this call built it.

    Attributes:
        path: the entry directory (read its files; never write into it).
        key: the entry's key.
        built: ``True`` if this call built it, ``False`` if it was already there.
    """

    path: Path
    key: str
    built: bool


class ArtefactCache:
    """Build-once storage of artefacts under ``root`` (see the module docstring).

    Args:
        root: the cache directory; created on first use.
    """

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)

    def entry(self, kind: str, document: Mapping[str, Any], build: Callable[[Path], None]) -> Entry:
        """The entry of ``document``, built with ``build(directory)`` if it is not there yet.

        Args:
            kind: the artefact kind, a directory name (``"expert_data"``, ``"coil"``).
            document: everything the artefact depends on (plain JSON data).
            build: writes the artefact's files into the directory it is given.

        Returns:
            The finished entry.
        """
        full = {"format_version": FORMAT_VERSION, "kind": kind, **document}
        key = key_of(full)
        final = self.root / kind / key
        if (final / DONE).is_file():
            return Entry(final, key, False)
        final.parent.mkdir(parents=True, exist_ok=True)
        with _exclusive(final.parent / f"{key}.lock"):
            if (final / DONE).is_file():  # built by the process we waited for
                return Entry(final, key, False)
            tmp = final.parent / f".{key}.{uuid.uuid4().hex[:8]}.tmp"
            tmp.mkdir()
            try:
                build(tmp)
                (tmp / KEY_FILE).write_text(json.dumps(full, indent=1, sort_keys=True, default=plain) + "\n")
                (tmp / DONE).write_text("ok\n")
                if final.exists():  # an unfinished entry left by a build that died before its marker
                    shutil.rmtree(final)
                try:
                    os.rename(tmp, final)
                except OSError:
                    if not (final / DONE).is_file():
                        raise
                    # Another process (without fcntl) renamed its copy first: keep the first.
                    shutil.rmtree(tmp, ignore_errors=True)
                    return Entry(final, key, False)
            except BaseException:
                shutil.rmtree(tmp, ignore_errors=True)
                raise
        return Entry(final, key, True)


@contextlib.contextmanager
def _exclusive(path: Path) -> Iterator[None]:
    """An exclusive lock on ``path`` for the block (a no-op where ``fcntl`` does not exist)."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not on Linux/macOS
        yield
        return
    with open(path, "a") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def resolve(cache_dir: str | Path | None | bool) -> ArtefactCache | None:
    """The cache a trainer uses: ``cache_dir`` if given, ``False`` for none, else :func:`default_root`."""
    if cache_dir is False:
        return None
    if cache_dir is None or cache_dir is True:
        root = default_root()
        return ArtefactCache(root) if root is not None else None
    return ArtefactCache(cache_dir)
