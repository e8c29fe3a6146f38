"""Seeded random obstacle fields: the general :func:`random_field` and the ``random`` kind.

Every random choice flows from ``seed`` through :func:`numpy.random.default_rng`, so the same
arguments always give the same map.
"""

from __future__ import annotations

import numpy as np

from qnav.errors import ArgumentError
from qnav.world.generators.regions import connected, largest_component, one_region, require_size
from qnav.world.grid import Cell, Grid, check_size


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


def random_map(width: int, height: int, seed: int, *, density: float = 0.2) -> Grid:
    """A random field cut to its largest free region (:func:`random_field`); if that holds
    under two cells (a dense field on a small map), redrawn from seeds derived from ``seed``."""
    require_size("random", width, height, 4, 4)
    for attempt in range(100):
        sub = seed if attempt == 0 else int(np.random.default_rng([seed, attempt]).integers(2**62))
        grid = random_field(width, height, density, sub, single_component=True)
        if grid.free_count >= 2:
            source = f"random_field({width}x{height}, density={density:g}, seed={sub})"
            return one_region(grid.free.copy(), "random", width, height, seed, source)
    raise ArgumentError(f"random: density {density:g} leaves under 2 joined free cells on {width}x{height}")
