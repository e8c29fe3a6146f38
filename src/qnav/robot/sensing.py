"""What the robot senses of the goal and of the cells around it: pure geometry, no learning.

The goal is seen as a direction and a distance; the map as a 5x5 window around the robot
(:data:`WINDOW_RADIUS` 2), whose 24 cells (the centre left out) are numbered row by row from the
top-left, bit ``i`` of a window mask being cell ``i``. Directions and bearings are degrees,
counter-clockwise positive (rows grow downward on the map, so "up" is positive y here).
"""

from __future__ import annotations

import math

import numba
import numpy as np

# Re-exported: the command line reads the radius without numba.
from qnav.robot.known_modes import WINDOW_RADIUS as WINDOW_RADIUS

WINDOW_CELLS = 24
#: The window's cells in bit order: row ``i`` is the ``(dx, dy)`` of window cell ``i``, int64 ``(24, 2)``.
WINDOW_OFFSETS = np.array(
    [
        (dx, dy)
        for dy in range(-WINDOW_RADIUS, WINDOW_RADIUS + 1)
        for dx in range(-WINDOW_RADIUS, WINDOW_RADIUS + 1)
        if (dx, dy) != (0, 0)
    ],
    dtype=np.int64,
)


@numba.njit(cache=True, nogil=True)
def window_masks(free: np.ndarray) -> np.ndarray:
    """Per cell, the 24 window bits (bit ``i`` = window cell ``i``, 1 when free), ``uint32 (H, W)``."""
    h, w = free.shape
    out = np.zeros((h, w), dtype=np.uint32)
    for y in range(h):
        for x in range(w):
            m = 0
            for i in range(WINDOW_CELLS):
                yy, xx = y + WINDOW_OFFSETS[i, 1], x + WINDOW_OFFSETS[i, 0]
                if 0 <= yy < h and 0 <= xx < w and free[yy, xx]:
                    m |= 1 << i
            out[y, x] = m
    return out


@numba.njit(cache=True, nogil=True, inline="always")
def goal_direction(x: int, y: int, gx: int, gy: int) -> float:
    """Direction from a cell to the goal in the map frame: degrees in [-180, 180], CCW from +x
    (east); 0 at the goal itself."""
    # rows grow downward; turn them so that up is positive
    return math.degrees(math.atan2(y - gy, gx - x))


@numba.njit(cache=True, nogil=True, inline="always")
def relative_bearing(direction: float, heading: int) -> float:
    """The goal ``direction`` (from :func:`goal_direction`) relative to ``heading``: degrees in
    (-180, 180], CCW positive. (At the goal itself the bearing is 0: see :func:`bearing`.)"""
    # direction is in [-180, 180] and the heading in [0, 315]: one correction of 360 wraps it.
    rel = direction - 45.0 * heading
    if rel <= -180.0:
        rel += 360.0
    elif rel > 180.0:
        rel -= 360.0
    return rel


@numba.njit(cache=True, nogil=True, inline="always")
def bearing(x: int, y: int, heading: int, gx: int, gy: int) -> float:
    """Bearing to the goal relative to the heading, degrees in (-180, 180], CCW positive."""
    if x == gx and y == gy:
        return 0.0
    return relative_bearing(goal_direction(x, y, gx, gy), heading)


@numba.njit(cache=True, nogil=True, inline="always")
def goal_distance(x: int, y: int, gx: int, gy: int) -> float:
    """Euclidean distance to the goal in cells."""
    dx = gx - x
    dy = gy - y
    return math.sqrt(dx * dx + dy * dy)
