"""A suite regime's training preset: the paper suite trains the paper's way; a bad name is refused."""

from __future__ import annotations

import pytest

from qnav.bench.suite.schema import load_suite, parse_suite
from qnav.errors import ArgumentError

SUITE = """
name = "t"
seeds = [0]
planners = ["astar"]
[[regimes]]
name = "r"
{line}
[[maps]]
map = "builtin:corridor"
"""


def test_the_paper_suite_uses_the_paper_preset():
    (regime,) = load_suite("paper").regimes
    assert regime.preset == "paper"
    assert all(r.preset is None for r in load_suite("smoke").regimes)


def test_a_preset_by_name_and_an_unknown_one():
    assert parse_suite(SUITE.format(line='preset = "paper"')).regimes[0].preset == "paper"
    assert parse_suite(SUITE.format(line="")).regimes[0].preset is None
    with pytest.raises(ArgumentError, match="unknown preset 'fast'"):
        parse_suite(SUITE.format(line='preset = "fast"'))
