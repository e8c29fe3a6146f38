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


@pytest.fixture
def refused(qnav: Callable[..., Run]) -> Callable[..., str]:
    """``refused([argv...], *words)`` runs qnav and asserts a one-line refusal naming ``words``."""

    def check(argv: list[object], *words: str) -> str:
        return check_refusal(qnav(*argv), *words)

    return check
