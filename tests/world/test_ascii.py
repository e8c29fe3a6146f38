"""ASCII maps: the documented character set, start/goal marks, round trips."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given

from qnav.errors import MapFormatError
from qnav.world.ascii import format_ascii, parse_ascii, read_ascii, write_ascii
from qnav.world.grid import Grid

from ..strategies import grids


def test_characters_start_and_goal() -> None:
    grid = parse_ascii("; a comment\n#S.#\n#.@G\n")
    assert grid.free.tolist() == [[False, True, True, False], [False, True, False, True]]
    assert grid.start == (1, 0)
    assert grid.goal == (3, 1)


def test_crlf_and_surrounding_blank_lines() -> None:
    grid = parse_ascii("\r\n\r\n..\r\n.#\r\n\r\n")
    assert grid.free.tolist() == [[True, True], [True, False]]


@pytest.mark.parametrize(
    ("text", "fault"),
    [
        ("", "empty"),
        ("; only a comment\n", "empty"),
        ("..\n...\n", "row 1 has 3 characters"),
        (".x\n", "unknown character 'x' at x=1, y=0"),
        ("SS\n", "more than one 'S'"),
    ],
)
def test_bad_ascii(text: str, fault: str) -> None:
    with pytest.raises(MapFormatError, match=fault):
        parse_ascii(text, "bad.txt")


@given(grids(max_side=30))
def test_ascii_round_trip(grid: Grid) -> None:
    assert np.array_equal(parse_ascii(format_ascii(grid)).free, grid.free)


def test_file_round_trip_keeps_marks(tmp_path: Path) -> None:
    grid = parse_ascii("S..\n.#.\n..G\n", name="m")
    write_ascii(grid, tmp_path / "m.txt")
    again = read_ascii(tmp_path / "m.txt")
    assert (again.start, again.goal) == ((0, 0), (2, 2))
    assert np.array_equal(again.free, grid.free)
