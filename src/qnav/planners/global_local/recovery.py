"""The two non-learned parts of ``global-local``'s drive (:mod:`qnav.planners.global_local`):
the turn toward a waypoint before the policy drives (:func:`align_turns`, compiled, as Nav2's
rotation shim) and the route follower that takes over from a repeated stall
(:func:`follow_route`, Python: it runs only on a recovery). Both act only through the SCP
shield's allowed actions, so their steps are as legal as the policy's.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numba
import numpy as np

from qnav.learn.scp import allowed_mask, scp_mask
from qnav.planners.learned import Drive
from qnav.robot.actions import ACTION_ROTATION, Action
from qnav.robot.headings import Heading, heading_towards
from qnav.robot.kinematics import ahead_free
from qnav.robot.motion import Pose, step_raw
from qnav.robot.sensing import bearing
from qnav.world.grid import Cell, Grid

Pose3 = tuple[int, int, int]

#: Actions a recovery may take to reach one route cell: a forward the shield forces past it,
#: two turns back to it, forward.
RECOVERY_ACTIONS_PER_CELL = 4

#: Rotation to the heading nearest a waypoint's bearing (45-degree steps, CCW positive, index
#: + 4) -> the turn first: the nearest turn toward it (90 degrees for 135, reverse for 180).
ALIGN_TURN = np.array(
    [
        Action.REVERSE,
        Action.RIGHT90,
        Action.RIGHT90,
        Action.RIGHT45,
        -1,
        Action.LEFT45,
        Action.LEFT90,
        Action.LEFT90,
        Action.REVERSE,
    ],
    dtype=np.int64,
)

_TURN_TOWARD = {  # rotation still needed (45-degree steps, CCW positive) -> the recovery's turn
    1: Action.LEFT45,
    -1: Action.RIGHT45,
    2: Action.LEFT90,
    -2: Action.RIGHT90,
    3: Action.LEFT45,  # to 90 degrees off, not 45, where the shield would force forward past it
    -3: Action.RIGHT45,
    4: Action.REVERSE,
}


@numba.njit(cache=True, nogil=True, inline="always")
def _round_half_even(v: float) -> np.int64:
    """Python's ``round`` of a float (ties to even)."""
    r = math.floor(v)
    d = v - r
    if d > 0.5 or (d == 0.5 and r % 2 != 0):
        r += 1
    return np.int64(r)


@numba.njit(cache=True, nogil=True)
def align_turns(view, x, y, h, tx, ty, most, poses, actions, used):  # type: ignore[no-untyped-def]
    """Turn in place toward ``(tx, ty)`` (to the heading nearest its bearing) with the turns the
    SCP shield allows, before the policy drives: at most ``min(2, most)`` turns, none where the
    shield already forces ``forward``. Writes each turn at ``actions[used]`` and its pose at
    ``poses[used + 1]``; returns the new heading and the turns."""
    n = 0
    while n < min(2, most):
        rel = bearing(x, y, h, tx, ty)
        need = _round_half_even(rel / 45.0)
        if need == 0:
            break
        mask = np.int64(scp_mask(ahead_free(view, x, y, h), rel))
        action = ALIGN_TURN[need + 4]
        if (mask >> action) & 1 == 0:
            break
        h = (h + ACTION_ROTATION[action]) % 8
        actions[used + n] = action
        poses[used + n + 1, 0] = x
        poses[used + n + 1, 1] = y
        poses[used + n + 1, 2] = h
        n += 1
    return h, n


def follow_route(
    grid: Grid, pose: Pose3, cells: Sequence[Cell], max_steps: int, corner_cutting: bool = False
) -> Drive:
    """The recovery: from ``pose`` on ``cells[0]``, along the route ``cells`` to its last
    cell, with the actions the SCP shield allows toward the next route cell (see
    :mod:`qnav.planners.global_local`); at most :data:`RECOVERY_ACTIONS_PER_CELL` actions
    per cell, else ``stuck``."""
    x, y, h = pose
    run = Drive(poses=[(x, y, h)], actions=[])
    if (x, y) != tuple(cells[0]):
        raise RuntimeError(f"the recovery must start on its route, not at {(x, y)}")
    for tx, ty in cells[1:]:
        used = 0
        while (x, y) != (tx, ty):
            if len(run.actions) >= max_steps:
                run.reason = f"step budget: {max_steps} steps without reaching the goal"
                return run
            if used >= RECOVERY_ACTIONS_PER_CELL or max(abs(tx - x), abs(ty - y)) != 1:
                run.reason = (
                    f"stuck: the route follower could not reach {(tx, ty)} from {pose_text((x, y, h))}"
                )
                return run
            mask = allowed_mask(grid, Pose(x, y, Heading(h)), (tx, ty), corner_cutting)
            need = (int(heading_towards(tx - x, ty - y)) - h) % 8
            need = need - 8 if need > 4 else need  # -3..4
            # Facing the cell, or 45 degrees off it with the cell ahead free: forward is all
            # the shield allows (and, 45 degrees off, leaves the route cell beside the robot).
            forced = abs(need) == 1 and mask[Action.FORWARD]
            action = Action.FORWARD if need == 0 or forced else _TURN_TOWARD[need]
            if not mask[action]:
                run.reason = f"stuck: the shield refuses {action.name.lower()} at {pose_text((x, y, h))}"
                return run
            x, y, h, moved, hit = step_raw(grid.free, x, y, h, int(action), corner_cutting)
            if hit:  # the shield's promise; a failure here is a bug in qnav, not bad input
                raise RuntimeError(f"the SCP shield let a collision through at {(x, y, h)}")
            x, y, h = int(x), int(y), int(h)
            run.actions.append(int(action))
            run.length += float(moved)
            run.turns += action != Action.FORWARD
            run.poses.append((x, y, h))
            used += 1
    return run


def pose_text(pose: Pose3) -> str:
    """``(x, y, heading)`` with the heading's name, for reasons."""
    return f"({pose[0]}, {pose[1]}, {Heading(pose[2] % 8).name.lower()})"
