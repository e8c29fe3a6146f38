"""The README's Python example runs as written, in a folder of its own."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from .doc_tables import README, python_blocks


@pytest.mark.slow
def test_the_readme_python_example_runs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    blocks = python_blocks(README)
    assert blocks, "README.md has no ```python block"
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        for block in blocks:
            exec(compile(block, "README.md", "exec"), {"__name__": "readme"})
    finally:
        os.chdir(cwd)
    out = capsys.readouterr().out.splitlines()
    assert out[0].split()[0] == "True"  # global-local reaches the paper map's goal
    assert list(tmp_path.iterdir()) == []  # the example writes no file
