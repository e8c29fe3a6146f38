"""Plain helpers of the command-line tests (the fixtures using them are in ``conftest.py``)."""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path

from qnav.world.builtin import data_path

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@dataclass
class Run:
    """What one ``qnav`` run returned and printed."""

    code: int
    out: str
    err: str


def check_refusal(run: Run, *words: str) -> str:
    """Assert ``run`` is a refusal: exit 2, exactly one non-empty stderr line holding every one of
    ``words`` (case-insensitive), nothing on stdout and no traceback. Returns the line."""
    assert "Traceback" not in run.err, run.err
    assert run.code == 2, (run.code, run.err)
    lines = run.err.splitlines()
    assert len(lines) == 1, run.err
    line = lines[0]
    assert line.strip(), run.err
    for word in words:
        assert word.lower() in line.lower(), f"{word!r} not in {line!r}"
    assert run.out == "", run.out
    return line


def write(folder: Path, name: str, content: str | bytes) -> Path:
    """Write ``content`` (text as UTF-8, line endings untouched) to ``folder/name``."""
    path = folder / name
    path.write_bytes(content.encode("utf-8") if isinstance(content, str) else content)
    return path


def copy_data(relative: str, folder: Path, name: str | None = None) -> Path:
    """Copy the shipped data file ``relative`` (under ``qnav/world/data``) into ``folder``."""
    target = folder / (name or Path(relative).name)
    shutil.copyfile(data_path(relative), target)
    return target
