"""The supplied control policy (SCP, paper Section IV iii).

1. If the cell ahead cannot be entered (blocked, outside, or a diagonal that would cut a
   corner), only rotations are allowed.
2. Else, if the goal lies within 45 degrees of the heading, move forward.
3. Else any of the six moving actions may be chosen (at random, while exploring).

``stop`` is never offered: it is the rule "stop at the goal", not a choice. The same mask is
the run-time shield: no planner in qnav executes a move the SCP does not allow, so none ever
moves into an obstacle. The SCP reads what the robot senses: whether the cell ahead is free
(from its 5x5 window and heading) and the bearing to the goal.
"""

from __future__ import annotations

import numba
import numpy as np

from qnav.robot.actions import N_ACTIONS, Action
from qnav.robot.motion import Pose, can_advance
from qnav.robot.sensing import bearing
from qnav.world.grid import Cell, Grid

FORWARD_ONLY = np.uint8(1 << Action.FORWARD)
ROTATIONS = np.uint8(
    sum(1 << a for a in (Action.LEFT45, Action.RIGHT45, Action.LEFT90, Action.RIGHT90, Action.REVERSE))
)
MOVING = np.uint8(FORWARD_ONLY | ROTATIONS)


@numba.njit(cache=True, nogil=True, inline="always")
def scp_mask(ahead_free: bool, rel_bearing: float) -> np.uint8:
    """The allowed actions as a bit mask (bit ``a`` for :class:`Action` ``a``)."""
    # Selects, not branches: which rule applies changes from step to step.
    toward = FORWARD_ONLY if abs(rel_bearing) <= 45.0 else MOVING
    return toward if ahead_free else ROTATIONS


def allowed_mask(grid: Grid, pose: Pose, goal: Cell, corner_cutting: bool = False) -> np.ndarray:
    """The SCP's action mask for ``pose``: ``int8`` array of shape ``(7,)``, 1 where allowed."""
    ahead = can_advance(grid.free, pose.x, pose.y, int(pose.heading), corner_cutting)
    bits = int(scp_mask(ahead, bearing(pose.x, pose.y, int(pose.heading), goal[0], goal[1])))
    return np.array([(bits >> a) & 1 for a in range(N_ACTIONS)], dtype=np.int8)


def allowed_actions(grid: Grid, pose: Pose, goal: Cell, corner_cutting: bool = False) -> list[Action]:
    """The actions the SCP allows at ``pose`` heading for ``goal``."""
    mask = allowed_mask(grid, pose, goal, corner_cutting)
    return [Action(a) for a in range(N_ACTIONS) if mask[a]]


#: Heading change of the five turns, in 45-degree steps (left45, right45, left90, right90, reverse).
_TURNS = np.array([1, -1, 2, -2, 4], dtype=np.int64)


@numba.njit(cache=True, nogil=True)
def seek_goal(mask: int, rel_bearing: float) -> int:
    """The SCP's own goal-seeking rule, the label source of the ANN-only planner (paper Fig. 2):
    forward when allowed and the goal is within 45 degrees; otherwise the allowed turn that
    leaves the goal closest to straight ahead (ties: the smaller turn, then the left one)."""
    if mask & 1 and abs(rel_bearing) <= 45.0:
        return 0
    best_a, best_err = -1, np.inf
    for i in range(5):
        a = i + 1
        if (mask >> a) & 1:
            err = rel_bearing - 45.0 * _TURNS[i]
            while err > 180.0:
                err -= 360.0
            while err <= -180.0:
                err += 360.0
            if abs(err) < best_err - 1e-9:
                best_a, best_err = a, abs(err)
    if best_a < 0:
        return 0 if mask & 1 else -1
    return best_a
