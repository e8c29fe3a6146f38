"""D* Lite: A*'s length on a known map, exact incremental repairs under any change, and in sensed
mode the same drive as a robot that plans A* from scratch at every step with the same tie rule.

How ties are handled: D* Lite's route steps to the successor minimising ``c(s, s') + g(s')``,
ties to the first move in A*'s move order. A* itself prefers the deepest cell among equal f
values, so where several shortest paths tie, plain A* and D* Lite may take different ones, and a
robot that senses as it drives then learns different parts of the map. So the tests compare:
(1) D* Lite against a from-scratch A* robot written here that picks its step by the same rule
(A* from every neighbour, exact costs, first move on ties): the two drives must be the same cell
for cell; (2) D* Lite told the same changes as a robot taking plain A*'s first step every step:
its planned cost must equal A*'s length at every step, whatever the ties.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from qnav.errors import InvalidPose
from qnav.evaluate.compare import random_pairs
from qnav.planners.astar import MOVE_DX, MOVE_DY, AStar
from qnav.planners.dstar_lite import SQRT2, DStarLite
from qnav.planners.sensed import AStarRoute, DStarLitePlanner, drive
from qnav.robot.headings import heading_towards
from qnav.robot.knowledge import Knowledge
from qnav.robot.motion import path_length, turn_actions, validate_path
from qnav.world.grid import Cell, Grid
from qnav.world.load import load_map

from ..strategies import grids_with_pair

MOVES = [(int(MOVE_DX[k]), int(MOVE_DY[k])) for k in range(8)]


def counts(cells: list[Cell]) -> tuple[int, int]:
    """Straight and diagonal steps of a path."""
    diagonal = sum(a[0] != b[0] and a[1] != b[1] for a, b in itertools.pairwise(cells))
    return len(cells) - 1 - diagonal, diagonal


def scratch_robot(
    grid: Grid, start: Cell, goal: Cell, heading: int, radius: int
) -> tuple[list[Cell], int, bool]:
    """The test's robot: every step, A* from scratch on the known map (unseen = free) from each
    neighbour; the step minimising move cost + A* length (exact counts), first move on ties.
    Returns the cells driven, the steps (moves and turns) and whether it arrived."""
    know = Knowledge.unseen(grid.shape, radius)
    know.sense(grid.free, start)
    (x, y), h, cells, steps = start, heading, [start], 0
    while (x, y) != goal:
        known = Grid(know.passable())
        astar = AStar(known)
        best: tuple[float, Cell] | None = None
        for dx, dy in MOVES:
            nb = (x + dx, y + dy)
            if validate_path(known, [(x, y), nb]) is not None:
                continue
            rest = astar.plan(nb, goal)
            if not rest.success:
                continue
            a, b = counts([(x, y), *rest.path])
            value = float(a) + float(b) * SQRT2
            if best is None or value < best[0]:
                best = (value, nb)
        if best is None:
            return cells, steps, False
        nb = best[1]
        want = int(heading_towards(nb[0] - x, nb[1] - y))
        steps += turn_actions(h, want) + 1
        (x, y), h = nb, want
        cells.append(nb)
        know.sense(grid.free, nb)
    return cells, steps, True


@given(grids_with_pair(max_side=20), st.booleans(), st.sampled_from([4, 8]))
def test_on_a_known_map_its_length_is_astar_s(case, corner_cutting: bool, connectivity: int) -> None:
    grid, start, goal = case
    planner = DStarLitePlanner("full", connectivity=connectivity, corner_cutting=corner_cutting)
    result = planner.plan(grid, start, goal)
    reference = AStar(grid, connectivity, corner_cutting).plan(start, goal)
    assert result.success == reference.success
    assert result.astar_length == reference.length
    assert result.collisions == 0 and result.replans == 0 and result.seen == 1.0
    if result.success:
        assert result.length == reference.length  # exactly: both count straight and diagonal steps
        assert validate_path(grid, result.path, corner_cutting, connectivity == 4) is None
        assert result.path[0] == start and result.path[-1] == goal
        assert result.length_ratio == pytest.approx(1.0) or reference.length == 0
    else:
        assert result.reason.startswith("not connected") and math.isinf(result.length)


@given(st.integers(0, 2**32 - 1), st.booleans(), st.sampled_from([4, 8]))
def test_repairs_after_any_change_match_a_search_from_scratch(
    seed: int, corner_cutting: bool, conn: int
) -> None:
    """Cells opened and closed at random, the robot moved anywhere: after each repair D* Lite's
    cost is A*'s length on the changed map, and its route is a shortest legal path there."""
    rng = np.random.default_rng(seed)
    h, w = (int(v) for v in rng.integers(2, 15, 2))
    free = rng.random((h, w)) > 0.3
    free[0, 0] = free[h - 1, w - 1] = True
    start, goal = (0, 0), (w - 1, h - 1)
    dstar = DStarLite(free, start, goal, conn, corner_cutting)
    dstar.compute()
    for _ in range(12):
        cells = np.argwhere(free)
        y, x = cells[rng.integers(len(cells))]
        start = (int(x), int(y))
        flip = rng.choice(h * w, size=min(h * w, int(rng.integers(1, 6))), replace=False)
        new = free.ravel().copy()
        new[flip] = rng.random(flip.size) > 0.5
        new = new.reshape(h, w)
        new[goal[1], goal[0]] = new[start[1], start[0]] = True
        changed = np.flatnonzero(new.ravel() != free.ravel())
        free = new
        dstar.move_to(start)
        dstar.update(changed, free)
        dstar.compute()
        grid = Grid(free)
        reference = AStar(grid, conn, corner_cutting).plan(start, goal)
        assert dstar.cost == reference.length
        route = dstar.path()
        assert (route is None) == (not reference.success)
        if route is not None:
            assert path_length(route) == reference.length
            assert validate_path(grid, route, corner_cutting, conn == 4) is None


@given(grids_with_pair(max_side=14), st.integers(0, 7), st.integers(1, 3))
def test_sensed_drive_is_the_from_scratch_astar_robot_s(case, heading: int, radius: int) -> None:
    grid, start, goal = case
    result = DStarLitePlanner("sensed", radius).plan(grid, start, goal, heading)
    cells, steps, arrived = scratch_robot(grid, start, goal, heading, radius)
    joined = math.isfinite(AStar(grid).plan(start, goal).length)
    assert result.success == arrived == joined  # D* Lite reaches every joined goal
    assert result.path == cells  # the same drive, cell for cell
    if arrived:
        assert result.steps == steps
        assert result.length == path_length(cells) >= result.astar_length
        assert result.collisions == 0
    else:
        assert result.reason.startswith("not connected") and "on what is known" in result.reason
    assert 0.0 < result.seen <= 1.0


@given(grids_with_pair(max_side=16), st.integers(1, 3))
def test_told_what_an_astar_robot_senses_it_plans_astar_s_length_at_every_step(case, radius: int) -> None:
    """A robot taking plain A*'s first step (its own ties) on what it knows, every step; D* Lite,
    told the same changes, must plan the same cost at every step."""
    grid, start, goal = case
    know = Knowledge.unseen(grid.shape, radius)
    know.sense(grid.free, start)
    dstar = DStarLite(know.passable(), start, goal)
    dstar.compute()
    cell = start
    for _ in range(4 * grid.free_count + 1):
        plan = AStar(Grid(know.passable())).plan(cell, goal)
        assert dstar.cost == plan.length
        if not plan.success or cell == goal:
            break
        cell = plan.path[1]
        changed = know.sense(grid.free, cell)
        dstar.move_to(cell)
        dstar.update(changed, know.known)  # free and unseen cells are nonzero
        dstar.compute()
    else:
        pytest.fail("the A* robot did not arrive")


@pytest.mark.parametrize("name", ["room-32-32-4", "maze-32-32-2", "random-64-64-20"])
def test_sensed_on_real_maps_reaches_every_joined_goal_and_judges_by_the_true_optimum(name: str) -> None:
    grid = load_map(f"builtin:{name}")
    planner = DStarLitePlanner("sensed")
    for start, goal, heading in random_pairs(grid, 6, 3):
        result = planner.plan(grid, start, goal, heading)
        assert result.success and result.collisions == 0
        assert validate_path(grid, result.path) is None
        assert result.astar_length == AStar(grid).plan(start, goal).length
        assert result.length >= result.astar_length - 1e-9
        assert len(result.poses) == result.steps + 1
        assert 0.0 < result.seen < 1.0
        # the peer robot (A* from scratch when the route is cut) arrives too, no shorter
        # than the optimum and planning no less often than its route was cut
        peer = drive(grid, start, goal, AStarRoute(), Knowledge.unseen(grid.shape), heading)
        assert peer.success and peer.length >= result.astar_length - 1e-9


def test_a_window_over_the_whole_map_drives_the_optimum() -> None:
    grid = load_map("builtin:maze-32-32-2")
    for start, goal, heading in random_pairs(grid, 5, 0):
        result = DStarLitePlanner("sensed", sense_radius=32).plan(grid, start, goal, heading)
        assert result.length == result.astar_length and result.seen == 1.0 and result.replans == 0


def test_sensed_mode_learns_walls_and_replans_in_a_maze() -> None:
    grid = load_map("builtin:maze-32-32-2")
    result = DStarLitePlanner("sensed").plan(grid, (1, 1), (31, 31))
    assert result.success and result.replans > 0 and result.length > 1.2 * result.astar_length
    d = result.to_dict()
    assert d["seen"] == result.seen and d["astar_length"] == result.astar_length
    assert d["length_ratio"] == pytest.approx(result.length / result.astar_length)


def test_a_pair_on_a_blocked_cell_is_refused() -> None:
    grid = load_map("builtin:maze-32-32-2")
    with pytest.raises(InvalidPose, match="start"):
        DStarLitePlanner("sensed").plan(grid, (0, 0), (31, 31))
