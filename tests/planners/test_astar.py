"""A*: exact on every shipped benchmark, equal to Dijkstra, paths that obey the move rule."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from qnav.errors import ArgumentError, InvalidPose
from qnav.evaluate.scenarios import run_scenarios
from qnav.planners.astar import AStar, astar
from qnav.planners.dijkstra import Dijkstra
from qnav.robot.motion import path_length, validate_path
from qnav.world import builtin_scen_path, load_map, read_scen
from qnav.world.ascii import parse_ascii
from qnav.world.grid import Grid
from qnav.world.movingai import check_scen_fits

from ..strategies import grids_with_pair

SMALL_AND_MEDIUM = [
    "empty-16-16",
    "empty-32-32",
    "random-32-32-10",
    "room-32-32-4",
    "maze-32-32-2",
    "arena",
    "random-64-64-20",
    "warehouse-10-20-10-2-1",
]


@pytest.mark.parametrize("name", SMALL_AND_MEDIUM)
def test_every_scen_line_is_reproduced(name: str) -> None:
    grid = load_map(f"builtin:{name}")
    lines = read_scen(builtin_scen_path(name))
    check_scen_fits(lines, grid)
    report = run_scenarios(AStar(grid).plan, lines)
    assert report.lines == len(lines) > 100
    assert report.mismatches == []
    assert report.max_abs_error < (1e-3 if name == "arena" else 1e-6)


def test_a_sample_of_maze512() -> None:
    grid = load_map("builtin:maze512-32-9")
    lines = read_scen(builtin_scen_path("maze512-32-9"))
    sample = lines[:: len(lines) // 60][:60] + lines[-10:]  # every bucket's range, plus the longest
    report = run_scenarios(AStar(grid).plan, sample)
    assert report.mismatches == []
    assert report.max_abs_error < 1e-3


def test_known_room_values_for_each_move_rule() -> None:
    grid = load_map("builtin:room-32-32-4")
    assert astar(grid, (22, 3), (2, 2)).length == pytest.approx(27.48528137, abs=1e-7)
    assert astar(grid, (22, 3), (2, 2), corner_cutting=True).length == pytest.approx(25.142, abs=1e-3)
    assert astar(grid, (22, 3), (2, 2), connectivity=4).length == 31


@pytest.mark.parametrize(("connectivity", "corner_cutting"), [(8, False), (8, True), (4, False)])
@given(case=grids_with_pair())
def test_astar_equals_dijkstra(
    case: tuple[Grid, tuple[int, int], tuple[int, int]], connectivity: int, corner_cutting: bool
) -> None:
    grid, start, goal = case
    ours = AStar(grid, connectivity, corner_cutting).plan(start, goal)
    reference = Dijkstra(grid, connectivity, corner_cutting).distances(start)[goal[1], goal[0]]
    if math.isinf(reference):
        assert not ours.success and ours.path == [] and math.isinf(ours.length)
        assert "not connected" in ours.reason
        return
    assert ours.success
    assert ours.length == pytest.approx(reference, abs=1e-9)
    assert ours.path[0] == start and ours.path[-1] == goal
    assert validate_path(grid, ours.path, corner_cutting, four_connected=connectivity == 4) is None
    assert path_length(ours.path) == pytest.approx(ours.length, abs=1e-9)


@given(case=grids_with_pair(max_side=16))
def test_octile_heuristic_never_exceeds_the_true_length(case) -> None:  # type: ignore[no-untyped-def]
    grid, start, _ = case
    dist = Dijkstra(grid).distances(start)
    ys, xs = np.nonzero(np.isfinite(dist))
    dx, dy = np.abs(xs - start[0]), np.abs(ys - start[1])
    octile = np.maximum(dx, dy) + (math.sqrt(2) - 1) * np.minimum(dx, dy)
    assert np.all(octile <= dist[ys, xs] + 1e-9)


@given(case=grids_with_pair(max_side=16), queries=st.integers(2, 6))
def test_reusing_one_planner_gives_the_same_answers(case, queries: int) -> None:  # type: ignore[no-untyped-def]
    grid, start, goal = case
    planner = AStar(grid)
    first = planner.plan(start, goal)
    for _ in range(queries):
        planner.plan(goal, start)
        again = planner.plan(start, goal)
        assert again.path == first.path and again.length == first.length


def test_start_equals_goal() -> None:
    grid = parse_ascii("...\n")
    result = astar(grid, (1, 0), (1, 0))
    assert result.success and result.path == [(1, 0)] and result.length == 0


def test_result_reports_expansions_and_time() -> None:
    grid = load_map("builtin:arena")
    result = astar(grid, (1, 11), (45, 40))
    assert result.success and result.expansions > 0 and result.seconds >= 0
    d = result.to_dict()
    assert d["path"][0] == [1, 11] and d["success"] is True and d["length"] == pytest.approx(result.length)


def test_unreachable_goal_is_a_failure_with_a_reason() -> None:
    grid = parse_ascii("..#..\n")
    result = astar(grid, (0, 0), (4, 0))
    assert not result.success and result.path == [] and result.to_dict()["length"] is None
    assert "not connected" in result.reason


def test_bad_queries() -> None:
    grid = parse_ascii(".#\n")
    with pytest.raises(InvalidPose, match="goal"):
        astar(grid, (0, 0), (1, 0))
    with pytest.raises(InvalidPose, match="start"):
        astar(grid, (0, 5), (0, 0))
    with pytest.raises(ArgumentError, match="connectivity"):
        AStar(grid, connectivity=6)
