"""The seven actions of the paper (Section I): move forward, four turns, reverse, stop."""

from __future__ import annotations

from enum import IntEnum

import numpy as np


class Action(IntEnum):
    """What the robot can do in one step. Turns change only the heading."""

    FORWARD = 0
    LEFT45 = 1
    RIGHT45 = 2
    LEFT90 = 3
    RIGHT90 = 4
    REVERSE = 5
    STOP = 6

    @property
    def rotation(self) -> int:
        """Heading change in 45-degree steps, counter-clockwise positive (0 for forward and stop)."""
        return int(ACTION_ROTATION[self])

    @property
    def is_turn(self) -> bool:
        """True for the four turns and reverse."""
        return self.rotation != 0


N_ACTIONS = 7

#: Heading change of each action in 45-degree steps (CCW positive), indexable by compiled code.
ACTION_ROTATION = np.array([0, 1, -1, 2, -2, 4, 0], dtype=np.int64)
