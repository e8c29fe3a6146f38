"""Seeded open halls: mostly free floor with sparse pillars, warehouse shelves or blocks.

Every obstacle is a rectangle kept at least one cell (diagonals included) from every other
obstacle and from the outer wall, so no obstacle group can wall off a pocket of floor: the free
cells stay one 4-connected region by construction (the final
:func:`~qnav.world.generators.regions.one_region` only confirms it).
"""

from __future__ import annotations

from enum import StrEnum

import numpy as np

from qnav.errors import ArgumentError
from qnav.world.generators.regions import one_region, require_size
from qnav.world.grid import Grid


class HallStyle(StrEnum):
    """What stands in a hall."""

    PILLARS = "pillars"  # a jittered lattice of 1x1 or 2x2 pillars
    SHELVES = "shelves"  # rows of long shelves with aisles, filling a storage zone
    BLOCKS = "blocks"  # scattered boxes of 1..4 cells a side


HALL_STYLES = tuple(s.value for s in HallStyle)
#: Obstacle shares a hall may be asked for: beyond about 0.3 the one-cell gaps run out.
DENSITY_RANGE = (0.0, 0.3)
#: The default density is drawn from the seed in this range.
DEFAULT_DENSITY = (0.05, 0.15)


class _Floor:
    """The hall's obstacle mask ``(H, W)`` and the placing rule (a one-cell gap all round)."""

    def __init__(self, width: int, height: int, border: bool) -> None:
        self.blocked = np.zeros((height, width), dtype=bool)
        self.b = 1 if border else 0
        if border:
            self.blocked[0, :] = self.blocked[-1, :] = True
            self.blocked[:, 0] = self.blocked[:, -1] = True
        self.placed = 0

    def place(self, x: int, y: int, w: int, h: int) -> bool:
        """Block the rectangle if it and its one-cell ring lie on free floor inside the walls."""
        height, width = self.blocked.shape
        lo = self.b + 1  # a gap from the wall, or from the map's edge, which blocks too
        if x < lo or y < lo or x + w > width - lo or y + h > height - lo:
            return False
        if self.blocked[y - 1 : y + h + 1, x - 1 : x + w + 1].any():
            return False
        self.blocked[y : y + h, x : x + w] = True
        self.placed += w * h
        return True


def hall(
    width: int,
    height: int,
    seed: int = 0,
    *,
    density: float | None = None,
    style: str | None = None,
    border: bool = True,
) -> Grid:
    """An open hall whose floor (inside the outer wall) is a ``density`` share obstacles
    (default drawn from the seed in 0.05..0.15) of one :class:`HallStyle` (default drawn too)."""
    require_size("hall", width, height, 8, 8)
    rng = np.random.default_rng(seed)
    if density is None:
        density = float(rng.uniform(*DEFAULT_DENSITY))
    if not DENSITY_RANGE[0] <= density <= DENSITY_RANGE[1]:
        raise ArgumentError(f"hall: density {density} must be in [{DENSITY_RANGE[0]}, {DENSITY_RANGE[1]}]")
    if style is None:
        style = HALL_STYLES[int(rng.integers(len(HALL_STYLES)))]
    if style not in HALL_STYLES:
        raise ArgumentError(f"hall: style {style!r} is not one of {', '.join(HALL_STYLES)}")
    floor = _Floor(width, height, border)
    b = floor.b
    target = density * (width - 2 * b) * (height - 2 * b)
    if target > 0:
        {"pillars": _pillars, "shelves": _shelves, "blocks": _blocks}[style](floor, target, rng)
    source = f"hall({width}x{height}, density={density:.3f}, style={style}, seed={seed})"
    return one_region(~floor.blocked, "hall", width, height, seed, source)


def _pillars(floor: _Floor, target: float, rng: np.random.Generator) -> None:
    """A lattice whose spacing gives about ``target`` pillar cells, each pillar jittered."""
    height, width = floor.blocked.shape
    size = int(rng.integers(1, 3))
    area = (width - 2 * floor.b) * (height - 2 * floor.b)
    pitch = max(size + 2, round(size / np.sqrt(target / area)))
    slack = max(0, (pitch - size - 1) // 2)
    ox, oy = (int(rng.integers(0, pitch)) for _ in range(2))
    for y in range(floor.b + 1 + oy % pitch, height, pitch):
        for x in range(floor.b + 1 + ox % pitch, width, pitch):
            if floor.placed >= target:
                return
            jx, jy = (int(rng.integers(-slack, slack + 1)) for _ in range(2))
            floor.place(x + jx, y + jy, size, size)


def _shelves(floor: _Floor, target: float, rng: np.random.Generator) -> None:
    """Rows of shelves with cross gaps, the aisles as wide as the density asks (2..10 cells),
    laid from one side; where even 10-cell aisles would overshoot ``target``, the shelves stop
    there and the rest of the hall stays open (a storage zone and a free floor)."""
    height, width = floor.blocked.shape
    across = bool(rng.integers(2))  # shelves run along x (rows) or along y (columns)
    thick, length, gap = int(rng.integers(1, 3)), int(rng.integers(5, 13)), int(rng.integers(2, 4))
    area = (width - 2 * floor.b) * (height - 2 * floor.b)
    # A row pitch of thick + aisle covers thick / pitch of the floor, times length / (length + gap).
    aisle = round(thick * length / (length + gap) / (target / area) - thick)
    aisle = min(10, max(2, aisle + int(rng.integers(-1, 2))))
    long_side, short_side = (width, height) if across else (height, width)
    rows = list(range(floor.b + 1, short_side - thick, thick + aisle))
    cols = list(range(floor.b + 1, long_side - 2, length + gap))
    if rng.integers(2):
        rows.reverse()
    for r in rows:
        for c in cols:
            if floor.placed >= target:
                return
            run = min(length, long_side - floor.b - 1 - c)
            if across:
                floor.place(c, r, run, thick)
            else:
                floor.place(r, c, thick, run)


def _blocks(floor: _Floor, target: float, rng: np.random.Generator) -> None:
    """Boxes 1..4 cells a side at random places until ``target`` cells (or too many misses)."""
    height, width = floor.blocked.shape
    misses = 0
    while floor.placed < target and misses < 200:
        w, h = int(rng.integers(1, 5)), int(rng.integers(1, 5))
        x, y = int(rng.integers(0, width - w + 1)), int(rng.integers(0, height - h + 1))
        misses = 0 if floor.place(x, y, w, h) else misses + 1
