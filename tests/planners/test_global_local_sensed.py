"""``global-local`` and ``global-rule`` on a map the robot learns as it drives (``known="sensed"``):
legal paths through true-free cells on every map, the known map's A* search space kept equal to
one built from scratch, route cuts repaired by D* Lite, and the figures a sensed run reports."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from qnav.errors import ArgumentError
from qnav.learn.model import Model, load_model
from qnav.planners.astar import AStar, block_cell
from qnav.planners.global_local import GlobalLocalPlanner
from qnav.planners.global_local.sensing import SensedRoute, route_cut
from qnav.planners.registry import make_planner
from qnav.robot.motion import path_length, validate_path
from qnav.world.grid import Grid
from qnav.world.load import load_map

from ..strategies import grids, grids_with_pair


@pytest.fixture(scope="module")
def general() -> Model:
    return load_model("builtin:general")


def _joined(grid: Grid, start, goal) -> bool:  # type: ignore[no-untyped-def]
    return AStar(grid).plan(start, goal).success


def _has_a_joined_pair(grid: Grid) -> bool:
    """What a learned drive's map needs (two free cells side by side)."""
    f = grid.free
    return bool((f[:, 1:] & f[:, :-1]).any() or (f[1:, :] & f[:-1, :]).any())


@settings(max_examples=30, deadline=None)
@given(case=grids_with_pair(max_side=16), rule=st.booleans())
def test_sensed_paths_are_legal_through_true_free_cells(general, case, rule):
    """Whatever the map, the cells driven are an 8-neighbour path through true-free cells
    without corner cutting, from the start; a success ends on the goal with the path's length,
    a pair the true map does not join fails as ``not connected``."""
    grid, start, goal = case
    assume(_has_a_joined_pair(grid))
    planner = make_planner("global-rule" if rule else "global-local", general, known="sensed")
    res = planner.plan(grid, start, goal, 3)
    assert validate_path(grid, res.path) is None
    assert res.path[0] == start
    assert 0.0 < res.seen <= 1.0
    if not _joined(grid, start, goal):
        assert not res.success and res.reason.startswith("not connected")
        return
    assert res.astar_length == pytest.approx(AStar(grid).plan(start, goal).length)
    if res.success:
        assert res.path[-1] == goal
        assert res.length == pytest.approx(path_length(res.path))
        assert res.length >= res.astar_length - 1e-9


@settings(max_examples=40, deadline=None)
@given(grid=grids(max_side=14, min_side=2), data=st.data(), cut=st.booleans())
def test_block_cell_keeps_the_search_space_as_built_from_scratch(grid, data, cut):
    """Blocking cells one by one in a search space leaves every legal-move byte as A* builds them
    for the map with those cells blocked (both corner rules)."""
    free = grid.free.copy()
    space = AStar(Grid(free.copy()), 8, cut).search_space()
    padded = np.zeros((grid.height + 2, grid.width + 2), dtype=np.uint8)
    padded[1:-1, 1:-1] = free
    padded = padded.ravel()
    cells = data.draw(
        st.lists(st.tuples(st.integers(0, grid.width - 1), st.integers(0, grid.height - 1)), max_size=6)
    )
    for x, y in cells:
        free[y, x] = False
        block_cell(space, padded, x, y, cut)
    fresh = AStar(Grid(free), 8, cut).search_space()
    assert np.array_equal(space.cellb[0::2], fresh.cellb[0::2])


def test_route_cut_sees_route_cells_and_diagonal_sides():
    passable = np.ones((4, 4), dtype=bool)
    route = np.array([[0, 0], [1, 1], [2, 2]], dtype=np.int64)
    assert not route_cut(route, 0, passable, False)
    passable[0, 1] = False  # a side cell of the first diagonal step
    assert route_cut(route, 0, passable, False)
    assert not route_cut(route, 0, passable, True)  # corner cutting may pass it
    assert not route_cut(route, 1, passable, False)  # behind the robot
    passable[2, 2] = False
    assert route_cut(route, 1, passable, True)


@pytest.mark.parametrize("name", ["global-local", "global-rule"])
def test_a_wall_seen_late_is_repaired_and_the_run_reports_what_it_learned(general, name):
    """On the U-trap the first route (freespace) runs into the trap; the robot replans when it
    sees its walls, reaches the goal, and has seen part of the map only; the same query twice
    gives the same run."""
    grid = load_map("builtin:u-trap")
    planner = make_planner(name, general, known="sensed")
    pairs = [((2, 7), (21, 7)), ((21, 7), (2, 7)), ((1, 1), (22, 13))]
    replanned = 0
    for start, goal in pairs:
        start, goal = grid.require_free(start, "s"), grid.require_free(goal, "g")
        a = planner.plan(grid, start, goal)
        b = planner.plan(grid, start, goal)
        assert a.success, a.reason
        assert (a.path, a.length, a.replans, a.seen) == (b.path, b.length, b.replans, b.seen)
        assert a.seen < 1.0
        assert a.to_dict()["length_ratio"] == pytest.approx(a.length / a.astar_length)
        replanned += a.replans > 0
    assert replanned


def test_sensed_on_a_known_map_shape_and_full_mode_untouched(general):
    """The full mode is the planner it was (its own tests pin its numbers); sensed differs in
    what it knows, so on a maze it sees less than all and its first route is the freespace one."""
    grid = load_map("builtin:small-maze")
    start, goal = (1, 1), (19, 17)
    full = make_planner("global-local", general).plan(grid, start, goal)
    sensed = make_planner("global-local", general, known="sensed").plan(grid, start, goal)
    assert full.success and sensed.success
    assert full.seen is None
    assert full.route == AStar(grid).plan(start, goal).path
    assert validate_path(Grid(np.ones(grid.shape, dtype=bool)), sensed.route) is None
    assert len(sensed.route) <= len(full.route)


def test_global_rule_needs_no_model_and_refuses_an_unknown_driver(general):
    planner = make_planner("global-rule")
    assert planner.name == "global-rule"
    res = planner.plan(load_map("builtin:four-rooms"), (1, 1), (19, 15))
    assert res.success and res.decisions.table == 0 and res.decisions.network == 0
    with pytest.raises(ArgumentError, match="local driver"):
        GlobalLocalPlanner(general, local="ann")
    with pytest.raises(ArgumentError, match="known"):
        GlobalLocalPlanner(general, known="partly")


@settings(max_examples=60, deadline=None)
@given(case=grids_with_pair(max_side=20), radius=st.integers(1, 3), corner_cutting=st.booleans())
def test_the_known_maps_search_arrays_are_those_of_its_passable_cells(case, radius, corner_cutting):
    """A sensed plan's A* arrays start from an open map's moves (cached per size) with the start
    window's walls blocked one by one; they must be what A* builds from the known map itself,
    and stay so as later windows block more."""
    grid, start, goal = case
    sensed = SensedRoute(grid, start, goal, radius, corner_cutting)

    def scratch() -> np.ndarray:
        known = Grid(sensed.km.passable.copy(), name="known")
        return AStar(known, 8, corner_cutting).search_space().cellb[0::2]

    assert np.array_equal(sensed.space.cellb[0::2], scratch())
    for cell in grid.free_cells()[:: max(1, len(grid.free_cells()) // 5)]:
        sensed.sense((int(cell[0]), int(cell[1])))
        assert np.array_equal(sensed.space.cellb[0::2], scratch())
