"""The per-cell arrays of one map kept in step with moving obstacles.

The compiled rules (:mod:`qnav.robot.kinematics`, :mod:`qnav.learn.transition`) read a map
through two precomputed arrays from :class:`~qnav.robot.map_arrays.MapSet`: ``moves`` (legal-forward bits per
heading) and ``windows`` (the 24 bits of the 5x5 window). When an obstacle covers or uncovers a
cell, only the cells near it change: the window bit of that cell in the 24 cells around it (the
5x5 neighbourhood) and the move bits of the 3x3 cells around it (a diagonal step also needs both side cells).
:func:`patch_masks` rewrites exactly those, so a step with obstacles costs a few hundred
operations, not a pass over the map; :class:`LiveMaps` holds the arrays and the
:class:`~qnav.world.obstacle_schedule.ObstacleWorld`.
"""

from __future__ import annotations

import numba
import numpy as np

from qnav.errors import ArgumentError
from qnav.robot.headings import N_HEADINGS
from qnav.robot.map_arrays import MapSet, MapView
from qnav.robot.motion import can_advance
from qnav.robot.sensing import WINDOW_RADIUS
from qnav.world.grid import Cell, Grid
from qnav.world.obstacle_schedule import ObstacleSchedule, ObstacleWorld


@numba.njit(cache=True, nogil=True)
def patch_masks(
    free: np.ndarray,
    moves: np.ndarray,
    windows: np.ndarray,
    base: int,
    changed: np.ndarray,
    corner_cutting: bool,
) -> None:
    """Bring ``moves`` and ``windows`` (flat, the map at ``base``) up to date with ``free``
    (``bool (H, W)``) after the cells ``changed`` (flat indices ``y * W + x``) changed.

    Afterwards they equal :func:`~qnav.robot.motion.move_masks` and
    :func:`~qnav.robot.sensing.window_masks` of ``free``, given that they did before.
    """
    h, w = free.shape
    r = WINDOW_RADIUS
    side = 2 * r + 1
    centre = r * side + r
    for c in changed:
        cy = c // w
        cx = c - cy * w
        is_free = free[cy, cx]
        # The window bit of (cx, cy) in every cell around it: offset (cx - x, cy - y).
        for oy in range(-r, r + 1):
            for ox in range(-r, r + 1):
                if ox == 0 and oy == 0:
                    continue
                x = cx - ox
                y = cy - oy
                if x < 0 or y < 0 or x >= w or y >= h:
                    continue
                idx = (oy + r) * side + (ox + r)
                bit = idx if idx < centre else idx - 1
                j = base + y * w + x
                v = np.int64(windows[j])
                if is_free:
                    v |= np.int64(1) << bit
                else:
                    v &= ~(np.int64(1) << bit)
                windows[j] = np.uint32(v)
        # The move bits of the 3x3 cells around it (itself included).
        for y in range(max(0, cy - 1), min(h, cy + 2)):
            for x in range(max(0, cx - 1), min(w, cx + 2)):
                m = 0
                if free[y, x]:
                    for hd in range(N_HEADINGS):
                        if can_advance(free, x, y, hd, corner_cutting):
                            m |= 1 << hd
                moves[base + y * w + x] = np.uint8(m)


def check_fits(schedule: ObstacleSchedule, grid: Grid) -> None:
    """Raise :class:`~qnav.errors.ArgumentError` unless ``schedule`` was made for ``grid`` (the
    same occupancy): the one check of it, made wherever a schedule meets a map."""
    if schedule.map_digest != grid.digest():
        other = " (another occupancy of that name)" if schedule.grid.name == grid.name else ""
        raise ArgumentError(
            f"obstacles: the schedule was made for the map {schedule.grid.name}, not {grid.name}{other}"
        )


class LiveMaps:
    """A one-map :class:`MapSet`'s ``moves`` and ``windows`` under a schedule's obstacles.

    Without a schedule the arrays are the map set's own (nothing is copied and nothing changes).
    With one they are copies, patched to the obstacles at ``t = 0`` and after every
    :meth:`advance`; a schedule made for another map is refused (:func:`check_fits`).
    """

    def __init__(
        self, maps: MapSet, schedule: ObstacleSchedule | None = None, corner_cutting: bool = False
    ) -> None:
        if len(maps) != 1:
            raise ArgumentError(f"LiveMaps takes a map set of one map, got {len(maps)}")
        self.grid = maps.grids[0]
        self.schedule = schedule
        self.corner_cutting = corner_cutting
        self.world: ObstacleWorld | None = None
        if schedule is None:
            self.moves, self.windows = maps.moves, maps.windows
            return
        check_fits(schedule, self.grid)
        self.moves, self.windows = maps.moves.copy(), maps.windows.copy()
        self.world = schedule.world()
        initial = np.flatnonzero(self.world.occupied & self.grid.free).astype(np.int64)
        self._patch(initial)

    @property
    def time(self) -> int:
        """Robot steps since the start (0 without a schedule)."""
        return 0 if self.world is None else self.world.time

    @property
    def view(self) -> MapView:
        """The arrays as they are now, as the compiled rules read them (a view, no copy)."""
        return MapView(self.moves, self.windows, 0, self.grid.width, self.grid.height)

    @property
    def free(self) -> np.ndarray:
        """The map as it is now, ``bool (H, W)``, read-only."""
        return self.grid.free if self.world is None else self.world.free

    def _patch(self, changed: np.ndarray) -> None:
        if changed.size:
            assert self.world is not None
            patch_masks(self.world.free, self.moves, self.windows, 0, changed, self.corner_cutting)

    def advance(self, robot: Cell) -> np.ndarray:
        """One robot step has passed with the robot now on ``robot``: move the obstacles, patch
        the arrays, and return the changed cells (flat indices; empty without a schedule)."""
        if self.world is None:
            return np.zeros(0, dtype=np.int64)
        changed = self.world.step(robot)
        self._patch(changed)
        return changed
