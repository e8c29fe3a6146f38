"""Reading the docs' tables and code blocks (plain helpers of the docs tests)."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
README = ROOT / "README.md"
CLI_DOC = ROOT / "docs" / "cli.md"


def section(path: Path, heading: str) -> str:
    """The text under the ``## heading`` of ``path``, up to the next ``## ``."""
    text = path.read_text(encoding="utf-8")
    start = text.index(f"## {heading}\n")
    end = text.find("\n## ", start + 1)
    return text[start : end if end >= 0 else len(text)]


def table_rows(text: str) -> list[list[str]]:
    """The body rows of every Markdown table in ``text``, cells stripped of spaces and backticks."""
    rows = []
    for line in text.splitlines():
        if line.startswith("|") and not re.match(r"^\|[-| :]+\|$", line):
            rows.append([c.strip().strip("`") for c in line.strip().strip("|").split("|")])
    return [r for r in rows if r[0] not in ("key", "table")]


def keys_by_when(path: Path, heading: str) -> dict[str, set[str]]:
    """``{when: keys}`` of a ``| key | when | what |`` table under ``heading``."""
    out: dict[str, set[str]] = {}
    for key, when, *_ in table_rows(section(path, heading)):
        out.setdefault(when, set()).add(key)
    return out


def python_blocks(path: Path) -> list[str]:
    """Every fenced ```python block of ``path``, in order."""
    return re.findall(r"^```python\n(.*?)^```", path.read_text(encoding="utf-8"), re.S | re.M)
