"""The docs site builds with --strict, its example agent runs, and every env has a spec page."""

import re
import subprocess
import sys
from pathlib import Path

from benchmarks import envs

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"


def python_blocks(page: Path) -> list[str]:
    return re.findall(r"```python\n(.*?)```", page.read_text(), flags=re.S)


def test_adding_an_agent_example_runs(tmp_path, monkeypatch, capsys):
    blocks = python_blocks(DOCS / "adding-an-agent.md")
    assert len(blocks) >= 2
    monkeypatch.chdir(tmp_path)
    namespace: dict = {"__name__": "docs_example"}
    try:
        for block in blocks:
            exec(compile(block, "adding-an-agent.md", "exec"), namespace)
    finally:
        from benchmarks.agents import _REGISTRY

        _REGISTRY.pop("throttle-search", None)
    printed = capsys.readouterr().out
    assert "throttle-search" in printed and "coast" in printed
    run = tmp_path / "runs" / "my-agent"
    assert (run / "plots" / "nearaccident-Intersection-v0__learning_curves.png").is_file()
    assert (run / "cells" / "nearaccident-Intersection-v0__throttle-search__0" / "model" / "params.json").is_file()


def test_every_registered_env_has_a_generated_spec_page():
    nav = (ROOT / "mkdocs.yml").read_text()
    for env_id in envs.env_ids():
        page = DOCS / "envs" / f"{env_id.replace('/', '-').lower()}.md"
        assert page.is_file(), f"add {page.relative_to(ROOT)} with the line <!-- envspec: {env_id} --> and a nav entry"
        assert f"<!-- envspec: {env_id} -->" in page.read_text()
        assert str(page.relative_to(DOCS)) in nav


def test_env_spec_page_is_the_docstring():
    sys.path.insert(0, str(DOCS / "hooks"))
    try:
        import envspec
    finally:
        sys.path.pop(0)
    text = envspec.env_docstring("nearaccident/Intersection-v0")
    for section in ("## Description", "## Action Space", "## Observation Space", "## Episode End"):
        assert section in text


def test_mkdocs_build_strict(tmp_path):
    mkdocs = str(Path(sys.executable).parent / "mkdocs")
    proc = subprocess.run(
        [mkdocs, "build", "--strict", "--site-dir", str(tmp_path / "site")],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    page = (tmp_path / "site" / "envs" / "nearaccident-intersection-v0" / "index.html").read_text()
    assert "Observation Space" in page and "envspec" not in page


def test_readme_use_it_snippets_run(tmp_path):
    """The front page's examples: the env and race snippet, and the agent added with one register call."""
    text = (ROOT / "README.md").read_text()
    section = text.split("## Use it", 1)[1]
    make_envs, add_agent = python_blocks_in(section.split("\n## ", 1)[0])
    exec(compile(make_envs, "README.md", "exec"), {"__name__": "readme_envs"})
    namespace: dict = {"__name__": "readme_example"}
    from benchmarks.agents import _REGISTRY
    from benchmarks.runner import load_suite, run_sweep

    try:
        exec(compile(add_agent, "README.md", "exec"), namespace)
        cells = load_suite("smoke").cells(agents=["brake"], envs=["nearaccident/HiddenIntent-v0"])
        result = run_sweep(cells, tmp_path, display=False, plots=False)
    finally:
        _REGISTRY.pop("brake", None)
    assert result.exit_code == 0 and result.leaderboard


def test_readme_is_a_front_page():
    lines = (ROOT / "README.md").read_text().splitlines()
    assert len(lines) <= 150 and max(map(len, lines)) <= 200
    assert "make run" in "\n".join(lines) and "make test" in "\n".join(lines)


def python_blocks_in(text: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


PROVENANCE_SECTIONS = [
    "Near-accident report's code",
    "H-ReIL",
    "highway-env",
    "Racing paper and pymunk",
    "Libraries",
    "ML-Agents GAIL and BC",
]


def test_no_page_cites_the_teams_private_notes():
    """A user's clone has no shared/: README and docs cite docs/provenance.md instead."""
    pages = [ROOT / "README.md", *sorted(DOCS.rglob("*.md"))]
    offenders = [
        f"{p.relative_to(ROOT)}:{i}"
        for p in pages
        for i, line in enumerate(p.read_text().split("\n"), 1)
        if re.search(r"\bshared/(notes|seeds)\b", line)
    ]
    assert offenders == [], "cite docs/provenance.md instead of shared/: " + ", ".join(offenders)


def test_provenance_has_its_sections_and_a_nav_entry():
    text = (DOCS / "provenance.md").read_text()
    assert re.findall(r"^## (.+)$", text, flags=re.M) == PROVENANCE_SECTIONS
    assert "provenance.md" in (ROOT / "mkdocs.yml").read_text()


def test_run_artefacts_stay_out_of_the_docs_site():
    """Logs and JSONL of exploratory runs are kept under results-artefacts/, not published as docs."""
    assert not [p for p in DOCS.rglob("*") if p.suffix in (".log", ".jsonl")]


def test_no_issue_numbers_in_the_package_or_the_user_docs():
    """Users have no issues: code, configs, printed labels and user docs never cite one (docs/results/ may).
    Issues of other projects (HighwayEnv #384, ...) are named with their project."""
    import subprocess

    tracked = subprocess.run(
        ["git", "ls-files", "benchmarks", "nearaccident", "racing", "docs", "README.md"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    ours = re.compile(r"\bissues? #?\d+", re.I)
    theirs = re.compile(r"(highwayenv|highway-env|gymnasium|pymunk|carlo)[^.]{0,40}\bissues? #?\d+|#\d+", re.I)
    found = []
    for rel in tracked:
        if rel.startswith("docs/results/") or not rel.endswith((".py", ".md", ".yaml", ".json")):
            continue
        for n, line in enumerate((ROOT / rel).read_text(encoding="utf-8").splitlines(), 1):
            if ours.search(line) and not theirs.search(line):
                found.append(f"{rel}:{n}: {line.strip()[:80]}")
    assert found == [], "\n".join(found)
