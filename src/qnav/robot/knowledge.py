"""What the robot knows of its map: per cell free, blocked or not yet seen, and its update from one
sensing window.

The known map is an ``int8`` array of shape ``(height, width)``: :data:`FREE` (1), :data:`BLOCKED`
(0) or :data:`UNSEEN` (-1). It starts all unseen (``known="sensed"``: the robot learns the map
through its window as it drives) or as the true map (``known="full"``). Each sensing copies what
the true map shows in the ``(2R+1) x (2R+1)`` window around the robot (``R`` = ``radius``, the
paper's 5x5 window, :data:`~qnav.robot.sensing.WINDOW_RADIUS` 2, by default) into the known map
and lists the cells whose state changed, so an incremental planner (D* Lite) can be told exactly
those. The window does not depend on the heading. The true map may change between sensings
(moving obstacles): the window then overwrites what was known of its cells, both ways.

The update is one compiled function over arrays (:func:`sense_window`), so a compiled drive loop
can take the known map as one more array; :class:`Knowledge` is the small typed object around it.
"""

from __future__ import annotations

import numba
import numpy as np

from qnav.errors import ArgumentError

# Re-exported: the modes and checks live where the command line can read them without numba.
from qnav.robot.known_modes import KNOWN_MODES as KNOWN_MODES
from qnav.robot.known_modes import MAX_SENSE_RADIUS as MAX_SENSE_RADIUS
from qnav.robot.known_modes import WINDOW_RADIUS, check_radius
from qnav.robot.known_modes import check_known as check_known
from qnav.world.grid import Cell, Grid

#: The cell states of a known map.
UNSEEN, BLOCKED, FREE = -1, 0, 1


@numba.njit(cache=True, nogil=True)
def sense_window(
    known: np.ndarray, world_free: np.ndarray, x: int, y: int, radius: int, changed: np.ndarray
) -> int:
    """Copy what the window of ``radius`` around ``(x, y)`` shows of ``world_free`` into ``known``.

    ``known``: ``int8 (H, W)``, updated in place; ``world_free``: ``bool (H, W)``, the true map now;
    ``changed``: ``int64``, room for ``(2 * radius + 1) ** 2`` entries. Cells outside the map are
    left out. Returns ``n``: ``changed[:n]`` holds the flat indices (``y * W + x``) of the cells
    whose state changed, row by row.
    """
    h, w = known.shape
    n = 0
    for yy in range(max(0, y - radius), min(h, y + radius + 1)):
        for xx in range(max(0, x - radius), min(w, x + radius + 1)):
            v = FREE if world_free[yy, xx] else BLOCKED
            if known[yy, xx] != v:
                known[yy, xx] = v
                changed[n] = yy * w + xx
                n += 1
    return n


class Knowledge:
    """The robot's known map and its sensing window.

    Args:
        known: ``int8 (H, W)`` of :data:`UNSEEN`, :data:`BLOCKED` and :data:`FREE` (kept, not
            copied: :meth:`sense` updates it in place).
        radius: the sensing window's radius ``R`` in cells (a ``(2R+1) x (2R+1)`` window).

    Build one with :meth:`unseen`, :meth:`full` or :meth:`for_mode`.
    """

    def __init__(self, known: np.ndarray, radius: int = WINDOW_RADIUS) -> None:
        if not isinstance(known, np.ndarray) or known.dtype != np.int8 or known.ndim != 2:
            raise ArgumentError("a known map must be a 2-D int8 array")
        if known.size and (known.min() < UNSEEN or known.max() > FREE):
            raise ArgumentError("a known map holds only -1 (unseen), 0 (blocked) and 1 (free)")
        self.known = known
        self.radius = check_radius(radius)
        self._changed = np.empty((2 * self.radius + 1) ** 2, dtype=np.int64)

    @classmethod
    def unseen(cls, shape: tuple[int, int], radius: int = WINDOW_RADIUS) -> Knowledge:
        """Nothing known yet: every cell of a ``(height, width)`` map unseen."""
        return cls(np.full(shape, UNSEEN, dtype=np.int8), radius)

    @classmethod
    def full(cls, grid: Grid, radius: int = WINDOW_RADIUS) -> Knowledge:
        """The whole true map known."""
        return cls(grid.free.astype(np.int8), radius)

    @classmethod
    def for_mode(cls, mode: str, grid: Grid, radius: int = WINDOW_RADIUS) -> Knowledge:
        """:meth:`full` for ``"full"``, :meth:`unseen` for ``"sensed"`` (:data:`KNOWN_MODES`)."""
        if check_known(mode) == "full":
            return cls.full(grid, radius)
        return cls.unseen(grid.shape, radius)

    @property
    def shape(self) -> tuple[int, int]:
        """``(height, width)``."""
        return self.known.shape  # type: ignore[return-value]

    def sense(self, world_free: np.ndarray, cell: Cell) -> np.ndarray:
        """Sense the window around ``cell`` on the true map ``world_free`` (``bool (H, W)``).

        Returns the flat indices (``y * width + x``, ``int64``, a new array) of the cells whose
        state changed; empty when the window showed nothing new.
        """
        if world_free.shape != self.known.shape:
            raise ArgumentError(
                f"the true map's shape {world_free.shape} differs from the known map's {self.shape}"
            )
        n = sense_window(self.known, world_free, int(cell[0]), int(cell[1]), self.radius, self._changed)
        return self._changed[:n].copy()

    def passable(self) -> np.ndarray:
        """The freespace assumption: ``bool (H, W)``, True where the cell is free or unseen."""
        return self.known != BLOCKED

    def seen_share(self, world_free: np.ndarray) -> float:
        """The share of the true map's free cells (``world_free``) that have been seen (1.0 for a
        map with no free cell)."""
        total = int(np.count_nonzero(world_free))
        if total == 0:
            return 1.0
        return int(np.count_nonzero((self.known != UNSEEN) & world_free)) / total


def seen_along(world_free: np.ndarray, cells: list[Cell], radius: int = WINDOW_RADIUS) -> float:
    """The share of ``world_free``'s free cells (``bool (H, W)``) that a robot sensing a window of
    ``radius`` at every cell of ``cells`` (its path, start first) saw: what
    :meth:`Knowledge.seen_share` gives after sensing there, for a robot that keeps no known map
    (the reactive learned planners, which see the map only through their window)."""
    knowledge = Knowledge.unseen(world_free.shape, radius)
    for cell in dict.fromkeys(cells):
        knowledge.sense(world_free, cell)
    return knowledge.seen_share(world_free)
