"""``global-local``: A* on the known map for the route, the learned policy to drive it (the
split of Nav2's planner server and controller server).

A reactive planner that sees a 5x5 window cannot find its way through a maze: it heads for the
goal, meets a wall and circles. Here A* plans the route on the whole map, and the hybrid policy
(Q-table, network where the table knows nothing, SCP shield) only has to drive from one waypoint
to the next, a goal a few cells away, which is what it was trained for.

- **Waypoints**: every ``spacing``-th cell of the A* route after the start, then the goal.
  ``spacing`` (k, default 8) sets the two planners' shares: the nearer the waypoints, the more
  the robot follows A* (k = 1 replays the route cell by cell); the farther, the more the policy
  drives, and the likelier a wall between two waypoints traps it. At 8 a waypoint is within the
  policy's nearest distance levels (under 12 cells, two levels past the 5x5 window), so the
  policy still chooses the line, while a 32-wide maze corridor still takes four waypoints. In
  mazes of 1-cell corridors a waypoint 8 cells on is mostly round a corner, and k = 2 to 4 does
  better (17x17 and 25x25 perfect mazes: 20 of 20 pairs against 12 or 13 at k = 8, which spends
  its step budget on stalls).
- **No progress**: a drive toward a waypoint that for ``stall_budget`` steps in a row (moves and
  turns) has not got nearer to it (Euclidean) than it already was, or that loops (a pose entered
  more than 3 times, the hybrid's own rule), has stalled. Distance rather than position, because
  circling a pillar moves the robot without bringing it any nearer. The default, k + 4, is room
  for a half turn in place (4 turns, none of which brings it nearer) and a detour of about k
  cells. On maze512-32-9 and the ROS maps (40 pairs each, a model trained on generated maps)
  8 ran out of replans on 2 of the 160 pairs, 16 and 24 ran out of steps on 1 and 2 (the 10x10
  map), 12 failed none.
- **Replan**: on a stall the robot asks A* for a fresh route from where it stands and drives on
  with waypoints k/2 apart, k/4 after another stall, down to every cell: a nearer goal is an
  easier one for the policy. Once it reaches a waypoint nearer the goal (along A*) than every
  waypoint it stalled on, the hard stretch is behind it and the spacing is k again. (Restoring k
  at the first waypoint reached instead lets it stall on the same wall end forever.)
- **Giving up**: after ``max_replans`` replans (reason ``replans``) or the step budget (reason
  ``step budget``): as the hybrid's, ``steps_per_side`` times (width + height), but never less
  than 4 steps per cell of the first route, since a maze route can be longer than that.

The path is the cells the robot drove (every move is the policy's, behind the shield), so it is a
legal 8-neighbour path without corner cutting; A* only chooses the goals.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from qnav.errors import ArgumentError
from qnav.learn.model import Model
from qnav.planners.astar import AStar
from qnav.planners.learned import LearnedPlanner
from qnav.planners.result import PlanResult
from qnav.robot.actions import Action
from qnav.robot.headings import Heading
from qnav.robot.motion import DIAGONAL_COST
from qnav.world.grid import Cell, Grid

NAME = "global-local"


@dataclass
class GlobalLocalResult(PlanResult):
    """A :class:`PlanResult` that also keeps the global side of the run (for pictures).

    Attributes:
        route: the first A* route, start to goal.
        waypoints: every waypoint the policy was sent to, in order (reached or not).
        replan_cells: where the robot stood each time it asked A* for a fresh route.
    """

    route: list[Cell] = field(default_factory=list)
    waypoints: list[Cell] = field(default_factory=list)
    replan_cells: list[Cell] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        d = super().to_dict()
        for key in ("route", "waypoints", "replan_cells"):
            d[key] = [list(c) for c in d[key]]
        return d


def waypoint_indices(n: int, spacing: int, after: int = 0) -> list[int]:
    """Indices into a route of ``n`` cells: every ``spacing``-th one after ``after``, then the
    last (never ``after`` itself, unless it is the last)."""
    return [*range(after + spacing, n - 1, spacing), n - 1]


def route_waypoints(route: Sequence[Cell], spacing: int) -> list[Cell]:
    """The waypoints of ``route``: every ``spacing``-th cell after the first, then the last."""
    return [tuple(route[i]) for i in waypoint_indices(len(route), spacing)]


def _to_go(route: Sequence[Cell]) -> list[float]:
    """The length of ``route`` left from each of its cells (exact A* distances to its end)."""
    left = [0.0] * len(route)
    for i in range(len(route) - 2, -1, -1):
        (x0, y0), (x1, y1) = route[i], route[i + 1]
        left[i] = left[i + 1] + (DIAGONAL_COST if x0 != x1 and y0 != y1 else 1.0)
    return left


def _positive_int(value: object, label: str, least: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < least:
        raise ArgumentError(f"global-local: {label} must be an integer >= {least}, got {value!r}")
    return value


class GlobalLocalPlanner:
    """A* waypoints driven by the hybrid policy; see the module docstring.

    Args:
        model: a trained model with the network trained on its Q-table (as the hybrid needs).
        spacing: cells of the A* route between waypoints (k).
        stall_budget: steps toward a waypoint without getting nearer before a replan; ``None``
            gives spacing + 4.
        max_replans: replans allowed in one run before it fails (0: never replan).
        steps_per_side: the step budget is this times (width + height), at least 4 per route cell.
        max_revisits: the local drive's loop rule (see :mod:`qnav.planners.learned`).
    """

    name = NAME

    def __init__(
        self,
        model: Model,
        spacing: int = 8,
        stall_budget: int | None = None,
        max_replans: int = 50,
        steps_per_side: int = 4,
        max_revisits: int = 3,
    ) -> None:
        self.spacing = _positive_int(spacing, "spacing")
        self.stall_budget = _positive_int(
            self.spacing + 4 if stall_budget is None else stall_budget, "stall_budget"
        )
        self.max_replans = _positive_int(max_replans, "max_replans", least=0)
        self.steps_per_side = _positive_int(steps_per_side, "steps_per_side")
        self.local = LearnedPlanner(model, "hybrid", _positive_int(max_revisits, "max_revisits"))
        self._corner_cutting = model.config.learning.corner_cutting
        self._astar: dict[str, AStar] = {}

    def _search(self, grid: Grid) -> AStar:
        key = grid.digest()
        if key not in self._astar:  # one map at a time: A*'s work arrays are map-sized
            self._astar = {key: AStar(grid, 8, self._corner_cutting)}
        return self._astar[key]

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
        start = grid.require_free(start, "start")
        goal = grid.require_free(goal, "goal")
        astar = self._search(grid)
        found = astar.plan(start, goal)
        pose = (start[0], start[1], int(heading) % 8)
        out = GlobalLocalResult(
            self.name, False, [start], poses=[pose], expansions=found.expansions, route=found.cells
        )
        if not found.success:
            out.reason = found.reason
            return self._finish(out, t0)
        budget = max_steps
        if budget is None:
            budget = max(self.steps_per_side * (grid.width + grid.height), math.ceil(4 * found.length))
        route, to_go = found.cells, _to_go(found.cells)
        todo = waypoint_indices(len(route), self.spacing)
        stalls = 0  # replans since the robot last got past every waypoint it stalled on
        stalled_at = math.inf  # the least distance to go of a waypoint it stalled on
        length = 0.0
        while (pose[0], pose[1]) != goal:
            i = todo[0]
            out.waypoints.append(route[i])
            leg = self.local.drive(grid, pose, route[i], budget - len(out.actions), self.stall_budget)
            out.poses.extend(leg.poses[1:])
            out.cells.extend(leg.cells()[1:])
            out.actions.extend(leg.actions)
            length += leg.length
            out.turns += leg.turns
            out.fallbacks += leg.fallbacks
            out.loops += leg.loops
            pose = leg.poses[-1]
            if leg.arrived:
                todo.pop(0)
                if stalls and to_go[i] < stalled_at - 1e-6:  # past the hard stretch: full spacing
                    stalls, stalled_at = 0, math.inf
                    todo = waypoint_indices(len(route), self.spacing, after=i)
                continue
            if leg.reason.startswith("step budget"):
                out.reason = f"step budget: {budget} steps without reaching the goal"
                break
            if out.replans >= self.max_replans:  # stalled or looped, and no replans left
                out.reason = f"replans: stalled again after {out.replans} replans ({leg.reason})"
                break
            out.replans += 1
            stalls += 1
            stalled_at = min(stalled_at, to_go[i])
            here = (pose[0], pose[1])
            out.replan_cells.append(here)
            fresh = astar.plan(here, goal)  # joined: the robot moved by legal steps only
            out.expansions += fresh.expansions
            route, to_go = fresh.cells, _to_go(fresh.cells)
            todo = waypoint_indices(len(route), max(1, self.spacing >> stalls))
        out.success = not out.reason
        if out.success:
            out.length = length
            out.actions.append(int(Action.STOP))
        out.steps = len(out.actions) - out.success
        return self._finish(out, t0)

    @staticmethod
    def _finish(out: GlobalLocalResult, t0: float) -> GlobalLocalResult:
        out.seconds = time.perf_counter() - t0
        return out
