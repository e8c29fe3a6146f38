"""The move rule: headings, turns, costs, corner cutting, collisions."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from qnav.robot import Action, Heading, Motion, Pose, heading_towards, path_length, step, validate_path
from qnav.robot.motion import can_advance, move_masks
from qnav.world.ascii import parse_ascii
from qnav.world.grid import Grid

from ..strategies import grids

OPEN = Grid(np.ones((5, 5), bool), name="open")


def test_heading_vectors_and_turn_directions() -> None:
    assert (Heading.EAST.dx, Heading.EAST.dy) == (1, 0)
    assert (Heading.NORTH.dx, Heading.NORTH.dy) == (0, -1)  # up the screen
    assert heading_towards(1, 1) is Heading.SOUTHEAST
    pose = Pose(2, 2, Heading.EAST)
    assert step(OPEN, pose, Action.LEFT45).pose.heading is Heading.NORTHEAST
    assert step(OPEN, pose, Action.RIGHT45).pose.heading is Heading.SOUTHEAST
    assert step(OPEN, pose, Action.LEFT90).pose.heading is Heading.NORTH
    assert step(OPEN, pose, Action.RIGHT90).pose.heading is Heading.SOUTH
    assert step(OPEN, pose, Action.REVERSE).pose.heading is Heading.WEST
    assert step(OPEN, pose, Action.STOP).pose == pose


@pytest.mark.parametrize("heading", list(Heading))
def test_forward_costs_one_or_sqrt2(heading: Heading) -> None:
    out = step(OPEN, Pose(2, 2, heading), Action.FORWARD)
    assert not out.collided
    assert out.pose.cell == (2 + heading.dx, 2 + heading.dy)
    assert out.distance == pytest.approx(math.sqrt(2) if heading.is_diagonal else 1.0)


def test_turns_cost_no_distance() -> None:
    for action in (Action.LEFT45, Action.RIGHT90, Action.REVERSE):
        out = step(OPEN, Pose(2, 2), action)
        assert out.distance == 0.0 and out.pose.cell == (2, 2)


def test_no_corner_cutting_by_default() -> None:
    grid = parse_ascii("...\n.#.\n...\n")
    # From (0,1) facing NE the step to (1,0) passes the blocked (1,1).
    out = step(grid, Pose(0, 1, Heading.NORTHEAST), Action.FORWARD)
    assert out.collided and out.pose.cell == (0, 1)
    cut = step(grid, Pose(0, 1, Heading.NORTHEAST), Action.FORWARD, corner_cutting=True)
    assert not cut.collided and cut.pose.cell == (1, 0)


def test_collisions_with_obstacles_and_the_edge() -> None:
    grid = parse_ascii(".#\n..\n")
    assert step(grid, Pose(0, 0, Heading.EAST), Action.FORWARD).collided
    assert step(grid, Pose(0, 0, Heading.WEST), Action.FORWARD).collided  # outside is blocked
    assert step(grid, Pose(0, 0, Heading.NORTH), Action.FORWARD).collided


def test_motion_tally() -> None:
    tally = Motion()
    pose = Pose(0, 0, Heading.EAST)
    for action in (Action.FORWARD, Action.RIGHT45, Action.FORWARD, Action.REVERSE):
        out = step(OPEN, pose, action)
        tally.record(action, out)
        pose = out.pose
    assert tally.steps == 4 and tally.turns == 2 and tally.rotation_degrees == 45 + 180
    assert tally.length == pytest.approx(1 + math.sqrt(2))
    assert pose == Pose(2, 1, Heading.NORTHWEST)


def test_path_length_and_validation() -> None:
    grid = parse_ascii("...\n.#.\n...\n")
    path = [(0, 0), (1, 0), (2, 0), (2, 1), (2, 2)]
    assert path_length(path) == 4
    assert validate_path(grid, path) is None
    assert "cuts a corner" in validate_path(grid, [(0, 1), (1, 0)])
    assert validate_path(grid, [(0, 1), (1, 0)], corner_cutting=True) is None
    assert "blocked" in validate_path(grid, [(0, 0), (1, 1)])
    assert "not to a neighbouring cell" in validate_path(grid, [(0, 0), (2, 0)])
    assert "diagonal" in validate_path(OPEN, [(0, 0), (1, 1)], four_connected=True)


@given(grids(max_side=12), st.integers(0, 2**31 - 1))
def test_random_walks_never_leave_free_cells(grid: Grid, seed: int) -> None:
    cells = grid.free_cells()
    if len(cells) == 0:
        return
    rng = np.random.default_rng(seed)
    x, y = cells[rng.integers(len(cells))]
    pose = Pose(int(x), int(y), Heading(int(rng.integers(8))))
    for _ in range(50):
        before = pose
        out = step(grid, pose, Action(int(rng.integers(7))))
        pose = out.pose
        assert grid.is_free(pose.cell)
        if out.collided:
            assert pose == before
        elif pose.cell != before.cell:
            assert validate_path(grid, [before.cell, pose.cell]) is None


@settings(max_examples=60, deadline=None)
@given(grid=grids(max_side=20), corner_cutting=st.booleans())
def test_the_move_masks_are_can_advance_on_every_cell_and_heading(grid, corner_cutting):
    """The per-map table the drive reads (computed once per map over a padded copy) says what
    :func:`can_advance` says, cell by cell and heading by heading, the map's edges included."""
    masks = move_masks(grid.free, corner_cutting)
    for y in range(grid.height):
        for x in range(grid.width):
            legal = [grid.free[y, x] and can_advance(grid.free, x, y, h, corner_cutting) for h in range(8)]
            want = sum(1 << h for h in range(8) if legal[h])
            assert masks[y, x] == want, (x, y)
