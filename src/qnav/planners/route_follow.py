"""The two non-learned parts of ``global-local``'s drive (:mod:`qnav.planners.global_local`):
the turn toward a waypoint before the policy drives (:func:`align`, as Nav2's rotation shim)
and the route follower that takes over from a repeated stall (:func:`follow_route`). Both act
only through the SCP shield's allowed actions, so their steps are as legal as the policy's.
"""

from __future__ import annotations

from collections.abc import Sequence

from qnav.learn.scp import allowed_mask
from qnav.planners.learned import Drive
from qnav.robot.actions import Action
from qnav.robot.headings import HEADING_DX, HEADING_DY, Heading
from qnav.robot.motion import Pose, step_raw
from qnav.robot.sensing import bearing
from qnav.world.grid import Cell, Grid

Pose3 = tuple[int, int, int]

#: Actions a recovery may take to reach one route cell: a forward the shield forces past it,
#: two turns back to it, forward.
RECOVERY_ACTIONS_PER_CELL = 4

_ALIGN_TURN = {  # rotation to the heading nearest a bearing (45-degree steps) -> the next turn
    1: Action.LEFT45,
    -1: Action.RIGHT45,
    2: Action.LEFT90,
    -2: Action.RIGHT90,
    3: Action.LEFT90,
    -3: Action.RIGHT90,
    4: Action.REVERSE,
    -4: Action.REVERSE,
}

_TURN_TOWARD = {  # rotation still needed (45-degree steps, CCW positive) -> the recovery's turn
    1: Action.LEFT45,
    -1: Action.RIGHT45,
    2: Action.LEFT90,
    -2: Action.RIGHT90,
    3: Action.LEFT45,  # to 90 degrees off, not 45, where the shield would force forward past it
    -3: Action.RIGHT45,
    4: Action.REVERSE,
}


def align(grid: Grid, pose: Pose3, target: Cell, max_steps: int, corner_cutting: bool = False) -> Drive:
    """Turn in place toward ``target`` (to the heading nearest its bearing) with the turns
    the SCP shield allows, before the policy drives (as Nav2's rotation shim): at most two
    turns, none where the shield already forces ``forward``."""
    x, y, h = pose
    run = Drive(poses=[(x, y, h)], actions=[])
    while len(run.actions) < min(2, max_steps):
        need = round(bearing(x, y, h, target[0], target[1]) / 45.0)
        if need == 0:
            break
        mask = allowed_mask(grid, Pose(x, y, Heading(h)), target, corner_cutting)
        action = _ALIGN_TURN[need]
        if not mask[action]:
            break
        h = (h + int(action.rotation)) % 8
        run.actions.append(int(action))
        run.turns += 1
        run.poses.append((x, y, h))
    return run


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
            need = (_direction(tx - x, ty - y) - h) % 8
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


def _direction(dx: int, dy: int) -> int:
    """The heading (0-7) of the step ``(dx, dy)`` to a neighbouring cell."""
    for h in range(8):
        if HEADING_DX[h] == dx and HEADING_DY[h] == dy:
            return h
    raise ValueError(f"({dx}, {dy}) is not a step to a neighbouring cell")


def pose_text(pose: Pose3) -> str:
    return f"({pose[0]}, {pose[1]}, {Heading(pose[2] % 8).name.lower()})"
