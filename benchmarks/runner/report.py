"""``drivebench report``: every published number in README.md and docs/ is generated.

A Markdown page marks each generated part with a pair of lines::

    <!-- report:NAME -->
    ...text computed by the section NAME...
    <!-- /report:NAME -->

Each ``NAME`` is a section: a function that computes the block's text from committed
outputs only (``docs/results/standard/{leaderboard.csv,runs.csv,manifest.json}``,
``docs/results/perf/*.json``, and the committed racing models' ``timings.json`` and
``training_curve.csv``). Every block states the command that produced its source
data beside the numbers.

- ``drivebench report`` recomputes every block of ``README.md`` and ``docs/**/*.md``
  and rewrites the pages whose blocks changed. Nothing is written unless every block
  of every page could be computed.
- ``drivebench report --check`` writes nothing. It prints ``FILE:LINE: ...`` for every
  block whose text differs from what the committed outputs give, every unknown
  section name and every unclosed or mismatched marker, and exits 1 if there was any.
  ``tests/benchmarks/test_report.py`` runs it on the repository, so a hand edit inside
  a block fails CI.

Where the sections live:

- generic ones, which know no suite, in :mod:`benchmarks.runner.report_sections`:
  ``leaderboard`` (every env of ``leaderboard.csv``) and ``perf:SUITE`` (the table of
  ``docs/results/perf/SUITE.json``; the part after ``:`` is the section's argument);
- each suite's own in the module its ``Suite.report_module`` names (``nearaccident.report``,
  ``racing.report``), imported through the same plug-in that registers its envs and
  agents. The runner names no suite.

A new section is a function decorated with :func:`benchmarks.report.section` in such a module.
"""

from __future__ import annotations

import argparse
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from benchmarks.report import _SECTIONS, ReportError, Section, Sources, section  # noqa: F401  (re-exported)

OPEN = re.compile(r"^<!-- report:(?P<name>[^ ]*) -->$")
CLOSE = re.compile(r"^<!-- /report:(?P<name>[^ ]*) -->$")
ANY_MARKER = re.compile(r"<!--\s*/?\s*report:")


def load_sections() -> dict[str, tuple[Section, bool]]:
    """The generic sections plus those of every registered suite's ``report_module``."""
    import benchmarks.runner.report_sections  # noqa: F401  (registers the generic sections)
    from benchmarks.plugins import suites

    for suite in suites():
        suite.load_report()
    return dict(_SECTIONS)


def compute(registry: Mapping[str, tuple[Section, bool]], name: str, sources: Sources) -> str:
    """The text of block ``name`` (``NAME`` or ``NAME:ARG``)."""
    base, _, arg = name.partition(":")
    fn, takes_argument = registry[base]
    if takes_argument != bool(arg):
        raise ReportError(
            f"section {base!r} "
            + (
                "needs an argument: <!-- report:" + base + ":ARG -->"
                if takes_argument
                else "takes no argument; remove ':" + arg + "'"
            )
        )
    return fn(sources, arg) if takes_argument else fn(sources)


@dataclass(frozen=True)
class Block:
    """One generated block of a page: ``lines[start:end]`` lie between its marker lines."""

    name: str
    open_line: int
    """1-based line number of the opening marker."""
    start: int
    """0-based index of the block's first text line (the line after the opening marker)."""
    end: int
    """0-based index of the closing marker line."""


@dataclass(frozen=True)
class Problem:
    """One thing ``--check`` reports."""

    path: Path
    line: int
    message: str

    def __str__(self) -> str:
        return f"{self.path}:{self.line}: {self.message}"


def parse(
    lines: Sequence[str], path: Path, registry: Mapping[str, object] | None = None
) -> tuple[list[Block], list[Problem]]:
    """The blocks of a page's ``lines``, and the marker problems found (unclosed, mismatched, nested, unknown).

    Markers inside fenced code blocks (between lines starting with three backticks) are
    examples, not blocks, unless a block is open (generated text may contain fences).
    """
    blocks: list[Block] = []
    problems: list[Problem] = []
    current: tuple[str, int] | None = None  # (name, 0-based index of the opening line)
    fenced = False
    for i, line in enumerate(lines):
        text = line.rstrip()
        if current is None and text.lstrip().startswith("```"):
            fenced = not fenced
            continue
        if fenced:
            continue
        opened, closed = OPEN.match(text), CLOSE.match(text)
        if opened is None and closed is None:
            if ANY_MARKER.search(text):
                problems.append(
                    Problem(
                        path,
                        i + 1,
                        f"malformed report marker {text.strip()!r}; a marker is a line of "
                        "its own: '<!-- report:NAME -->' or '<!-- /report:NAME -->'",
                    )
                )
            continue
        if opened is not None:
            if current is not None:
                problems.append(
                    Problem(
                        path,
                        current[1] + 1,
                        f"report block {current[0]!r} is not closed before the "
                        f"next block opens on line {i + 1}; add "
                        f"'<!-- /report:{current[0]} -->'",
                    )
                )
            current = (opened["name"], i)
            continue
        assert closed is not None
        if current is None:
            problems.append(
                Problem(path, i + 1, f"closing marker of report block {closed['name']!r} without an opening marker")
            )
        elif closed["name"] != current[0]:
            problems.append(
                Problem(
                    path,
                    i + 1,
                    f"closing marker names {closed['name']!r} but the open block (line "
                    f"{current[1] + 1}) is {current[0]!r}",
                )
            )
            current = None
        else:
            blocks.append(Block(current[0], current[1] + 1, current[1] + 1, i))
            current = None
    if current is not None:
        problems.append(
            Problem(
                path, current[1] + 1, f"report block {current[0]!r} is not closed; add '<!-- /report:{current[0]} -->'"
            )
        )
    if registry is not None:
        for b in blocks:
            if b.name.partition(":")[0] not in registry:
                problems.append(
                    Problem(
                        path, b.open_line, f"unknown report section {b.name!r}; known: " + ", ".join(sorted(registry))
                    )
                )
    return blocks, problems


def pages(root: Path) -> list[Path]:
    """README.md and every Markdown page under docs/, in a stable order."""
    found = [root / "README.md"] if (root / "README.md").is_file() else []
    return found + sorted((root / "docs").rglob("*.md"))


def run(root: str | Path, check: bool) -> list[Problem]:
    """Recompute every block under ``root``; rewrite the changed pages unless ``check``. Returns the problems."""
    from benchmarks.io import atomic_write_text

    root = Path(root)
    registry = load_sections()
    sources = Sources(root, write=not check)
    computed: dict[str, str | ReportError] = {}
    problems: list[Problem] = []
    rewrites: dict[Path, str] = {}
    for page in pages(root):
        text = page.read_text(encoding="utf-8")
        lines = text.split("\n")
        rel = page.relative_to(root)
        blocks, found = parse(lines, rel, registry)
        problems += found
        out = list(lines)
        for b in reversed(blocks):
            if b.name.partition(":")[0] not in registry:
                continue
            if b.name not in computed:
                try:
                    computed[b.name] = compute(registry, b.name, sources).strip("\n")
                except ReportError as exc:
                    computed[b.name] = exc
            new = computed[b.name]
            if isinstance(new, ReportError):
                problems.append(Problem(rel, b.open_line, f"report block {b.name!r} cannot be computed: {new}"))
                continue
            new_lines = new.split("\n")
            old_lines = lines[b.start : b.end]
            if old_lines != new_lines:
                first = next(
                    (k for k, (o, n) in enumerate(zip(old_lines, new_lines, strict=False)) if o != n),
                    min(len(old_lines), len(new_lines)),
                )
                problems.append(
                    Problem(
                        rel,
                        b.start + first + 1,
                        f"report block {b.name!r} differs from what the committed outputs give "
                        "(run `drivebench report` to regenerate it; edit the section, not the block)",
                    )
                )
                out[b.start : b.end] = new_lines
        new_text = "\n".join(out)
        if new_text != text:
            rewrites[page] = new_text
    problems.sort(key=lambda p: (str(p.path), p.line))
    if not check:
        fatal = [p for p in problems if "differs from" not in p.message]
        if not fatal:
            for page, new_text in rewrites.items():
                atomic_write_text(page, new_text)
    return problems


def main(argv: Sequence[str] | None = None) -> int:
    """``drivebench report [--check] [--root DIR]``; returns the exit code."""
    p = argparse.ArgumentParser(prog="drivebench report", description=__doc__.splitlines()[0])
    p.add_argument(
        "--check",
        action="store_true",
        help="rewrite nothing; exit 1 naming FILE:LINE of every block that differs from the committed outputs",
    )
    p.add_argument("--root", type=Path, default=Path.cwd(), help="the repository root (default: the current directory)")
    args = p.parse_args(list(argv) if argv is not None else None)
    problems = run(args.root, check=args.check)
    for problem in problems:
        print(problem)
    if args.check:
        if problems:
            print(f"drivebench report --check: {len(problems)} problem(s); run `drivebench report` to regenerate")
            return 1
        print("drivebench report --check: every generated block matches the committed outputs")
        return 0
    fatal = [p for p in problems if "differs from" not in p.message]
    if fatal:
        print(f"drivebench report: nothing written; fix the {len(fatal)} problem(s) above")
        return 1
    changed = len(problems)
    print(
        f"drivebench report: {changed} block(s) regenerated"
        if changed
        else "drivebench report: every block was up to date"
    )
    return 0
