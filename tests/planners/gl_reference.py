"""The Python implementation of ``global-local``'s waypoint loop, as it was before the loop
was compiled (:mod:`qnav.planners.gl_loop`): the tests' reference. It drives every leg through
the planner's own ``local.drive``, ``_align`` and ``_follow``, so a test can watch each leg
(``Spy`` in test_global_local.py), and the compiled planner must give the very same result."""

from __future__ import annotations

import math
import time
from typing import Any

from qnav.planners.gl_loop import LEG_SLACK
from qnav.planners.global_local import (
    STEPS_PER_ROUTE_CELL,
    GlobalLocalPlanner,
    GlobalLocalResult,
    _to_go,
)
from qnav.planners.learned import Drive, check_query
from qnav.planners.result import Decisions
from qnav.planners.route_follow import Pose3, pose_text
from qnav.planners.waypoints import next_waypoint
from qnav.robot.actions import Action
from qnav.robot.headings import Heading
from qnav.world.grid import Cell, Grid


class PythonLoop:
    """``planner``'s plan by the Python loop (every setting and hook read from ``planner``)."""

    def __init__(self, planner: GlobalLocalPlanner) -> None:
        self._planner = planner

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
        astar, room = self._search(grid)
        found = astar.plan(start, goal)
        pose = (start[0], start[1], int(heading) % 8)
        out = GlobalLocalResult(
            self.name,
            False,
            [start],
            poses=[pose],
            expansions=found.expansions,
            route=found.cells,
            decisions=Decisions(route=0),
        )
        if not found.success:
            out.reason = found.reason
            return self._finish(out, t0)
        if max_steps is None:
            budget = max(budget, math.ceil(STEPS_PER_ROUTE_CELL * found.length))
        free = grid.free
        route, to_go = found.cells, _to_go(found.cells)
        at = 0  # the robot stands on route[at] at the start of every leg
        spacing = self.spacing  # the current spacing: halved on a stall, k again past it
        stalled_at = math.inf  # the least distance to go of a waypoint it stalled on
        best = to_go[0]  # the least A* distance to the goal the robot has stood at
        since = 0  # replans since the robot last got nearer the goal than ``best``
        failed: dict[tuple[Pose3, Cell], tuple[float, str]] = {}  # (pose, waypoint): budget, reason
        length = 0.0
        while (pose[0], pose[1]) != goal:
            i = next_waypoint(self.waypoints, route, at, spacing, free, room)
            target = route[i]
            stall_budget = self.leg_stall_budget(spacing, i - at)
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
            left = budget - len(out.actions)
            if repeat or (self.recover and self.recover_after and since >= self.recover_after):
                out.recoveries += 1
                out.recovery_cells.append((pose[0], pose[1]))
                leg = self._follow(grid, pose, route[at : i + 1], left)
                out.recovery_steps += len(leg.actions)
                leg.decisions = Decisions(route=len(leg.actions))
            else:
                if self.align:
                    turn = self._align(grid, pose, target, left)
                    if turn.actions:
                        out.aligned_steps += len(turn.actions)
                        turn.decisions = Decisions(route=len(turn.actions))
                        self._add(out, turn)
                        pose, left = turn.poses[-1], left - len(turn.actions)
                cap = self.detour * (i - at) + LEG_SLACK if self.detour else left
                leg = self.local.drive(grid, pose, target, min(left, cap), stall_budget)
                if cap < left and leg.reason.startswith("step budget"):
                    leg.reason = f"detour: {cap} steps toward a waypoint {i - at} route cells on"
            self._add(out, leg)
            length += leg.length
            pose = leg.poses[-1]
            if (pose[0], pose[1]) == goal:  # there, even if it stalled there on its way on
                break
            if leg.arrived:
                at = i
                if to_go[i] < best - 1e-6:
                    best, since = to_go[i], 0
                if stalled_at < math.inf and to_go[i] < stalled_at - 1e-6:  # past the hard stretch
                    stalled_at, spacing = math.inf, self.spacing
                continue
            if leg.reason.startswith(("step budget", "stuck")):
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
            stalled_at = min(stalled_at, to_go[i])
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
                tail = to_go[join]
                to_go = [d + tail for d in _to_go(fresh.cells)] + to_go[join + 1 :]
                route, at = [*fresh.cells, *route[join + 1 :]], 0
            if to_go[0] < best - 1e-6:  # the stalled drive still brought it nearer
                best, since = to_go[0], 0
        out.success = not out.reason
        if out.success:
            out.length = length
            out.actions.append(int(Action.STOP))
        out.steps = len(out.actions) - out.success
        return self._finish(out, t0)

    @staticmethod
    def _add(out: GlobalLocalResult, leg: Drive) -> None:
        """Append ``leg``'s steps to the run (its length is summed by the caller)."""
        out.poses.extend(leg.poses[1:])
        out.cells.extend(leg.cells()[1:])
        out.actions.extend(leg.actions)
        out.turns += leg.turns
        out.fallbacks += leg.fallbacks
        out.loops += leg.loops
        out.decisions = (out.decisions or Decisions(route=0)) + leg.decisions

    @staticmethod
    def _add(out: GlobalLocalResult, leg: Drive) -> None:
        """Append ``leg``'s steps to the run (its length is summed by the caller)."""
        out.poses.extend(leg.poses[1:])
        out.cells.extend(leg.cells()[1:])
        out.actions.extend(leg.actions)
        out.turns += leg.turns
        out.fallbacks += leg.fallbacks
        out.loops += leg.loops
        out.decisions = (out.decisions or Decisions(route=0)) + leg.decisions


def _index(route: list[Cell], cell: Cell, first: int, last: int) -> int | None:
    """The index of ``cell`` in ``route[first : last + 1]`` (the last such), else ``None``."""
    for j in range(last, first - 1, -1):
        if route[j] == cell:
            return j
    return None
