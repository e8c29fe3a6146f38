"""Seeded mazes: the perfect maze of :func:`perfect_maze` and the ``maze`` kind (:func:`fitted_maze`).

Every random choice flows from ``seed`` through :func:`numpy.random.default_rng`, so the same
arguments always give the same map.
"""

from __future__ import annotations

import numpy as np

from qnav.errors import ArgumentError
from qnav.world.generators.regions import one_region, require_size
from qnav.world.grid import Grid, check_size


def perfect_maze(
    cols: int,
    rows: int,
    seed: int = 0,
    *,
    corridor: int = 1,
    wall: int = 1,
) -> Grid:
    """A perfect maze (one path between any two cells) of ``cols`` x ``rows`` maze cells.

    Each maze cell is ``corridor`` grid cells wide and walls are ``wall`` cells thick, so the
    grid is ``cols*(corridor+wall)+wall`` wide. Carved by a seeded depth-first search (the
    recursive backtracker, run iteratively). The start is the top-left cell and the goal the
    bottom-right one.
    """
    if cols < 1 or rows < 1 or corridor < 1 or wall < 1:
        raise ArgumentError("maze cols, rows, corridor and wall must all be at least 1")
    pitch = corridor + wall
    width, height = cols * pitch + wall, rows * pitch + wall
    check_size(height, width, "perfect_maze")
    rng = np.random.default_rng(seed)
    free = np.zeros((height, width), dtype=bool)

    def open_cell(cx: int, cy: int) -> None:
        x0, y0 = wall + cx * pitch, wall + cy * pitch
        free[y0 : y0 + corridor, x0 : x0 + corridor] = True

    visited = np.zeros((rows, cols), dtype=bool)
    stack = [(0, 0)]
    visited[0, 0] = True
    open_cell(0, 0)
    steps = ((1, 0), (-1, 0), (0, 1), (0, -1))
    while stack:
        cx, cy = stack[-1]
        options = [
            (cx + dx, cy + dy)
            for dx, dy in steps
            if 0 <= cx + dx < cols and 0 <= cy + dy < rows and not visited[cy + dy, cx + dx]
        ]
        if not options:
            stack.pop()
            continue
        nx, ny = options[int(rng.integers(len(options)))]
        visited[ny, nx] = True
        open_cell(nx, ny)
        # Knock down the wall between the two maze cells.
        x0 = wall + min(cx, nx) * pitch
        y0 = wall + min(cy, ny) * pitch
        if nx != cx:
            free[y0 : y0 + corridor, x0 + corridor : x0 + pitch] = True
        else:
            free[y0 + corridor : y0 + pitch, x0 : x0 + corridor] = True
        stack.append((nx, ny))
    start = (wall, wall)
    goal = (width - wall - 1, height - wall - 1)
    return Grid(
        free,
        name=f"maze-{cols}x{rows}-s{seed}",
        source=f"perfect_maze({cols}x{rows}, corridor={corridor}, wall={wall}, seed={seed})",
        start=start,
        goal=goal,
    )


def fitted_maze(
    width: int,
    height: int,
    seed: int = 0,
    *,
    corridor: int | None = None,
    loops: float = 0.0,
) -> Grid:
    """A maze of exactly ``width`` x ``height`` cells: the largest :func:`perfect_maze` of
    ``corridor``-wide passages (1..4; drawn from the seed in 1..3 when ``None``) and 1-cell walls
    that fits, centred and padded with wall, with a ``loops`` fraction (0..1) of its inner
    walls between two passages knocked down (a braided maze, several routes between cells).

    The knocked-down walls are whole wall segments between two maze cells, never the posts at
    wall crossings, so no free square wider than ``corridor`` appears.
    """
    rng = np.random.default_rng(seed)
    if corridor is None:
        fits = [c for c in (1, 2, 3) if width >= 2 * c + 3 and height >= 2 * c + 3]
        corridor = int(rng.choice(fits)) if fits else 1
    if not 1 <= corridor <= 4:
        raise ArgumentError(f"maze: corridor {corridor} must be in 1..4")
    if not 0.0 <= loops <= 1.0:
        raise ArgumentError(f"maze: loops {loops} must be in [0, 1]")
    pitch = corridor + 1
    require_size("maze", width, height, 2 * pitch + 1, 2 * pitch + 1)
    cols, rows = (width - 1) // pitch, (height - 1) // pitch
    maze = perfect_maze(cols, rows, int(rng.integers(2**62)), corridor=corridor).free.copy()
    if loops > 0:
        _braid(maze, cols, rows, corridor, loops, rng)
    free = np.zeros((height, width), dtype=bool)
    ox, oy = (width - maze.shape[1]) // 2, (height - maze.shape[0]) // 2
    free[oy : oy + maze.shape[0], ox : ox + maze.shape[1]] = maze
    source = f"fitted_maze({width}x{height}, corridor={corridor}, loops={loops:g}, seed={seed})"
    return one_region(free, "maze", width, height, seed, source)


def _braid(
    maze: np.ndarray, cols: int, rows: int, corridor: int, loops: float, rng: np.random.Generator
) -> None:
    """Knock down (in place) each still-standing wall segment between two neighbouring maze
    cells with probability ``loops``."""
    pitch = corridor + 1
    for cy in range(rows):
        for cx in range(cols):
            x0, y0 = 1 + cx * pitch, 1 + cy * pitch
            if cx + 1 < cols:  # the wall to the right of this maze cell
                seg = maze[y0 : y0 + corridor, x0 + corridor]
                if not seg.any() and rng.random() < loops:
                    maze[y0 : y0 + corridor, x0 + corridor] = True
            if cy + 1 < rows:  # the wall below
                seg = maze[y0 + corridor, x0 : x0 + corridor]
                if not seg.any() and rng.random() < loops:
                    maze[y0 + corridor, x0 : x0 + corridor] = True
