"""The Python implementation of ``global-local``'s waypoint loop, as it was before the loop
was compiled (:mod:`qnav.planners.global_local.kernel`): the tests' reference, with its own
Python versions of the compiled rules (:func:`next_waypoint`, :func:`align`,
:func:`leg_stall_budget`, :func:`to_go`). It drives every leg through its hooks ``drive`` (the
planner's ``local.drive``), ``turn`` (:func:`align`) and ``follow``, so a test can watch each leg (``Spy`` in
test_global_local.py), and the compiled planner must give the very same result."""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from qnav.learn.scp import allowed_mask
from qnav.planners.global_local import (
    STEPS_PER_ROUTE_CELL,
    GlobalLocalPlanner,
    GlobalLocalResult,
    WaypointRule,
)
from qnav.planners.global_local.kernel import leg_cap
from qnav.planners.global_local.recovery import Pose3, follow_route, pose_text
from qnav.planners.global_local.waypoints import visible
from qnav.planners.learned import Drive, check_query
from qnav.planners.result import Decisions
from qnav.robot.actions import Action
from qnav.robot.headings import Heading
from qnav.robot.motion import DIAGONAL_COST, Pose
from qnav.robot.sensing import bearing
from qnav.world.grid import Cell, Grid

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


def to_go(route: Sequence[Cell]) -> list[float]:
    """The length of ``route`` left from each of its cells (exact A* distances to its end)."""
    left = [0.0] * len(route)
    for i in range(len(route) - 2, -1, -1):
        (x0, y0), (x1, y1) = route[i], route[i + 1]
        left[i] = left[i + 1] + (DIAGONAL_COST if x0 != x1 and y0 != y1 else 1.0)
    return left


def next_waypoint(
    rule: WaypointRule,
    route: Sequence[Cell],
    at: int,
    spacing: int,
    free: np.ndarray,
    room: np.ndarray | None = None,
) -> int:
    """The route index of the next waypoint for a robot on ``route[at]`` (``at`` < last): at
    most ``spacing`` cells on, never past the route's end; ``room`` is the clearance of
    ``free`` (the ``clearance`` rule only)."""
    last = len(route) - 1
    far = min(at + spacing, last)
    if rule is WaypointRule.FIXED or far == at + 1:
        return far
    if rule is WaypointRule.CLEARANCE:
        assert room is not None
        x, y = route[at]
        return min(at + max(1, min(spacing, int(room[y, x]))), last)
    here = route[at]
    for j in range(far, at + 1, -1):
        if visible(free, here, route[j]):
            return j
    return at + 1


def align(grid: Grid, pose: Pose3, target: Cell, max_steps: int, corner_cutting: bool = False) -> Drive:
    """Turn in place toward ``target`` (to the heading nearest its bearing) with the turns
    the SCP shield allows, before the policy drives: at most two turns, none where the shield
    already forces ``forward``."""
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


def leg_stall_budget(planner: GlobalLocalPlanner, spacing: int, cells: int) -> int:
    """The stall budget of a leg of ``cells`` route cells at the current ``spacing``."""
    return planner.stall_budget if planner.stall_budget is not None else min(spacing, cells) + 4


class PythonLoop:
    """``planner``'s plan by the Python loop (every setting and hook read from ``planner``)."""

    def __init__(self, planner: GlobalLocalPlanner) -> None:
        self._planner = planner
        self.drive = planner.local.drive

    def turn(self, grid: Grid, pose: Pose3, target: Cell, max_steps: int) -> Drive:
        return align(grid, pose, target, max_steps, self._planner.corner_cutting)

    def follow(self, grid: Grid, pose: Pose3, cells: Sequence[Cell], max_steps: int) -> Drive:
        return follow_route(grid, pose, cells, max_steps, self._planner.corner_cutting)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._planner, name)

    def plan(
        self,
        grid: Grid,
        start: Cell,
        goal: Cell,
        heading: int | Heading = Heading.EAST,
        max_steps: int | None = None,
    ) -> GlobalLocalResult:
        """Drive from ``start`` (facing ``heading``) to ``goal`` along A*'s waypoints."""
        t0 = time.perf_counter()
        start, goal, budget = check_query(grid, start, goal, self.steps_per_side, max_steps)
        astar, room = self.route_search(grid)
        found = astar.plan(start, goal)
        pose = (start[0], start[1], int(heading) % 8)
        out = GlobalLocalResult(
            self.name,
            False,
            [start],
            poses=[pose],
            expansions=found.expansions,
            route=found.path,
            decisions=Decisions(route=0),
            resolution=grid.resolution,
        )
        if not found.success:
            out.reason = found.reason
            return _finish(out, t0)
        if max_steps is None:
            budget = max(budget, math.ceil(STEPS_PER_ROUTE_CELL * found.length))
        free = grid.free
        route, left = found.path, to_go(found.path)
        at = 0  # the robot stands on route[at] at the start of every leg
        spacing = self.spacing  # the current spacing: halved on a stall, k again past it
        stalled_at = math.inf  # the least distance to go of a waypoint it stalled on
        best = left[0]  # the least A* distance to the goal the robot has stood at
        since = 0  # replans since the robot last got nearer the goal than ``best``
        failed: dict[tuple[Pose3, Cell], tuple[float, str]] = {}  # (pose, waypoint): budget, reason
        length = 0.0
        while (pose[0], pose[1]) != goal:
            i = next_waypoint(self.waypoints, route, at, spacing, free, room)
            target = route[i]
            stall_budget = leg_stall_budget(self._planner, spacing, i - at)
            leg_start = pose  # a failed drive is remembered by where its leg began
            before = failed.get((pose, target))
            repeat = before is not None and stall_budget <= before[0]  # it would fail again
            if repeat and not self.recover:
                out.reason = (
                    f"stuck: the drive from {pose_text(pose)} toward waypoint {target} failed "
                    f"before and would fail the same way ({before[1]})"
                )
                break
            out.waypoints.append(target)
            budget_left = budget - len(out.actions)
            if repeat:
                out.recoveries += 1
                out.recovery_cells.append((pose[0], pose[1]))
                leg = self.follow(grid, pose, route[at : i + 1], budget_left)
                out.recovery_steps += len(leg.actions)
                leg.decisions = Decisions(route=len(leg.actions))
            else:
                if self.align:
                    turn = self.turn(grid, pose, target, budget_left)
                    if turn.actions:
                        out.aligned_steps += len(turn.actions)
                        turn.decisions = Decisions(route=len(turn.actions))
                        self._add(out, turn)
                        pose, budget_left = turn.poses[-1], budget_left - len(turn.actions)
                # A leg takes at most leg_cap steps; one that reaches it failed (as a loop does).
                most = min(budget_left, leg_cap(self.spacing))
                leg = self.drive(grid, pose, target, most, stall_budget, shortest=self.shortest)
            self._add(out, leg)
            length += leg.length
            pose = leg.poses[-1]
            if (pose[0], pose[1]) == goal:  # there, even if it stalled there on its way on
                break
            if leg.arrived:
                at = i
                if left[i] < best - 1e-6:
                    best, since = left[i], 0
                if stalled_at < math.inf and left[i] < stalled_at - 1e-6:  # past the hard stretch
                    stalled_at, spacing = math.inf, self.spacing
                continue
            capped = leg.reason.startswith("step budget") and not repeat and most < budget_left
            if leg.reason.startswith(("step budget", "stuck")) and not capped:
                out.reason = (
                    f"step budget: {budget} steps without reaching the goal"
                    if leg.reason.startswith("step budget")
                    else leg.reason
                )
                break
            failed[(leg_start, target)] = (
                # A loop ends the drive whatever its stall budget, so any budget would repeat it.
                stall_budget if leg.reason.startswith("stall") else math.inf,
                leg.reason,
            )
            if since >= self.max_replans:  # stalled or looped, and no replans left
                out.reason = (
                    f"replans: stalled again after {since} replans in a row without progress, "
                    f"the limit ({leg.reason})"
                    if self.max_replans
                    else f"replans: stalled, and replanning is off (max_replans 0) ({leg.reason})"
                )
                break
            out.replans += 1
            since += 1
            stalled_at = min(stalled_at, left[i])
            here = (pose[0], pose[1])
            out.replan_cells.append(here)
            # A local repair: A* back to the route ``spacing`` cells past the stalled waypoint,
            # then the rest of the route (its tail is still A*-shortest to the goal). Joined:
            # the robot moved by legal steps only.
            spacing = max(1, min(spacing, i - at) // 2)
            on = _index(route, here, at, i)
            if on is not None:  # still on the route (it turned, or went back): no search needed
                at = on
            else:
                join = min(i + self.spacing, len(route) - 1)
                fresh = astar.plan(here, route[join])
                out.expansions += fresh.expansions
                tail = left[join]
                left = [d + tail for d in to_go(fresh.path)] + left[join + 1 :]
                route, at = [*fresh.path, *route[join + 1 :]], 0
            if left[0] < best - 1e-6:  # the stalled drive still brought it nearer
                best, since = left[0], 0
        out.success = not out.reason
        if out.success:
            out.length = length
            out.actions.append(int(Action.STOP))
        out.steps = len(out.actions) - out.success
        return _finish(out, t0)

    @staticmethod
    def _add(out: GlobalLocalResult, leg: Drive) -> None:
        """Append ``leg``'s steps to the run (its length is summed by the caller)."""
        out.poses.extend(leg.poses[1:])
        out.path.extend(leg.cells()[1:])
        out.actions.extend(leg.actions)
        out.turns += leg.turns
        out.fallbacks += leg.fallbacks
        out.loops += leg.loops
        out.decisions = (out.decisions or Decisions(route=0)) + leg.decisions


def _finish(out: GlobalLocalResult, t0: float) -> GlobalLocalResult:
    out.seconds = time.perf_counter() - t0
    return out


def _index(route: list[Cell], cell: Cell, first: int, last: int) -> int | None:
    """The index of ``cell`` in ``route[first : last + 1]`` (the last such), else ``None``."""
    for j in range(last, first - 1, -1):
        if route[j] == cell:
            return j
    return None
