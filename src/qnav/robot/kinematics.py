"""The geometry of one step on a :class:`~qnav.robot.map_arrays.MapView`, compiled: where forward
leads, whether it is blocked, the length moved, the new heading, and the goal's direction and
distance from where the robot ends up. The move rule itself is :mod:`qnav.robot.motion`; this
is its form on the precomputed arrays, which the training loop, the Gymnasium environment and
the learned planners share (:mod:`qnav.learn.transition` adds the state key, the SCP and the
reward on top).
"""

from __future__ import annotations

import numba

from qnav.robot.actions import ACTION_ROTATION, Action
from qnav.robot.headings import HEADING_DX, HEADING_DY, N_HEADINGS, STEP_LENGTH
from qnav.robot.sensing import goal_direction, goal_distance

#: Masks a heading sum back into 0..7 (``N_HEADINGS`` is a power of two).
HEADING_MASK = N_HEADINGS - 1


@numba.njit(cache=True, nogil=True, inline="always")
def ahead_free(view, x: int, y: int, heading: int) -> bool:  # type: ignore[no-untyped-def]
    """True if the robot on ``(x, y)`` facing ``heading`` may move forward on ``view``."""
    return (view.moves[view.base + y * view.width + x] >> heading) & 1 == 1


@numba.njit(cache=True, nogil=True, inline="always")
def step_geometry(  # type: ignore[no-untyped-def]
    view, x: int, y: int, heading: int, action: int, gx: int, gy: int, direction: float, distance: float
):  # -> (x2, y2, heading2, moved, collided, direction2, distance2)
    """Apply ``action`` on ``view`` to a robot whose goal ``(gx, gy)`` lies in ``direction``
    (degrees, :func:`~qnav.robot.sensing.goal_direction`) at ``distance`` cells.

    A blocked forward is a collision: the pose stays. Turns change only the heading; ``stop``
    changes nothing. Returns the new pose, the length moved, the collision flag, and the goal's
    direction and distance from the new cell (carried unchanged when the robot did not move, so
    a turn in place costs no trigonometry).
    """
    ahead = ahead_free(view, x, y, heading)
    forward = action == Action.FORWARD
    advance = forward & ahead
    hit = forward & ~ahead
    xf = x + HEADING_DX[heading]
    yf = y + HEADING_DY[heading]
    # The cell ahead is sensed whatever the action, and the results picked by selects, not
    # branches: the geometry depends only on the pose, so the processor works it out while the
    # action is still being chosen (the training loop is bound by the chain Q values, action,
    # next state, Q values).
    direction_ahead = goal_direction(xf, yf, gx, gy)
    distance_ahead = goal_distance(xf, yf, gx, gy)
    direction2 = direction_ahead if advance else direction
    distance2 = distance_ahead if advance else distance
    x2 = xf if advance else x
    y2 = yf if advance else y
    moved = STEP_LENGTH[heading] if advance else 0.0
    h2 = (heading + ACTION_ROTATION[action]) & HEADING_MASK
    return x2, y2, h2, moved, hit, direction2, distance2
