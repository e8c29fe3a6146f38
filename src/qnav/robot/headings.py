"""The robot's 8 headings, 45 degrees apart.

Headings count counter-clockwise as seen on a map drawn with row 0 at the top (north up):
0 is east (+x), 2 is north (-y, up the screen), 4 west, 6 south. So a left turn adds to the
heading and a right turn subtracts, as on a compass rose read anticlockwise.
"""

from __future__ import annotations

import math
from enum import IntEnum

import numpy as np


class Heading(IntEnum):
    """One of 8 compass headings; the value times 45 is the angle in degrees from east, CCW."""

    EAST = 0
    NORTHEAST = 1
    NORTH = 2
    NORTHWEST = 3
    WEST = 4
    SOUTHWEST = 5
    SOUTH = 6
    SOUTHEAST = 7

    @property
    def dx(self) -> int:
        """Column change of one step forward."""
        return int(HEADING_DX[self])

    @property
    def dy(self) -> int:
        """Row change of one step forward (+1 is down the screen)."""
        return int(HEADING_DY[self])

    @property
    def degrees(self) -> int:
        """Angle from east, counter-clockwise, in degrees."""
        return int(self) * 45

    @property
    def is_diagonal(self) -> bool:
        """True for the four diagonal headings."""
        return bool(int(self) & 1)


N_HEADINGS = 8

#: Column and row steps per heading, as arrays the compiled code can index: the move rule's one
#: encoding of the 8 steps (A*'s and Dijkstra's move lists are these, reordered).
HEADING_DX = np.array([1, 1, 0, -1, -1, -1, 0, 1], dtype=np.int64)
HEADING_DY = np.array([0, -1, -1, -1, 0, 1, 1, 1], dtype=np.int64)
#: The length of a diagonal step, cells (a straight one is 1): sqrt(2), the one definition.
DIAGONAL_COST = math.sqrt(2.0)
#: Length of a forward step by heading (1 straight, sqrt 2 diagonal), cells.
STEP_LENGTH = np.where((HEADING_DX == 0) | (HEADING_DY == 0), 1.0, DIAGONAL_COST)


def heading_towards(dx: int, dy: int) -> Heading:
    """The heading of a unit step ``(dx, dy)`` with each of ``dx, dy`` in {-1, 0, 1}, not both 0."""
    for h in range(N_HEADINGS):
        if HEADING_DX[h] == dx and HEADING_DY[h] == dy:
            return Heading(h)
    raise ValueError(f"({dx},{dy}) is not a unit grid step")
