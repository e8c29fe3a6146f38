"""The ``slow`` list of ``tests/conftest.py`` names real tests, and exactly those are marked."""

from __future__ import annotations

import ast

import pytest

from .conftest import SLOW, TESTS, slow_id


@pytest.mark.parametrize("entry", SLOW)
def test_every_slow_entry_names_a_test_that_exists(entry: str) -> None:
    module, _, name = entry.partition("::")
    path = TESTS / module
    assert path.is_file(), f"{entry}: no such test module (moved or renamed? update SLOW)"
    if name:
        tree = ast.parse(path.read_text(encoding="utf-8"))
        functions = {n.name for n in tree.body if isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef)}
        assert name in functions, f"{entry}: no such test function (renamed? update SLOW)"


def test_exactly_the_listed_tests_are_marked_slow(request: pytest.FixtureRequest) -> None:
    items = request.session.items
    assert request.node in items
    for item in items:
        listed = bool(set(SLOW).intersection(slow_id(item)))
        assert (item.get_closest_marker("slow") is not None) == listed, item.nodeid


def test_the_slow_marker_is_registered(pytestconfig: pytest.Config) -> None:
    assert any(line.split(":")[0].strip() == "slow" for line in pytestconfig.getini("markers"))
