"""The supplied control policy: its three rules on concrete poses, and the shield it gives."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from qnav.learn.scp import allowed_actions, allowed_mask
from qnav.robot import Action, Heading, Pose, step
from qnav.world.ascii import parse_ascii
from qnav.world.generators.random_field import random_field

from ..strategies import grids_with_pair

A = Action
ROTATIONS = [A.LEFT45, A.RIGHT45, A.LEFT90, A.RIGHT90, A.REVERSE]
MOVING = [A.FORWARD, *ROTATIONS]

# Cells are (x, y) = (column, row); S marks where the robot stands in WALL_AHEAD.
WALL_AHEAD = parse_ascii(
    """
......
.S#...
......
"""
)
CORNER = parse_ascii(
    """
......
#.....
......
"""
)
OPEN = parse_ascii("\n".join(["." * 9] * 9))


@pytest.mark.parametrize("goal", [(5, 1), (0, 1), (1, 0), (5, 2)])
def test_blocked_ahead_allows_only_the_five_rotations(goal):
    # Facing east at (1, 1) with a wall at (2, 1): whatever the goal, turn.
    assert allowed_actions(WALL_AHEAD, Pose(1, 1, Heading.EAST), goal) == ROTATIONS


@pytest.mark.parametrize(
    ("x", "y", "heading"), [(0, 0, Heading.WEST), (0, 0, Heading.NORTH), (5, 2, Heading.SOUTHEAST)]
)
def test_the_map_edge_counts_as_blocked(x, y, heading):
    assert allowed_actions(WALL_AHEAD, Pose(x, y, heading), (3, 0)) == ROTATIONS


def test_a_diagonal_that_would_cut_a_corner_counts_as_blocked():
    # At (0, 2) facing north-east: (1, 1) is free but the side cell (0, 1) is blocked.
    pose = Pose(0, 2, Heading.NORTHEAST)
    goal = (3, 0)  # 33.7 deg absolute, 11.3 deg right of the heading
    assert allowed_actions(CORNER, pose, goal) == ROTATIONS
    assert allowed_actions(CORNER, pose, goal, corner_cutting=True) == [A.FORWARD]
    # The other side blocked instead: at (0, 3) facing north-east, (1, 3) is blocked.
    other = parse_ascii("......\n......\n......\n.#....\n")
    pose = Pose(0, 3, Heading.NORTHEAST)
    assert allowed_actions(other, pose, (3, 0)) == ROTATIONS
    assert allowed_actions(other, pose, (3, 0), corner_cutting=True) == [A.FORWARD]  # goal dead ahead


@pytest.mark.parametrize(
    ("heading", "goal", "expected"),
    [
        (Heading.EAST, (8, 4), [A.FORWARD]),  # dead ahead
        (Heading.EAST, (8, 2), [A.FORWARD]),  # 26.6 deg left
        (Heading.EAST, (6, 2), [A.FORWARD]),  # exactly 45 deg: still within
        (Heading.EAST, (6, 6), [A.FORWARD]),  # exactly -45 deg
        (Heading.NORTHEAST, (4, 0), [A.FORWARD]),  # straight up: 45 deg left of north-east
        (Heading.EAST, (6, 1), MOVING),  # 56.3 deg: free choice
        (Heading.EAST, (0, 4), MOVING),  # behind
        (Heading.NORTH, (8, 4), MOVING),  # 90 deg right
        (Heading.SOUTHWEST, (8, 0), MOVING),  # behind on a diagonal
    ],
)
def test_free_ahead(heading, goal, expected):
    assert allowed_actions(OPEN, Pose(4, 4, heading), goal) == expected


@given(grids_with_pair(max_side=12), st.integers(0, 7), st.booleans())
def test_stop_is_never_offered_and_the_mask_is_int8(case, heading, corner_cutting):
    grid, start, goal = case
    pose = Pose(*start, Heading(heading))
    mask = allowed_mask(grid, pose, goal, corner_cutting)
    assert mask.dtype == np.int8 and mask.shape == (7,)
    assert mask[A.STOP] == 0
    assert set(np.unique(mask)) <= {0, 1}
    assert [Action(a) for a in np.flatnonzero(mask)] == allowed_actions(grid, pose, goal, corner_cutting)
    assert allowed_actions(grid, pose, goal, corner_cutting) in (ROTATIONS, [A.FORWARD], MOVING)


def test_shielded_random_rollouts_never_collide():
    """10,000 steps of random driving under the SCP on 200 random maps: no collision, ever, and
    the robot never stands anywhere but on a free cell."""
    rng = np.random.default_rng(20240601)
    steps = turns = moves = 0
    for i in range(200):
        density = (0.1, 0.2, 0.3, 0.4)[i % 4]
        corner_cutting = i % 5 == 0
        grid = random_field(int(rng.integers(5, 17)), int(rng.integers(5, 17)), density, seed=i)
        cells = grid.free_cells()
        if len(cells) == 0:
            continue
        x, y = cells[rng.integers(len(cells))]
        goal = tuple(int(v) for v in cells[rng.integers(len(cells))])
        pose = Pose(int(x), int(y), Heading(int(rng.integers(8))))
        for _ in range(50):
            choices = allowed_actions(grid, pose, goal, corner_cutting)
            action = choices[int(rng.integers(len(choices)))]
            outcome = step(grid, pose, action, corner_cutting)
            assert not outcome.collided, (grid.name, pose, action)
            assert grid.is_free(outcome.pose.cell), (grid.name, pose, action)
            moves += outcome.pose.cell != pose.cell
            turns += action != A.FORWARD
            pose = outcome.pose
            steps += 1
    assert steps >= 10_000
    assert moves > 2_000 and turns > 2_000  # the rollouts really drove around
