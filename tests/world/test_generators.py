"""Seeded generators: reproducible, the right density, connected when asked, perfect mazes."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from qnav.errors import ArgumentError
from qnav.planners.astar import AStar
from qnav.world.generators.maze import perfect_maze
from qnav.world.generators.random_field import random_field
from qnav.world.generators.regions import connected, largest_component


def test_same_seed_same_map_other_seed_other_map() -> None:
    a = random_field(40, 30, 0.3, seed=7)
    b = random_field(40, 30, 0.3, seed=7)
    c = random_field(40, 30, 0.3, seed=8)
    assert np.array_equal(a.free, b.free)
    assert not np.array_equal(a.free, c.free)
    assert a.shape == (30, 40)


def test_density_is_respected() -> None:
    grid = random_field(200, 200, 0.25, seed=1, ensure_connected=False)
    assert abs(1 - grid.free_count / 40000 - 0.25) < 0.01


@given(st.integers(0, 10_000), st.sampled_from([0.2, 0.35, 0.5, 0.7]))
def test_start_and_goal_are_connected_when_asked(seed: int, density: float) -> None:
    start, goal = (0, 0), (19, 14)
    grid = random_field(20, 15, density, seed, start=start, goal=goal)
    assert grid.is_free(start) and grid.is_free(goal)
    assert AStar(grid).plan(start, goal).success


def test_single_component_joins_every_free_cell() -> None:
    grid = random_field(30, 30, 0.4, seed=3, single_component=True)
    cells = grid.free_cells()
    planner = AStar(grid)
    rng = np.random.default_rng(0)
    for _ in range(20):
        a, b = cells[rng.integers(len(cells))], cells[rng.integers(len(cells))]
        assert planner.plan(tuple(a), tuple(b)).success


def test_connectivity_without_corner_cutting_is_four_connectivity() -> None:
    free = np.array([[True, False], [False, True]])
    assert not connected(free, (0, 0), (1, 1))
    assert connected(free, (0, 0), (1, 1), corner_cutting=True)
    assert largest_component(free).sum() == 1


@given(st.integers(1, 12), st.integers(1, 12), st.integers(0, 1000), st.integers(1, 3))
def test_perfect_maze_is_a_tree(cols: int, rows: int, seed: int, corridor: int) -> None:
    maze = perfect_maze(cols, rows, seed, corridor=corridor)
    assert maze.shape == (rows * (corridor + 1) + 1, cols * (corridor + 1) + 1)
    assert AStar(maze).plan(maze.start, maze.goal).success
    if corridor == 1:
        # A spanning tree of cols*rows cells has cols*rows - 1 passages: free cells = 2n - 1.
        assert maze.free_count == 2 * cols * rows - 1


def test_bad_generator_arguments() -> None:
    with pytest.raises(ArgumentError, match="density"):
        random_field(5, 5, 1.0)
    with pytest.raises(ArgumentError, match="outside"):
        random_field(5, 5, 0.1, start=(5, 0), goal=(0, 0))
    with pytest.raises(ArgumentError, match="at least 1"):
        perfect_maze(0, 3)
