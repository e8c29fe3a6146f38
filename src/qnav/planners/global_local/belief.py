"""What ``global-local`` among moving obstacles believes of the static map
(:mod:`.walking`), and the routes it plans on that belief.

Known in full, the belief is the map. Sensed, every cell is free until the window showed it,
then free once it was ever seen free, else a wall; a wall seen only on sightings less than
``confirm`` steps apart is *doubtful* (an obstacle standing there may have been one), and a
route search that finds no way tries again with the doubtful walls out of sight taken for free.
When even that finds none, the way on what it believes (obstacles sensed now not avoided) tries
once more with every wall out of sight taken for free: a walker that stood still in the window
for longer than ``confirm`` steps is believed a wall until the robot looks again, and a robot
waiting where it cannot see the cell would wait for ever.
"""

from __future__ import annotations

import numpy as np

from qnav.planners.astar import AStar
from qnav.robot.sensing import WINDOW_RADIUS
from qnav.world.grid import Cell, Grid


class Belief:
    """What the robot believes of the static map, and the obstacles its window shows now.

    ``static`` bool ``(H, W)``: free in the belief (full: the map; sensed: unseen, or ever seen
    free); ``blocked_now``: cells the window shows blocked now that ``static`` says are free
    (moving obstacles), reset at every :meth:`sense`."""

    def __init__(self, grid: Grid, known: str, corner_cutting: bool, confirm: int = 8) -> None:
        self.full = known == "full"
        self.corner_cutting = corner_cutting
        self.confirm = int(confirm)
        self.time = 0
        # Sensed: when a cell never seen free was first and last seen blocked (-1: never).
        self._first = np.full(grid.shape, -1, dtype=np.int64)
        self._last = np.full(grid.shape, -1, dtype=np.int64)
        self.static = grid.free.copy() if self.full else np.ones(grid.shape, dtype=np.bool_)
        self._seen = np.zeros(grid.shape, dtype=np.bool_)
        self._ever_free = np.zeros(grid.shape, dtype=np.bool_)
        self.blocked_now = np.zeros(grid.shape, dtype=np.bool_)
        self._window: tuple[slice, slice] = (slice(0, 0), slice(0, 0))

    def sense(self, world_free: np.ndarray, cell: Cell) -> bool:
        """Sense the window around ``cell`` in ``world_free`` (the live map now); whether the
        belief gained a wall."""
        r, (x, y) = WINDOW_RADIUS, cell
        h, w = world_free.shape
        self.blocked_now[self._window] = False
        sl = (slice(max(0, y - r), min(h, y + r + 1)), slice(max(0, x - r), min(w, x + r + 1)))
        self._window = sl
        now = world_free[sl]
        walled = False
        if not self.full:
            self._ever_free[sl] |= now
            self._seen[sl] = True
            static = self._ever_free[sl] | ~self._seen[sl]
            walled = bool((self.static[sl] & ~static).any())
            self.static[sl] = static
            wall = ~static & ~now
            first = self._first[sl]
            first[wall & (first < 0)] = self.time
            self._last[sl][wall] = self.time
        self.blocked_now[sl] = self.static[sl] & ~now
        self.time += 1
        return walled

    def _doubtful(self) -> np.ndarray:
        """Cells outside the window taken for walls (seen blocked, never free) on sightings
        less than ``confirm`` steps apart: an obstacle standing there may have been one."""
        out = (self._first >= 0) & (self._last - self._first < self.confirm)
        out[self._window] = False
        return out

    def route(self, start: Cell, goal: Cell, avoid: bool) -> np.ndarray | None:
        """A* on the belief from ``start`` to ``goal`` (int64 ``(n, 2)``), round the obstacles
        sensed now with ``avoid``; ``None``: no way."""
        free = self.static & ~self.blocked_now if avoid else self.static.copy()
        free[start[1], start[0]] = True  # the robot's own cell
        # Sensed, when no way is found: the doubtful walls may have walked off; then, for the way
        # on what it believes (not round what it senses now), any wall out of sight may have.
        relaxed = [] if self.full else [self._doubtful] + ([] if avoid else [self._out_of_sight])
        for more in [None, *relaxed]:
            if more is not None:
                free |= more()
            plan = AStar(Grid(free.copy(), name="belief"), 8, self.corner_cutting).plan(start, goal)
            if plan.success:
                return np.array(plan.path, dtype=np.int64).reshape(-1, 2)
        return None

    def _out_of_sight(self) -> np.ndarray:
        """Every cell outside the window believed a wall (seen blocked, never seen free)."""
        out = ~self.static
        out[self._window] = False
        return out
