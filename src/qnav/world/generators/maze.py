"""Seeded map generators: random obstacle fields and perfect mazes.

Every random choice flows from ``seed`` through :func:`numpy.random.default_rng`, so the same
arguments always give the same map.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from qnav.errors import ArgumentError
from qnav.world.grid import Cell, Grid, check_size

#: 4-connectivity: without corner cutting, two free cells are joined by an 8-connected path
#: exactly when they are joined by a 4-connected one (each legal diagonal has a free side).
_FOUR = ndimage.generate_binary_structure(2, 1)
_EIGHT = ndimage.generate_binary_structure(2, 2)


def connected(free: np.ndarray, a: Cell, b: Cell, corner_cutting: bool = False) -> bool:
    """True if free cells ``a`` and ``b`` are joined by a legal path on ``free`` (H, W)."""
    if not (free[a[1], a[0]] and free[b[1], b[0]]):
        return False
    labels, _ = ndimage.label(free, structure=_EIGHT if corner_cutting else _FOUR)
    return bool(labels[a[1], a[0]] == labels[b[1], b[0]])


def largest_component(free: np.ndarray, corner_cutting: bool = False) -> np.ndarray:
    """``free`` with every cell outside its largest connected free region blocked."""
    labels, n = ndimage.label(free, structure=_EIGHT if corner_cutting else _FOUR)
    if n <= 1:
        return free.copy()
    sizes = np.bincount(labels.ravel())
    sizes[0] = 0
    return labels == int(np.argmax(sizes))


def random_field(
    width: int,
    height: int,
    density: float,
    seed: int = 0,
    *,
    start: Cell | None = None,
    goal: Cell | None = None,
    ensure_connected: bool = True,
    single_component: bool = False,
    border: bool = False,
    max_tries: int = 100,
) -> Grid:
    """A ``width`` x ``height`` grid whose cells are blocked independently with probability
    ``density`` (0 <= density < 1).

    If ``start`` and ``goal`` are given they are kept free and, with ``ensure_connected``, the
    field is redrawn (up to ``max_tries`` times, then a seeded corridor is carved) until they are
    joined. ``single_component`` blocks every free cell outside the largest free region, so any
    two free cells are joined. ``border`` walls the outer ring.
    """
    check_size(height, width, "random_field")
    if not 0.0 <= density < 1.0:
        raise ArgumentError(f"density {density} must be in [0, 1)")
    rng = np.random.default_rng(seed)
    for cell, label in ((start, "start"), (goal, "goal")):
        if cell is not None and not (0 <= cell[0] < width and 0 <= cell[1] < height):
            raise ArgumentError(f"{label} {cell} is outside a {width}x{height} map")

    def draw() -> np.ndarray:
        free = rng.random((height, width)) >= density
        if border:
            free[0, :] = free[-1, :] = False
            free[:, 0] = free[:, -1] = False
        for cell in (start, goal):
            if cell is not None:
                free[cell[1], cell[0]] = True
        return free

    free = draw()
    if start is not None and goal is not None and ensure_connected:
        tries = 1
        while not connected(free, start, goal) and tries < max_tries:
            free = draw()
            tries += 1
        if not connected(free, start, goal):
            _carve(free, start, goal, rng)
    if single_component:
        keep = largest_component(free)
        for cell in (start, goal):
            if cell is not None and not keep[cell[1], cell[0]]:
                raise ArgumentError(f"{cell} is not in the largest free region; pick another cell")
        free = keep
    desc = f"random_field({width}x{height}, density={density}, seed={seed})"
    return Grid(
        free,
        name=f"random-{width}x{height}-{density:g}-s{seed}",
        source=desc,
        start=start,
        goal=goal,
    )


def _carve(free: np.ndarray, a: Cell, b: Cell, rng: np.random.Generator) -> None:
    """Clear a seeded monotone 4-connected corridor from ``a`` to ``b`` (in place)."""
    x, y = a
    free[y, x] = True
    while (x, y) != tuple(b):
        moves = []
        if x != b[0]:
            moves.append((int(np.sign(b[0] - x)), 0))
        if y != b[1]:
            moves.append((0, int(np.sign(b[1] - y))))
        dx, dy = moves[int(rng.integers(len(moves)))]
        x, y = x + dx, y + dy
        free[y, x] = True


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


def require_size(kind: str, width: int, height: int, min_width: int, min_height: int) -> None:
    """Refuse a ``width`` x ``height`` map smaller than ``min_width`` x ``min_height`` for ``kind``."""
    for value, label in ((width, "width"), (height, "height")):
        if isinstance(value, bool) or not isinstance(value, int | np.integer):
            raise ArgumentError(f"{kind}: {label} {value!r} must be an integer")
    if width < min_width or height < min_height:
        raise ArgumentError(
            f"{kind}: size {width}x{height} is too small; this kind needs at least {min_width}x{min_height}"
        )
    check_size(int(height), int(width), kind)


def one_region(free: np.ndarray, kind: str, width: int, height: int, seed: int, source: str) -> Grid:
    """``free`` (H, W) cut to its largest 4-connected free region, as a Grid named
    ``KIND-WxH-sSEED``; refused if fewer than two free cells remain (no start and goal fit)."""
    free = largest_component(free)
    if np.count_nonzero(free) < 2:
        raise ArgumentError(f"{kind}: size {width}x{height} with these settings leaves under 2 free cells")
    return Grid(free, name=f"{kind}-{width}x{height}-s{seed}", source=source)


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
