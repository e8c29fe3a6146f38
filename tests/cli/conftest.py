"""Fixtures of the command-line tests: run ``qnav`` in-process and check its one-line errors."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

import pytest

from qnav.cli.main import main

from .cli_helpers import Run, check_refusal


@pytest.fixture
def qnav(capsys: pytest.CaptureFixture[str]) -> Callable[..., Run]:
    """``qnav(*argv)`` runs ``main(argv)`` (arguments made ``str``) and captures its output."""

    def run(*argv: object) -> Run:
        capsys.readouterr()
        code = main([os.fspath(a) if isinstance(a, Path) else str(a) for a in argv])
        out, err = capsys.readouterr()
        return Run(code, out, err)

    return run


@pytest.fixture(scope="session")
def table_only_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A model as plain ``qnav train`` writes it: a Q-table of the paper map and no network
    (trained once per run; the tests only read the file)."""
    path = tmp_path_factory.mktemp("table") / "table-only.npz"
    code = main(["train", "--map", "builtin:paper-20x20", "--episodes", "300", "--out", str(path), "--quiet"])
    assert code == 0
    return path


@pytest.fixture
def refused(qnav: Callable[..., Run]) -> Callable[..., str]:
    """``refused([argv...], *words)`` runs qnav and asserts a one-line refusal naming ``words``."""

    def check(argv: list[object], *words: str) -> str:
        return check_refusal(qnav(*argv), *words)

    return check
