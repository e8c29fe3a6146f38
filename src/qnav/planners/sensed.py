"""A search robot that drives on what it knows: plan, step, sense, repair, until the goal.

The robot starts with a :class:`~qnav.robot.knowledge.Knowledge` (all of the map, or none of it),
senses its window at the start, plans a route on the known map under the freespace assumption
(unseen = free), and follows it one action a step: a turn toward the next cell (turning as the
other robots do, one step per 45 or 90 degree turn, two for 135:
:func:`~qnav.planners.replanning.turn_toward`), or the move there. After each move it senses its
window again; when cells changed, the route source repairs the route from where the robot
stands. It stops at the goal, when no route is left on what it knows (``not connected``) or at
the step budget (:func:`drive_budget`). A window of radius 1 or more
shows every cell a move needs (the cell and, for a diagonal, both side cells), so the robot never
moves into a wall.

Two route sources, for the same robot:

- :class:`DStarRoute`: D* Lite (:mod:`qnav.planners.dstar_lite`), told the changed cells and
  repairing its search (``dstar-lite``).
- :class:`AStarRoute`: A* from scratch on the known map, whenever a newly sensed blocked cell cuts
  the route (a route cell, or a side cell of one of its diagonal steps). On a still map the
  known map only gains walls, so a route that is not cut stays a shortest one: this robot drives
  as well as D* Lite does (by another shortest route where several tie) and differs only in the
  work per repair. It is the peer ``qnav bench dstar`` times D* Lite against, and the static
  drive of ``astar-replan`` (:class:`AStarReplanPlanner`: the freespace-assumption A* robot).

:class:`WindowSensing` gives the reactive planners (the learned ones and ``rule``, which see the
map only through their 5x5 window anyway) the same ``seen`` and true optimum under
``known="sensed"``.

``replans`` counts the repairs after which the route differs from what was left of the old one.
Lengths are judged against the true map's A* optimum (``astar_length``); ``seen`` is the share of
the true map's free cells sensed by the end.
"""

from __future__ import annotations

import itertools
import math
import time
from typing import Protocol

import numpy as np

from qnav.errors import ArgumentError
from qnav.planners.astar import AStar
from qnav.planners.dstar_lite import DStarLite
from qnav.planners.learned import LearnedPlanner
from qnav.planners.replanning import REPLAN, AStarRobot, default_budget, turn_toward
from qnav.planners.result import PlanResult
from qnav.robot.headings import N_HEADINGS, heading_towards
from qnav.robot.knowledge import BLOCKED, Knowledge, check_known, check_radius, seen_along
from qnav.robot.motion import can_advance, path_length
from qnav.robot.sensing import WINDOW_RADIUS
from qnav.world.grid import Cell, Grid
from qnav.world.obstacle_schedule import ObstacleSchedule

Route = list[Cell]

#: The step budget of a drive is at least this many steps per free cell of the map (besides the
#: other robots' ``steps_per_side * (width + height)``): learning a maze through a 5x5 window
#: drove up to 0.55 steps per free cell in 50 pairs on each of maze-32-32-2, room-32-32-4 and
#: maze512-32-9, and 11 times ``width + height`` on maze512-32-9.
STEPS_PER_FREE_CELL = 4


def drive_budget(grid: Grid, steps_per_side: int = 4) -> int:
    """The step budget of a drive: :func:`default_budget`, or :data:`STEPS_PER_FREE_CELL` steps per
    free cell if that is more."""
    return max(default_budget(grid, steps_per_side), STEPS_PER_FREE_CELL * grid.free_count)


class RouteSource(Protocol):
    """Where the robot's route comes from. ``expansions``: search work so far."""

    name: str
    expansions: int

    def begin(self, knowledge: Knowledge, start: Cell, goal: Cell) -> Route | None:
        """The first route from ``start`` (``None``: none on what is known)."""
        ...

    def repair(self, cell: Cell, changed: np.ndarray, rest: Route) -> Route | None:
        """The route from ``cell`` after the cells ``changed`` (flat indices) changed state;
        ``rest``, the old route from ``cell``, itself when it stands."""
        ...


class DStarRoute:
    """Routes from D* Lite, repaired incrementally."""

    name = "dstar-lite"

    def __init__(self, connectivity: int = 8, corner_cutting: bool = False) -> None:
        self.connectivity = connectivity
        self.corner_cutting = corner_cutting
        self.expansions = 0
        self._known: np.ndarray | None = None
        self._dstar: DStarLite | None = None

    def begin(self, knowledge: Knowledge, start: Cell, goal: Cell) -> Route | None:
        self._known = knowledge.known
        self._dstar = DStarLite(knowledge.passable(), start, goal, self.connectivity, self.corner_cutting)
        self._dstar.compute()
        self.expansions = self._dstar.expansions
        return self._dstar.path()

    def repair(self, cell: Cell, changed: np.ndarray, rest: Route) -> Route | None:
        assert self._dstar is not None and self._known is not None  # begin() came first
        self._dstar.move_to(cell)
        if not self._dstar.update(changed, self._known):  # free and unseen are nonzero
            return rest  # only unseen cells seen free: the graph is the same
        self._dstar.compute()
        self.expansions = self._dstar.expansions
        return self._dstar.path()


class AStarRoute:
    """Routes from A* on the known map, planned from scratch whenever the route is cut."""

    name = "astar-scratch"

    def __init__(self, connectivity: int = 8, corner_cutting: bool = False) -> None:
        self.connectivity = connectivity
        self.corner_cutting = corner_cutting
        self.expansions = 0
        self._knowledge: Knowledge | None = None
        self._goal: Cell = (0, 0)

    def _plan(self, cell: Cell) -> Route | None:
        assert self._knowledge is not None
        grid = Grid(self._knowledge.passable(), name="known")
        plan = AStar(grid, self.connectivity, self.corner_cutting).plan(cell, self._goal)
        self.expansions += plan.expansions
        return plan.path if plan.success else None

    def begin(self, knowledge: Knowledge, start: Cell, goal: Cell) -> Route | None:
        self._knowledge, self._goal = knowledge, goal
        return self._plan(start)

    def repair(self, cell: Cell, changed: np.ndarray, rest: Route) -> Route | None:
        assert self._knowledge is not None
        known = self._knowledge.known
        w = known.shape[1]
        walls = {int(i) for i in changed if known.flat[i] == BLOCKED}
        if not walls:
            return rest
        for (x0, y0), (x1, y1) in itertools.pairwise(rest):
            diagonal = x0 != x1 and y0 != y1 and not self.corner_cutting
            sides = (y1 * w + x1, y0 * w + x1, y1 * w + x0) if diagonal else (y1 * w + x1,)
            if not walls.isdisjoint(sides):
                return self._plan(cell)
        return rest


def drive(
    grid: Grid,
    start: Cell,
    goal: Cell,
    source: RouteSource,
    knowledge: Knowledge,
    heading: int = 0,
    *,
    max_steps: int | None = None,
    astar_length: float = math.nan,
    corner_cutting: bool = False,
) -> PlanResult:
    """Drive from ``start`` (facing ``heading``) to ``goal`` on ``grid`` (the true map), planning
    with ``source`` on ``knowledge`` (updated as the robot senses). ``max_steps``: the step
    budget (default :func:`drive_budget`); ``astar_length``: the true optimum to judge by;
    ``corner_cutting``: the move rule the robot obeys (the source's)."""
    t0 = time.perf_counter()
    world = grid.free
    budget = max_steps if max_steps is not None else drive_budget(grid)
    (x, y), h = start, int(heading) % N_HEADINGS
    res = PlanResult(source.name, False, path=[(x, y)], poses=[(x, y, h)], length=0.0)
    knowledge.sense(world, (x, y))
    route = source.begin(knowledge, (x, y), goal)
    i = 0  # the robot stands on route[i]
    reason = ""
    while (x, y) != goal:
        if route is None:
            reason = f"not connected: no path from {(x, y)} to {goal} on what is known of {grid.name}"
            break
        if res.steps >= budget:
            reason = f"step budget: {budget} steps without reaching the goal"
            break
        nx, ny = route[i + 1]
        want = int(heading_towards(nx - x, ny - y))
        res.steps += 1
        if h != want:
            h = (h + turn_toward(h, want).rotation) % N_HEADINGS
            res.turns += 1
            res.poses.append((x, y, h))
            continue
        if not can_advance(world, x, y, h, corner_cutting):  # a sensed window forbids it
            res.collisions += 1
            reason = f"collision: forward from {(x, y)} into {(nx, ny)}"
            break
        x, y, i = nx, ny, i + 1
        res.path.append((x, y))
        res.poses.append((x, y, h))
        changed = knowledge.sense(world, (x, y))
        if changed.size:
            rest = route[i:]
            new = source.repair((x, y), changed, rest)
            if new is not rest:
                res.replans += new != rest
                route, i = new, 0
    res.success = not reason
    res.reason = reason
    res.length = path_length(res.path) if res.success else math.inf
    res.expansions = source.expansions
    res.astar_length = astar_length
    res.seen = knowledge.seen_share(world)
    res.seconds = time.perf_counter() - t0
    return res


class TrueOptimum:
    """The true map's A* length between two cells, the yardstick every sensed run is judged by;
    the search set-up is kept while the map stays the same."""

    def __init__(self, connectivity: int = 8, corner_cutting: bool = False) -> None:
        self.connectivity = connectivity
        self.corner_cutting = corner_cutting
        self._reference: tuple[str, AStar] | None = None

    def __call__(self, grid: Grid, start: Cell, goal: Cell) -> float:
        """A*'s length from ``start`` to ``goal`` on ``grid`` (``inf``: not joined)."""
        key = grid.digest()
        if self._reference is None or self._reference[0] != key:
            self._reference = (key, AStar(grid, self.connectivity, self.corner_cutting))
        return self._reference[1].plan(start, goal).length


class SensedPlanner:
    """The robot of this module as a :class:`~qnav.planners.registry.Planner`, with the routes of
    :meth:`source` (a subclass names the planner and its route source).

    Args:
        known: ``"full"`` (the map is known: one plan, driven) or ``"sensed"`` (learned through
            the window as it drives).
        sense_radius: the window's radius ``R`` (``(2R+1) x (2R+1)`` cells; the paper's 5x5 by
            default).
        connectivity, corner_cutting: A*'s move rule.
        steps_per_side: sets the step budget (:func:`drive_budget`).
    """

    name = "sensed"

    def __init__(
        self,
        known: str = "full",
        sense_radius: int = WINDOW_RADIUS,
        connectivity: int = 8,
        corner_cutting: bool = False,
        steps_per_side: int = 4,
    ) -> None:
        if connectivity not in (4, 8):
            raise ArgumentError(f"connectivity {connectivity} must be 4 or 8")
        self.known = check_known(known)
        self.sense_radius = check_radius(sense_radius)
        self.connectivity = connectivity
        self.corner_cutting = corner_cutting
        self.steps_per_side = steps_per_side
        self.optimum = TrueOptimum(connectivity, corner_cutting)

    def source(self) -> RouteSource:
        """A fresh route source for one drive."""
        raise NotImplementedError

    def plan(self, grid: Grid, start: Cell, goal: Cell, heading: int = 0) -> PlanResult:
        """Drive from ``start`` to ``goal`` (both free cells of ``grid``, else
        :class:`~qnav.errors.InvalidPose`)."""
        start = grid.require_free(start, "start")
        goal = grid.require_free(goal, "goal")
        reference = self.optimum(grid, start, goal)
        result = drive(
            grid,
            start,
            goal,
            self.source(),
            Knowledge.for_mode(self.known, grid, self.sense_radius),
            heading,
            max_steps=drive_budget(grid, self.steps_per_side),
            astar_length=reference,
            corner_cutting=self.corner_cutting,
        ).on_map(grid)
        result.planner = self.name
        return result


class DStarLitePlanner(SensedPlanner):
    """``dstar-lite``: the robot of this module with D* Lite routes (:class:`DStarRoute`)."""

    name = "dstar-lite"

    def source(self) -> RouteSource:
        return DStarRoute(self.connectivity, self.corner_cutting)


class AStarReplanPlanner(SensedPlanner):
    """``astar-replan``: on a static map the robot of this module with routes from A* planned from
    scratch whenever a sensed wall cuts the route (:class:`AStarRoute`: the freespace-assumption A*
    robot); among moving obstacles (:meth:`run`) the A* robot of :mod:`qnav.planners.replanning`,
    which senses the paper's 5x5 window."""

    name = REPLAN

    def source(self) -> RouteSource:
        return AStarRoute(self.connectivity, self.corner_cutting)

    def run(
        self,
        schedule: ObstacleSchedule,
        heading: int = 0,
        *,
        max_steps: int | None = None,
        astar_length: float | None = None,
    ) -> PlanResult:
        """One run among the moving obstacles of ``schedule``
        (:func:`~qnav.planners.replanning.run_astar`)."""
        robot = AStarRobot(REPLAN, self.corner_cutting, self.steps_per_side, self.known)
        return robot.run(schedule, heading, max_steps=max_steps, astar_length=astar_length)


class WindowSensing:
    """A reactive planner, which sees the map only through its 5x5 window (the learned planners and
    ``rule``), under ``known="sensed"``: the same runs, with ``seen`` (the share of the free cells
    its window covered along its path) and the true optimum filled in.

    Args:
        planner: the planner (a :class:`~qnav.planners.learned.LearnedPlanner`).
    """

    def __init__(self, planner: LearnedPlanner) -> None:
        self.planner = planner
        self.name = planner.name
        self.model = planner.model
        self.optimum = TrueOptimum(corner_cutting=bool(planner.model.config.learning.corner_cutting))

    def plan(self, grid: Grid, start: Cell, goal: Cell, heading: int = 0) -> PlanResult:
        """The planner's plan, with ``seen`` and ``astar_length``."""
        result = self.planner.plan(grid, start, goal, heading)
        result.seen = seen_along(grid.free, result.path)
        result.astar_length = self.optimum(grid, start, goal)
        return result

    def run(
        self,
        schedule: ObstacleSchedule,
        heading: int = 0,
        *,
        max_steps: int | None = None,
        astar_length: float | None = None,
    ) -> PlanResult:
        """The planner's run among moving obstacles, with ``seen`` (of the static map)."""
        result = self.planner.run(schedule, heading, max_steps=max_steps, astar_length=astar_length)
        result.seen = seen_along(schedule.grid.free, result.path)
        return result
