"""``global-local``: A* on the known map for the route, the learned policy to drive it (the
split of Nav2's planner server and controller server).

A reactive planner that sees a 5x5 window cannot find its way through a maze: it heads for the
goal, meets a wall and circles. Here A* plans the route on the whole map, and the hybrid policy
(Q-table, network where the table knows nothing, SCP shield) only has to drive from one waypoint
to the next, a goal a few cells away, which is what it was trained for.

- **Waypoints** (:mod:`qnav.planners.waypoints`): the next one is the farthest cell of the route
  at most ``spacing`` (k, default 8) route cells on to which the straight segment from the
  robot's cell crosses free cells only (the ``sight`` rule): in open space k cells on, in a
  corridor the cell before the bend. The shield forces ``forward`` while the waypoint is within
  45 degrees of the heading, an octile-shortest staircase along a straight line, but a wall
  between robot and waypoint makes the policy head into it. ``waypoints="fixed"`` is every k-th
  route cell (how the planner first worked), ``"clearance"`` spaces them by the distance to the
  nearest wall.
- **Turn first** (``align``, as Nav2's rotation shim): before the policy drives a leg, the robot
  turns in place to the heading nearest the waypoint's bearing (at most two turns the shield
  allows; none where it already forces forward). Turns add no length; the policy facing away
  from its waypoint, with these models, often starts with a detour.
- **No progress**: a drive toward a waypoint that for its stall budget of steps in a row (moves
  and turns) has not got nearer to it (Euclidean) than it already was, or that loops (a pose
  entered more than 3 times, the hybrid's own rule), has stalled. Distance rather than
  position, because circling a pillar moves the robot without bringing it any nearer. The
  budget is :data:`STALL_BUDGET` (2) steps: a policy that, facing its waypoint, turns away
  twice or moves without getting nearer has left the line, and replanning there costs less
  length than the detour it starts. ``stall_budget=None`` sets it per leg instead, to
  min(current spacing, route cells to the waypoint) + 4 (a half turn and a detour as long as
  the leg). ``detour`` > 0 also ends a leg of c route cells after ``detour`` * c + 8 actions.
- **Replan**: on a stall the route is repaired locally: A* from where the robot stands back to
  the route k cells past the waypoint it stalled on, then the rest of the route (its tail is
  still A*-shortest to the goal), or no search at all when the robot still stands on the route
  (it only turned). It drives on with waypoints at most half as far apart as the leg it stalled
  on, down to every cell: a nearer goal is an easier one for the policy. Once it reaches a
  waypoint nearer the goal (along the route) than every waypoint it stalled on, the spacing is
  k again. A drive that stops short on the goal itself ends the run there: the robot has arrived.
- **Recovery from a repeated stall** (:mod:`qnav.planners.route_follow`): the policy is
  deterministic, so a drive from the same pose toward the same waypoint, with no larger stall
  budget, fails the same way again. So every failed drive is remembered by its start pose and
  waypoint, and the robot never drives one again: a route follower takes over (a recovery). It
  follows the route cell by cell to that waypoint with the actions the SCP shield allows (turn
  to face the next route cell, then forward; where the shield forces ``forward`` it takes that
  step and turns back), at most 4 actions per route cell. At the waypoint the policy drives
  again. ``recover_after`` > 0 lets the follower take a leg also after that many stalls in a row
  without progress. With ``recover=False`` a repeat ends the run instead (reason ``stuck``).
- **Who drove**: ``decisions`` counts the policy's steps (table, network, escapes) and, as
  ``route``, the recovery's and the turns first; ``policy_share``, ``recovery_share`` and
  ``align_share`` are those as fractions of the steps (in :meth:`GlobalLocalResult.to_dict`).
- **Giving up**: after ``max_replans`` replans in a row without progress (reason ``replans``;
  progress is standing nearer the goal, along A*, than ever before in the run, at a reached
  waypoint or after a stall, and resets the count, as Nav2's recovery counter; ``replans``
  still counts them all), on the step budget (reason ``step budget``: ``steps_per_side`` times
  (width + height), but never less than :data:`STEPS_PER_ROUTE_CELL` steps per cell of the first
  route), or, with ``recover=False``, on a repeated stall (reason ``stuck``).

How the rules were chosen, with the measurements and the commands that repeat them:
docs/measurements.md (global-local).

All of it but the route follower runs as one compiled call per plan
(:mod:`qnav.planners.gl_loop`), which hands back to Python only for a recovery and at the end.

The path is the cells the robot drove (every move behind the shield, the policy's except the
recovery steps), so it is a legal 8-neighbour path without corner cutting; A* chooses the goals
and, in a recovery, the cells.
"""

from __future__ import annotations

import math
import operator
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from qnav.errors import ArgumentError
from qnav.learn.model import Model
from qnav.planners.astar import AStar
from qnav.planners.gl_loop import LEG_I, LEG_SLACK, LENGTH, SINCE, LegLoop, LegStatus
from qnav.planners.learned import Drive, LearnedPlanner, check_query
from qnav.planners.result import Decisions, PlanResult
from qnav.planners.route_follow import RECOVERY_ACTIONS_PER_CELL, Pose3, align, follow_route, pose_text
from qnav.planners.waypoints import WaypointRule, clearance, route_waypoints, waypoint_indices
from qnav.robot.actions import Action
from qnav.robot.headings import Heading
from qnav.robot.motion import DIAGONAL_COST
from qnav.world.grid import Cell, Grid

NAME = "global-local"

__all__ = [
    "LEG_SLACK",
    "NAME",
    "RECOVERY_ACTIONS_PER_CELL",
    "GlobalLocalPlanner",
    "GlobalLocalResult",
    "WaypointRule",
    "route_waypoints",
    "waypoint_indices",
]

#: The least step budget of a run, per cell of its first route (a maze route can be far longer
#: than the map's sides; recoveries take up to 4 actions a cell).
STEPS_PER_ROUTE_CELL = 8
#: Steps in a row toward a waypoint that bring the robot no nearer before the drive counts as
#: stalled (the default): after the turn toward the waypoint, a policy that turns away twice or
#: moves without getting nearer is leaving the line, and a replan costs less length than the
#: detour it starts (docs/measurements.md).
STALL_BUDGET = 2


@dataclass
class GlobalLocalResult(PlanResult):
    """A :class:`PlanResult` that also keeps the global side of the run (for pictures).

    Attributes:
        route: the first A* route, start to goal.
        waypoints: every waypoint the robot was sent to, in order (reached or not).
        replan_cells: where the robot stood each time it asked A* for a fresh route.
        recoveries: how often the route follower took over from the policy (a repeated stall).
        recovery_steps: the actions the route follower executed (the rest are the policy's).
        recovery_cells: where the robot stood each time the route follower took over.
        aligned_steps: the turns in place toward a waypoint before the policy drove (the
            rotation shim; with the recovery steps, the ``route`` count of ``decisions``).

    ``policy_share``, ``recovery_share`` and ``align_share`` are those counts as fractions of
    the steps (summing to 1; ``None`` for a run of no steps); :meth:`to_dict` adds them.
    """

    route: list[Cell] = field(default_factory=list)
    waypoints: list[Cell] = field(default_factory=list)
    replan_cells: list[Cell] = field(default_factory=list)
    recoveries: int = 0
    recovery_steps: int = 0
    recovery_cells: list[Cell] = field(default_factory=list)
    aligned_steps: int = 0

    def _share(self, count: int) -> float | None:
        return count / self.steps if self.steps else None

    @property
    def recovery_share(self) -> float | None:
        return self._share(self.recovery_steps)

    @property
    def align_share(self) -> float | None:
        return self._share(self.aligned_steps)

    @property
    def policy_share(self) -> float | None:
        return self._share(self.steps - self.recovery_steps - self.aligned_steps)

    def to_dict(self) -> dict[str, Any]:
        d = super().to_dict()
        for key in ("route", "waypoints", "replan_cells", "recovery_cells"):
            d[key] = [list(c) for c in d[key]]
        d |= {"policy_share": self.policy_share, "recovery_share": self.recovery_share}
        d["align_share"] = self.align_share
        return d


def _to_go(route: Sequence[Cell]) -> list[float]:
    """The length of ``route`` left from each of its cells (exact A* distances to its end)."""
    left = [0.0] * len(route)
    for i in range(len(route) - 2, -1, -1):
        (x0, y0), (x1, y1) = route[i], route[i + 1]
        left[i] = left[i + 1] + (DIAGONAL_COST if x0 != x1 and y0 != y1 else 1.0)
    return left


def _positive_int(value: object, label: str, least: int = 1) -> int:
    """``value`` as an ``int`` if it is an integer (``int``, a numpy integer: anything
    :func:`operator.index` takes, but not a bool) of at least ``least``."""
    number: int | None = None
    if not isinstance(value, bool | np.bool_):
        try:
            number = operator.index(value)  # type: ignore[arg-type]
        except TypeError:
            number = None
    if number is None or number < least:
        raise ArgumentError(f"{NAME}: {label} must be an integer >= {least}, got {value!r}")
    return int(number)


class GlobalLocalPlanner:
    """A* waypoints driven by the hybrid policy; see the module docstring.

    Args:
        model: a trained model with the network trained on its Q-table (as the hybrid needs).
        spacing: the most route cells between waypoints (k).
        stall_budget: steps toward a waypoint without getting nearer before a replan (default
            :data:`STALL_BUDGET`); ``None`` sets it for every leg to min(current spacing, route
            cells to the waypoint) + 4, room for a half turn and a detour as long as the leg.
        max_replans: replans in a row without progress allowed before the run fails (0: never
            replan); progress resets the count.
        steps_per_side: the step budget is this times (width + height), at least
            :data:`STEPS_PER_ROUTE_CELL` per cell of the first route.
        max_revisits: the local drive's loop rule (see :mod:`qnav.planners.learned`).
        recover: on a drive that would repeat one that already failed (same pose, same
            waypoint), let the route follower take it to the waypoint (``True``) or end the run
            with reason ``stuck`` (``False``).
        waypoints: how far on the next waypoint is (:class:`~qnav.planners.waypoints.WaypointRule`:
            ``"sight"``, ``"fixed"`` or ``"clearance"``).
        detour: a leg of c route cells that takes more than ``detour * c +`` :data:`LEG_SLACK`
            actions has stalled (0: no such limit).
        recover_after: stalls in a row without progress after which the route follower drives
            the next leg, even if it is no repeat (0: only repeats).
    """

    name = NAME

    def __init__(
        self,
        model: Model,
        spacing: int = 8,
        stall_budget: int | None = STALL_BUDGET,
        max_replans: int = 50,
        steps_per_side: int = 4,
        max_revisits: int = 3,
        recover: bool = True,
        waypoints: str | WaypointRule = WaypointRule.SIGHT,
        detour: int = 0,
        recover_after: int = 0,
        align: bool = True,
    ) -> None:
        self.align = bool(align)
        self.spacing = _positive_int(spacing, "spacing")
        self.stall_budget = None if stall_budget is None else _positive_int(stall_budget, "stall_budget")
        self.max_replans = _positive_int(max_replans, "max_replans", least=0)
        self.steps_per_side = _positive_int(steps_per_side, "steps_per_side")
        self.detour = _positive_int(detour, "detour", least=0)
        self.recover_after = _positive_int(recover_after, "recover_after", least=0)
        revisits = _positive_int(max_revisits, "max_revisits")
        try:
            self.waypoints = WaypointRule(waypoints)
        except ValueError:
            rules = ", ".join(r.value for r in WaypointRule)
            raise ArgumentError(f"{NAME}: waypoints must be one of {rules}, got {waypoints!r}") from None
        if model.network is None:
            raise ArgumentError(
                f"{NAME}: this model has no network trained on its Q-table (the hybrid policy that "
                "drives between waypoints); run the hybrid pipeline first"
            )
        self.recover = bool(recover)
        self.local = LearnedPlanner(model, "hybrid", revisits, self.steps_per_side)
        self._corner_cutting = model.config.learning.corner_cutting
        self._maps: dict[str, tuple[AStar, np.ndarray | None]] = {}

    def _search(self, grid: Grid) -> tuple[AStar, np.ndarray | None]:
        """The map's A* and, for the clearance rule, its clearance (one map at a time: A*'s
        work arrays are map-sized)."""
        key = grid.digest()
        if key not in self._maps:
            room = clearance(grid.free) if self.waypoints is WaypointRule.CLEARANCE else None
            self._maps = {key: (AStar(grid, 8, self._corner_cutting), room)}
        return self._maps[key]

    def leg_stall_budget(self, spacing: int, cells: int) -> int:
        """The stall budget of a leg of ``cells`` route cells at the current ``spacing``."""
        return self.stall_budget if self.stall_budget is not None else min(spacing, cells) + 4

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
        loop = LegLoop(self, grid, astar, room, pose, goal, budget, found.cells, _to_go(found.cells), out)
        while True:
            status = loop.drive()
            if status in (LegStatus.COLLISION, LegStatus.NOT_CONNECTED):  # a bug in qnav, not bad input
                raise RuntimeError(f"global-local: {status.name.lower()} at {loop.pose()}")
            if status == LegStatus.OUT_OF_STEPS:
                out.reason = f"step budget: {budget} steps without reaching the goal"
            elif status == LegStatus.REPLANS:
                since, reason = int(loop.st[SINCE]), loop.leg_reason()
                out.reason = (
                    f"replans: stalled again after {since} replans in a row without progress, "
                    f"the limit ({reason})"
                    if self.max_replans
                    else f"replans: stalled, and replanning is off (max_replans 0) ({reason})"
                )
            elif status == LegStatus.REPEAT and not self.recover:
                i = int(loop.st[LEG_I])
                out.reason = (
                    f"stuck: the drive from {pose_text(loop.pose())} toward waypoint "
                    f"{tuple(loop.route[i].tolist())} failed before and would fail the same way "
                    f"({loop.failure()})"
                )
            elif status in (LegStatus.REPEAT, LegStatus.FOLLOW):  # the route follower takes the leg
                reason = loop.follow()
                if loop.pose()[:2] == goal:  # there, even if it stopped short there
                    break
                if not reason:
                    continue
                over = reason.startswith("step budget")
                out.reason = f"step budget: {budget} steps without reaching the goal" if over else reason
            break
        loop.finish(out)
        out.success = not out.reason
        if out.success:
            out.length = float(loop.fl[LENGTH])
            out.actions.append(int(Action.STOP))
        out.steps = len(out.actions) - out.success
        return self._finish(out, t0)

    def _align(self, grid: Grid, pose: Pose3, target: Cell, max_steps: int) -> Drive:
        """The turns toward ``target`` before a policy drive (:func:`~qnav.planners.route_follow.align`;
        the compiled loop's :func:`~qnav.planners.gl_loop.align_turns` is the same rule)."""
        return align(grid, pose, target, max_steps, self._corner_cutting)

    def _follow(self, grid: Grid, pose: Pose3, cells: Sequence[Cell], max_steps: int) -> Drive:
        """The recovery (:func:`~qnav.planners.route_follow.follow_route`)."""
        return follow_route(grid, pose, cells, max_steps, self._corner_cutting)

    @staticmethod
    def _finish(out: GlobalLocalResult, t0: float) -> GlobalLocalResult:
        out.seconds = time.perf_counter() - t0
        return out
