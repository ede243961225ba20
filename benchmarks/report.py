"""What every ``drivebench report`` section uses: the section registry, the committed sources, the helpers.

A section is a function that computes one generated block of a page from committed
runner outputs only, decorated with :func:`section`. The runner's generic sections
(:mod:`benchmarks.runner.report_sections`) and each suite's (the module a suite names as
``Suite.report_module``) register here; ``drivebench report``
(:mod:`benchmarks.runner.report`) places their text between a page's markers. Every
block ends with :func:`source_line`, naming the outputs and the command behind them.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path

from benchmarks.errors import DrivebenchError
from benchmarks.stats import t_interval


class ReportError(DrivebenchError, ValueError):
    """A page's report markers are malformed, or a section cannot be computed from the committed outputs."""


Section = Callable[..., str]
"""``fn(sources) -> str``, or ``fn(sources, argument) -> str`` for a section registered with ``argument=True``."""

_SECTIONS: dict[str, tuple[Section, bool]] = {}


def section(name: str, *, argument: bool = False) -> Callable[[Section], Section]:
    """Register the decorated function as the section ``name``.

    Args:
        name: the ``NAME`` of ``<!-- report:NAME -->``.
        argument: the marker carries an argument, ``<!-- report:NAME:ARG -->``, passed to
            the function as its second parameter.
    """

    def register(fn: Section) -> Section:
        if name in _SECTIONS and _SECTIONS[name][0].__qualname__ != fn.__qualname__:
            raise ReportError(
                f"report section {name!r} is defined twice ({_SECTIONS[name][0].__module__} and "
                f"{fn.__module__}); rename one"
            )
        _SECTIONS[name] = (fn, argument)
        return fn

    return register


class Sources:
    """The committed outputs sections read, relative to the repository root ``root``; each file is read once."""

    def __init__(self, root: str | Path, write: bool = False) -> None:
        self.root = Path(root)
        self.write = write
        self._cache: dict[str, object] = {}

    def figure(self, relative: str, data: object, draw: Callable[[str], bytes]) -> str:
        """A generated figure at ``relative``: ``draw(description)`` gives its PNG, whose text chunk holds ``data``.

        ``drivebench report`` redraws it when its data changed; ``--check`` compares the data the
        committed PNG carries with what the outputs give now (never pixels), and names a stale one.
        Returns ``relative``.
        """
        import json

        from benchmarks.io import atomic_write_bytes

        description = json.dumps(data, sort_keys=True, allow_nan=True)
        path = self.root / relative
        current = None
        if path.is_file():
            from PIL import Image

            with Image.open(path) as image:
                current = image.text.get("Description") if hasattr(image, "text") else None
        if current == description:
            return relative
        if not self.write:
            raise ReportError(
                f"{relative} is {'missing' if current is None else 'stale'}: the committed outputs give other data; "
                "run `drivebench report` to redraw it"
            )
        atomic_write_bytes(path, draw(description))
        return relative

    def path(self, relative: str) -> Path:
        """``root / relative``; a missing file is a :class:`ReportError` naming it."""
        p = self.root / relative
        if not p.exists():
            raise ReportError(
                f"{relative} does not exist under {self.root}: the block needs it (commit the output, "
                "or remove the block)"
            )
        return p

    def csv(self, relative: str) -> list[dict[str, str]]:
        """Rows of a committed CSV file, as strings."""
        from benchmarks.io import read_csv

        key = f"csv:{relative}"
        if key not in self._cache:
            self._cache[key] = read_csv(self.path(relative))
        return self._cache[key]  # type: ignore[return-value]

    def json(self, relative: str) -> object:
        """A committed JSON file."""
        import json

        key = f"json:{relative}"
        if key not in self._cache:
            self._cache[key] = json.loads(self.path(relative).read_text(encoding="utf-8"))
        return self._cache[key]


# --- reading the committed outputs ------------------------------------------------------------

STANDARD = "docs/results/standard"


# --- reading the committed outputs ------------------------------------------------------------


def number(value: str | float | None) -> float:
    """A CSV cell as a float; empty and non-numeric cells are NaN."""
    if value is None or value == "":
        return math.nan
    try:
        return float(value)
    except ValueError:
        return math.nan


def runs(src: Sources, env: str) -> list[dict[str, str]]:
    """The successful run rows of ``env`` in ``runs.csv``, in file order."""
    rows = [r for r in src.csv(f"{STANDARD}/runs.csv") if r["env"] == env and r["status"] == "ok"]
    if not rows:
        raise ReportError(f"{STANDARD}/runs.csv has no successful run of {env}")
    return rows


def agents_of(rows: Iterable[Mapping[str, str]]) -> list[str]:
    """Agent names in first-seen order."""
    return list(dict.fromkeys(r["agent"] for r in rows))


def by_agent(rows: Sequence[Mapping[str, str]], agent: str) -> list[Mapping[str, str]]:
    """``agent``'s rows sorted by seed."""
    found = sorted((r for r in rows if r["agent"] == agent), key=lambda r: int(r["seed"]))
    if not found:
        raise ReportError(f"{STANDARD}/runs.csv has no run of agent {agent!r}; known: {', '.join(agents_of(rows))}")
    return found


def column(rows: Sequence[Mapping[str, str]], name: str) -> list[float]:
    """Column ``name`` of ``rows`` as floats."""
    return [number(r.get(name)) for r in rows]


def command_line(src: Sources) -> str:
    """The invocation that wrote the standard outputs (the last in manifest.json), with its date and commit."""
    manifest = src.json(f"{STANDARD}/manifest.json")
    invocations = manifest.get("invocations") if isinstance(manifest, dict) else None
    if not invocations:
        raise ReportError(f"{STANDARD}/manifest.json has no invocations; it is written by `drivebench run`")
    merges = manifest.get("merges") or []
    if merges:  # assembled by drivebench merge: name the merge, the sweeps are in the manifest
        m = merges[-1]  # its command names the sources, earliest first
        return (
            f"`{' '.join(m['command'])}` ({str(m.get('at', ''))[:10]}, commit "
            f"`{str((m.get('git') or {}).get('commit', ''))[:7]}`: later sources' rows replacing earlier ones; "
            f"the {len(invocations)} `drivebench run` invocations behind them are in `{STANDARD}/manifest.json`)"
        )
    last = invocations[-1]
    command = " ".join(last["command"])
    date = str(last.get("end") or last.get("start") or "")[:10]
    commit = str((last.get("git") or {}).get("commit", ""))[:7]
    earlier = len(invocations) - 1
    more = f"; {earlier} earlier invocation(s) into the same directory" if earlier else ""
    return f"`{command}` ({date}, commit `{commit}`{more}; all in `{STANDARD}/manifest.json`)"


def source_line(src: Sources, files: str) -> str:
    """The provenance line every standard-run block ends with."""
    return f"Source: {files}, written by {command_line(src)}."


def leaderboard_rows(src: Sources) -> list[dict[str, str]]:
    """Rows of the committed ``leaderboard.csv``."""
    return src.csv(f"{STANDARD}/leaderboard.csv")


def iqm(src: Sources, env: str, agent: str, metric: str) -> float:
    """The leaderboard value (IQM over runs) of one (env, agent, metric)."""
    for r in leaderboard_rows(src):
        if (r["env"], r["agent"], r["metric"]) == (env, agent, metric):
            return number(r["value"])
    raise ReportError(f"{STANDARD}/leaderboard.csv has no row ({env}, {agent}, {metric})")


# --- formatting -----------------------------------------------------------------------------------


def pct(value: float, digits: int = 1) -> str:
    """A rate as a percentage, ``n/a`` for NaN."""
    return "n/a" if math.isnan(value) else f"{100 * value:.{digits}f} %"


def pm(values: Sequence[float], digits: int = 2, scale: float = 1.0) -> str:
    """``mean ± t half-width`` over the finite ``values``; one value alone has no ±, none is ``n/a``."""
    mean, half = t_interval([v * scale for v in values])
    if math.isnan(mean):
        return "n/a"
    return f"{mean:.{digits}f}" if math.isnan(half) else f"{mean:.{digits}f} ± {half:.{digits}f}"


def mean(values: Sequence[float]) -> float:
    """Mean of the finite values (NaN if none)."""
    return t_interval(values)[0]


def per_seed(values: Sequence[float], fmt: str = "{:.3f}") -> str:
    """Per-seed values joined with `` / ``."""
    return " / ".join("n/a" if math.isnan(v) else fmt.format(v) for v in values)


def table(header: Sequence[str], rows: Iterable[Sequence[str]]) -> list[str]:
    """A Markdown table."""
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(row) + " |" for row in rows]
    return out
