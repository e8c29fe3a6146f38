"""MovingAI .map and .scen: parsing, terrain options, writing, round trips."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given

from qnav.errors import MapFormatError, QnavError, ScenarioError
from qnav.world.builtin import data_path
from qnav.world.grid import Grid
from qnav.world.movingai import (
    check_scen_fits,
    format_map,
    format_scen,
    parse_map,
    parse_scen,
    read_map,
    read_scen,
    write_map,
)

from ..strategies import grids

ARENA = data_path("movingai/arena.map")


def test_arena_loads_with_its_trees_blocked() -> None:
    grid = read_map(ARENA)
    assert grid.shape == (49, 49)
    assert grid.name == "arena"
    # arena.map has 2054 '.' and 347 'T' cells.
    assert grid.free_count == 2054
    assert not grid.is_free((0, 0))


def test_every_terrain_character() -> None:
    text = "type octile\nheight 1\nwidth 7\nmap\n.G@OTSW\n"
    assert parse_map(text).free.tolist() == [[True, True, False, False, False, True, False]]
    strict = parse_map(text, swamp_free=False, water_free=True)
    assert strict.free.tolist() == [[True, True, False, False, False, False, True]]


@pytest.mark.parametrize("ending", ["\n", "\r\n"])
@pytest.mark.parametrize("final_newline", [True, False])
def test_line_endings_and_missing_final_newline(ending: str, final_newline: bool) -> None:
    lines = ["type octile", "height 2", "width 3", "map", ".@.", "..."]
    text = ending.join(lines) + (ending if final_newline else "")
    grid = parse_map(text)
    assert grid.free.tolist() == [[True, False, True], [True, True, True]]


def test_header_keys_in_any_order() -> None:
    grid = parse_map("height 1\ntype octile\nwidth 2\nmap\n.@\n")
    assert grid.shape == (1, 2)


def test_write_refuses_to_overwrite(tmp_path: Path) -> None:
    grid = Grid(np.array([[True, False]]), name="t")
    target = tmp_path / "t.map"
    write_map(grid, target)
    before = target.read_bytes()
    with pytest.raises(QnavError, match="exists"):
        write_map(Grid(np.array([[False, False]])), target)
    assert target.read_bytes() == before
    write_map(Grid(np.array([[False, False]])), target, force=True)
    assert read_map(target).free.tolist() == [[False, False]]


@given(grids(max_side=40))
def test_map_round_trip(grid: Grid) -> None:
    again = parse_map(format_map(grid))
    assert np.array_equal(again.free, grid.free)
    assert format_map(again) == format_map(grid)


def test_real_map_round_trips_byte_for_byte_when_it_uses_only_dot_and_at(tmp_path: Path) -> None:
    source = data_path("movingai/maze-32-32-2.map")
    grid = read_map(source)
    out = write_map(grid, tmp_path / "copy.map")
    assert out.read_text().split() == source.read_text().split()


def test_scen_known_values() -> None:
    lines = read_scen(data_path("movingai/random-32-32-10-random-1.scen"))
    assert len(lines) == 461
    assert [round(s.optimal_length, 8) for s in lines[:3]] == [13.65685425, 30.89949493, 22.65685425]
    room = read_scen(data_path("movingai/room-32-32-4-even-10.scen"))[0]
    assert (room.start, room.goal) == ((22, 3), (2, 2))
    assert room.optimal_length == pytest.approx(27.48528137, abs=1e-8)


def test_scen_map_name_with_folder_matches_on_base_name() -> None:
    first = read_scen(data_path("movingai/arena.map.scen"))[0]
    assert first.map_name == "maps/dao/arena.map"
    assert first.map_basename == "arena.map"
    assert first.decimals == 0 and first.optimal_length == 1.0


def test_scen_tolerance_follows_printed_decimals() -> None:
    five = parse_scen("version 1\n0\tm.map\t4\t4\t0\t0\t1\t1\t1.41421\n")[0]
    eight = parse_scen("version 1.0\n0\tm.map\t4\t4\t0\t0\t1\t1\t1.41421356\n")[0]
    assert five.tolerance > 5e-6 > eight.tolerance
    assert abs(2**0.5 - five.optimal_length) <= five.tolerance
    assert abs(2**0.5 - eight.optimal_length) <= eight.tolerance


def test_scen_round_trip() -> None:
    lines = read_scen(data_path("movingai/empty-16-16-even-10.scen"))
    again = parse_scen(format_scen(lines))
    assert [(s.start, s.goal, s.bucket) for s in again] == [(s.start, s.goal, s.bucket) for s in lines]
    assert all(abs(a.optimal_length - b.optimal_length) < 1e-8 for a, b in zip(again, lines, strict=True))


def test_scen_that_does_not_fit_its_map() -> None:
    grid = read_map(ARENA)
    wrong_size = parse_scen("version 1\n0\tarena.map\t50\t49\t1\t11\t1\t12\t1\n")
    with pytest.raises(ScenarioError, match="50x49 disagrees"):
        check_scen_fits(wrong_size, grid, "x.scen")
    blocked = parse_scen("version 1\n0\tarena.map\t49\t49\t0\t0\t1\t12\t1\n")
    with pytest.raises(ScenarioError, match=r"start \(0, 0\) is blocked"):
        check_scen_fits(blocked, grid, "x.scen")


@pytest.mark.parametrize(
    ("text", "fault"),
    [
        ("", "empty"),
        ("type octile\nheight 2\nwidth 2\n", "no 'map' line"),
        ("type octile\nwidth 2\nmap\n..\n", "lacks 'height'"),
        ("type hex\nheight 1\nwidth 1\nmap\n.\n", "not 'octile'"),
        ("type octile\nheight x\nwidth 1\nmap\n.\n", "must be integers"),
        ("type octile\nheight 3\nwidth 2\nmap\n..\n..\n", "height 3 but the map has 2 rows"),
        ("type octile\nheight 1\nwidth 2\nmap\n..\n..\n", "height 1 but the map has 2 rows"),
        ("type octile\nheight 2\nwidth 2\nmap\n..\n...\n", "row 1 .* 3 characters"),
        ("type octile\nheight 1\nwidth 2\nmap\n.x\n", "unknown terrain character 'x' at x=1, y=0"),
        ("type octile\nheight 99999999\nwidth 99999999\nmap\n.\n", "exceeds the limit"),
        ("type octile\nheight 0\nwidth 5\nmap\n", "must be positive"),
        ("banana\n", "expected a header line"),
    ],
)
def test_bad_map_text(text: str, fault: str) -> None:
    with pytest.raises(MapFormatError, match=fault) as info:
        parse_map(text, "bad.map")
    assert str(info.value).startswith("bad.map:")
    assert "\n" not in str(info.value)


@pytest.mark.parametrize(
    ("text", "fault"),
    [
        ("", "empty"),
        ("0\tm.map\t1\t1\t0\t0\t0\t0\t0\n", "expected 'version 1'"),
        ("version 2\n", "expected 'version 1'"),
        ("version 1\n0\tm.map\t1\t1\t0\t0\t0\n", "got 7"),
        ("version 1\n0\tm.map\tone\t1\t0\t0\t0\t0\t0\n", "must be numbers"),
        ("version 1\n0\tm.map\t1\t1\t0\t0\t0\t0\tnan\n", "not valid"),
    ],
)
def test_bad_scen_text(text: str, fault: str) -> None:
    with pytest.raises(ScenarioError, match=fault) as info:
        parse_scen(text, "bad.scen")
    assert str(info.value).startswith("bad.scen:")
