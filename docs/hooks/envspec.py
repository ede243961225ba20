"""mkdocs hook: generated parts of pages.

- ``<!-- envspec: ENV_ID -->`` becomes that env's docstring, so the env pages are
  generated from the docstrings (Gymnasium style: the docstring is the spec) and can
  never drift from the code.
- ``<!-- include: PATH -->`` becomes the text of ``docs/PATH`` (e.g. a committed
  ``leaderboard.md``), so results pages always show the committed files.
"""

from __future__ import annotations

import importlib
import inspect
import re
from pathlib import Path
from typing import Any

MARKER = re.compile(r"<!--\s*envspec:\s*(\S+)\s*-->")
INCLUDE = re.compile(r"<!--\s*include:\s*(\S+)\s*-->")
DOCS = Path(__file__).resolve().parents[1]


def env_docstring(env_id: str) -> str:
    """The docstring of the class registered for ``env_id``, as Markdown."""
    import gymnasium as gym

    from benchmarks import envs

    envs.ensure_registered(env_id)
    entry_point = gym.spec(env_id).entry_point
    if not isinstance(entry_point, str):
        cls = entry_point
    else:
        module, name = entry_point.split(":")
        cls = getattr(importlib.import_module(module), name)
    doc = inspect.getdoc(cls) or ""
    doc = re.sub(r":(?:class|func|meth|mod|attr):`~?([^`]+)`", r"``\1``", doc)
    doc = re.sub(r"^(Examples?):\n", r"\1:\n\n", doc, flags=re.M)
    return doc


def on_page_markdown(markdown: str, **kwargs: Any) -> str:
    """Expand every envspec and include marker of a page."""
    markdown = INCLUDE.sub(lambda m: (DOCS / m.group(1)).read_text(encoding="utf-8").replace("### ", "## "), markdown)
    return MARKER.sub(lambda m: env_docstring(m.group(1)), markdown)
