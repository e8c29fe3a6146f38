"""Where ``global-local`` puts its next waypoint on the A* route: at most ``spacing`` route cells
on, and, with the ``sight`` rule (the default), no farther than the robot can see.

The hybrid policy under the SCP shield drives a straight line well (the shield forces
``forward`` while the waypoint is within 45 degrees of the heading, which is an octile-shortest
staircase), and a wall between it and the waypoint badly (it heads into the wall, turns, loops).
So the next waypoint is the farthest route cell within ``spacing`` to which the straight segment
from the robot's cell stays in free cells (:func:`visible`): in open space the full spacing, in a
corridor round a corner the cell before the corner. The ``fixed`` rule is every ``spacing``-th
cell whatever lies between (how the planner first worked), the ``clearance`` rule spaces the
waypoints by the distance to the nearest wall (``min(spacing, max(1, clearance))``, the cell's
Euclidean distance transform). docs/measurements.md (global-local) compares them. The rule
is compiled (:func:`next_waypoint`): the plan's loop (:mod:`.kernel`) calls it every leg.
"""

from __future__ import annotations

from enum import IntEnum

import numba
import numpy as np
from scipy import ndimage

# Re-exported: the rule's names live with the settings, which the command line reads without numba.
from qnav.planners.global_local.settings import WaypointRule as WaypointRule
from qnav.world.grid import Cell


class WaypointCode(IntEnum):
    """The waypoint rules as compiled code reads them (:class:`WaypointRule` by name)."""

    SIGHT = 0
    FIXED = 1
    CLEARANCE = 2


_FIXED, _CLEARANCE = int(WaypointCode.FIXED), int(WaypointCode.CLEARANCE)


@numba.njit(cache=True, nogil=True)
def visible_xy(free: np.ndarray, ax: int, ay: int, bx: int, by: int) -> bool:
    """Whether the straight segment between the centres of cells ``(ax, ay)`` and ``(bx, by)``
    crosses free cells of ``free`` (``[y, x]``, True = free) only: a supercover walk, and
    through a cell corner both cells beside it must be free (the robot may not cut a corner)."""
    x, y = ax, ay
    dx, dy = abs(bx - x), abs(by - y)
    sx = 1 if bx > x else -1
    sy = 1 if by > y else -1
    error = dx - dy
    left = dx + dy
    dx, dy = 2 * dx, 2 * dy
    while left > 0:
        if error > 0:
            x += sx
            error -= dy
            left -= 1
        elif error < 0:
            y += sy
            error += dx
            left -= 1
        else:  # through a corner: both cells beside it
            if not (free[y + sy, x] and free[y, x + sx]):
                return False
            x += sx
            y += sy
            error += dx - dy
            left -= 2
        if not free[y, x]:
            return False
    return True


def visible(free: np.ndarray, a: Cell, b: Cell) -> bool:
    """:func:`visible_xy` of the cells ``a`` and ``b`` (``(x, y)``)."""
    return bool(visible_xy(free, int(a[0]), int(a[1]), int(b[0]), int(b[1])))


def clearance(free: np.ndarray) -> np.ndarray:
    """Every cell's Euclidean distance (cells) to the nearest blocked cell or the map's edge,
    shape of ``free`` (0 on blocked cells)."""
    return ndimage.distance_transform_edt(np.pad(free, 1, constant_values=False))[1:-1, 1:-1]


@numba.njit(cache=True, nogil=True)
def next_waypoint(rule, route, at, spacing, free, room):  # type: ignore[no-untyped-def]
    """The route index (``route`` int64 ``(n, 2)``) of the next waypoint for a robot on
    ``route[at]`` (``at`` < last) by the :class:`WaypointCode` ``rule``: at most ``spacing``
    cells on, never past the route's end; ``free`` is the map's free cells ``[y, x]``, ``room``
    their :func:`clearance` (read by the ``clearance`` rule only)."""
    last = route.shape[0] - 1
    far = min(at + spacing, last)
    if rule == _FIXED or far == at + 1:
        return far
    x, y = route[at, 0], route[at, 1]
    if rule == _CLEARANCE:
        return min(at + max(1, min(spacing, np.int64(room[y, x]))), last)
    for j in range(far, at + 1, -1):
        if visible_xy(free, x, y, route[j, 0], route[j, 1]):
            return j
    return at + 1
