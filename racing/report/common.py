"""What the racing report sections share: where the committed outputs are, and their provenance lines."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from benchmarks.report import ReportError, Sources, by_agent, runs

OVAL = "racing/Oval-v0"
RACING_MODELS = "docs/results/racing/models"
GENERAL_MODELS = "docs/results/racing/models-general"
PROTOCOL = "docs/results/racing/protocol"
"""The racing protocol suite's outputs (``drivebench run --suite racing/suites/protocol.yaml``)."""
MODELS_README = f"{RACING_MODELS}/README.md"
"""Which command trained which published racing model (their provenance, written once)."""
SCRIPTED = ("heuristic", "random")


def protocol_runs(src: Sources, env: str | None = None) -> list[dict[str, str]]:
    """The successful run rows of the protocol suite's outputs (of ``env``, if given), in file order."""
    rows = [r for r in src.csv(f"{PROTOCOL}/runs.csv") if r["status"] == "ok" and env in (None, r["env"])]
    if not rows:
        raise ReportError(f"{PROTOCOL}/runs.csv has no successful run{f' of {env}' if env else ''}")
    return rows


def protocol_episodes(src: Sources) -> list[dict[str, str]]:
    """Every episode row of the protocol suite's outputs."""
    return src.csv(f"{PROTOCOL}/episodes.csv")


def protocol_source(src: Sources, files: str) -> str:
    """The provenance line of a block read from :data:`PROTOCOL`: the invocations that wrote it."""
    manifest = src.json(f"{PROTOCOL}/manifest.json")
    invocations = manifest.get("invocations") if isinstance(manifest, Mapping) else None
    if not invocations:
        raise ReportError(f"{PROTOCOL}/manifest.json has no invocations; it is written by `drivebench run`")
    done = {  # one entry per distinct command (a rerun of the same command resumes it), the last date and commit
        " ".join(i["command"]): f"({str(i.get('end') or i.get('start') or '')[:10]}, commit "
        f"`{str((i.get('git') or {}).get('commit', ''))[:7]}`)"
        for i in invocations
    }
    by = "; ".join(f"`{command}` {when}" for command, when in done.items())
    return f"Source: {files}, written by {by} (every invocation is in `{PROTOCOL}/manifest.json`)."


def racing_seeds(src: Sources, agent: str) -> list[int]:
    """The training seeds of ``agent``'s standard-run oval rows."""
    return [int(r["seed"]) for r in by_agent(runs(src, OVAL), agent)]


def learned(src: Sources) -> list[str]:
    """The learned agents of the standard run's oval rows (the scripted references have no model)."""
    return [a for a in dict.fromkeys(r["agent"] for r in runs(src, OVAL)) if a not in SCRIPTED]


def timings(src: Sources, agent: str, seeds: Sequence[int], base: str = RACING_MODELS) -> list[dict]:
    """Each seed's ``timings.json`` of a published model."""
    out = []
    for s in seeds:
        doc = src.json(f"{base}/{agent}_s{s}/timings.json")
        if not isinstance(doc, dict):
            raise ReportError(f"{base}/{agent}_s{s}/timings.json is not a JSON object")
        out.append(doc)
    return out


def models_source(src: Sources, files: str) -> str:
    """The source line of a block read from the published models' own files."""
    src.path(MODELS_README)
    return f"Source: `{RACING_MODELS}/*/{files}`, written by the training runs `{MODELS_README}` names."
