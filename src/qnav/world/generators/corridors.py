"""Seeded corridor networks: the ``corridors`` kind, long crossing corridors with dead ends and
side rooms. Every random choice flows from ``seed`` through :func:`numpy.random.default_rng`;
arrays are ``(H, W)``.
"""

from __future__ import annotations

import numpy as np

from qnav.errors import ArgumentError
from qnav.world.generators.regions import one_region, require_size
from qnav.world.grid import Grid


def corridors(
    width: int,
    height: int,
    seed: int = 0,
    *,
    max_width: int = 3,
    side_rooms: float = 1.0,
) -> Grid:
    """A building of long corridors 1..``max_width`` cells wide, everything else blocked.

    A main corridor crosses most of the map; vertical corridors cross it, further horizontal
    ones branch off those, short stubs end blind, and side rooms (3..8 cells a side) open onto a
    corridor through a one-cell door. ``side_rooms`` scales how many side rooms are tried
    (1.0: one per ~150 cells). The map edge stays blocked.
    """
    if not 1 <= max_width <= 4:
        raise ArgumentError(f"corridors: max_width {max_width} must be in 1..4")
    if not 0.0 <= side_rooms <= 4.0:
        raise ArgumentError(f"corridors: side_rooms {side_rooms} must be in [0, 4]")
    require_size("corridors", width, height, 12, 12)
    rng = np.random.default_rng(seed)
    free = np.zeros((height, width), dtype=bool)

    def wide() -> int:
        return int(rng.integers(1, max_width + 1))

    # The main corridor: rows y0..y0+w0-1, across most of the width.
    w0 = wide()
    y0 = int(rng.integers(height // 4, max(height // 4 + 1, 3 * height // 4 - w0)))
    xa, xb = 1 + int(rng.integers(0, width // 8 + 1)), width - 1 - int(rng.integers(0, width // 8 + 1))
    free[y0 : y0 + w0, xa:xb] = True
    verticals: list[tuple[int, int, int, int]] = []  # (x, width, top, bottom exclusive)
    for _ in range(max(1, round(width / 14)) + int(rng.integers(0, 2))):
        wv = wide()
        xv = int(rng.integers(xa, max(xa + 1, xb - wv)))
        top = int(rng.integers(1, max(2, y0 - 2)))
        # y0 + w0 <= 3/4 of the height, so the corridor can run on below the main one.
        bottom = int(rng.integers(y0 + w0 + 1, height))
        free[top:bottom, xv : xv + wv] = True
        verticals.append((xv, wv, top, bottom))
    for _ in range(max(1, round(height / 14)) + int(rng.integers(0, 2)) - 1):
        xv, wv, top, bottom = verticals[int(rng.integers(len(verticals)))]
        wh = wide()
        yh = int(rng.integers(top, max(top + 1, bottom - wh)))
        left = int(rng.integers(1, xv + 1))
        right = int(rng.integers(xv + wv, width))  # past the vertical: the two cross
        free[yh : yh + wh, left:right] = True
    _stubs(free, (width + height) // 16, rng)
    _side_rooms(free, round(side_rooms * width * height / 150), rng)
    free[0, :] = free[-1, :] = False
    free[:, 0] = free[:, -1] = False
    source = f"corridors({width}x{height}, max_width={max_width}, seed={seed})"
    return one_region(free, "corridors", width, height, seed, source)


_STEPS = ((1, 0), (-1, 0), (0, 1), (0, -1))


def _stubs(free: np.ndarray, count: int, rng: np.random.Generator) -> None:
    """Carve ``count`` one-cell-wide blind corridors (3..10 cells) off free cells (in place)."""
    height, width = free.shape
    cells = np.argwhere(free)
    for _ in range(count):
        y, x = cells[int(rng.integers(len(cells)))]
        dx, dy = _STEPS[int(rng.integers(4))]
        for _ in range(int(rng.integers(3, 11))):
            x, y = x + dx, y + dy
            if not (1 <= x < width - 1 and 1 <= y < height - 1):
                break
            free[y, x] = True


def _side_rooms(free: np.ndarray, tries: int, rng: np.random.Generator) -> None:
    """Try ``tries`` times to add a room behind a one-cell wall of a corridor, with a one-cell
    door, where the room and its walls would touch nothing free (in place)."""
    height, width = free.shape
    # Per direction, the corridor cells whose neighbour that way is blocked: a door can go there
    # (found once, on the corridors alone, so rooms do not sprout rooms).
    edges = []
    for dx, dy in _STEPS:
        ahead = np.zeros_like(free)
        ahead[max(-dy, 0) : height - max(dy, 0), max(-dx, 0) : width - max(dx, 0)] = ~free[
            max(dy, 0) : height - max(-dy, 0), max(dx, 0) : width - max(-dx, 0)
        ]
        edges.append(np.argwhere(free & ahead))
    for _ in range(tries):
        step = int(rng.integers(4))
        dx, dy = _STEPS[step]
        cells = edges[step]
        if len(cells) == 0:
            continue
        y, x = (int(v) for v in cells[int(rng.integers(len(cells)))])
        rw, rh = int(rng.integers(3, 9)), int(rng.integers(3, 9))
        door = (x + dx, y + dy)
        if dx:  # the room lies left or right of the door
            rx = x + 2 * dx if dx > 0 else x - 1 - rw
            ry = y - int(rng.integers(0, rh))
        else:
            ry = y + 2 * dy if dy > 0 else y - 1 - rh
            rx = x - int(rng.integers(0, rw))
        if rx < 1 or ry < 1 or rx + rw > width - 1 or ry + rh > height - 1:
            continue
        if free[ry - 1 : ry + rh + 1, rx - 1 : rx + rw + 1].any():
            continue
        free[ry : ry + rh, rx : rx + rw] = True
        free[door[1], door[0]] = True
