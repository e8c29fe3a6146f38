"""The A* robots among moving obstacles: ``astar-replan`` and ``astar-once``.

Every robot acts once per time step (a move, a turn of 45 or 90 degrees or a reverse, or a
wait), then the obstacles take their step (:class:`~qnav.world.obstacle_schedule.ObstacleWorld`; they
never move onto the robot). A robot senses the obstacles only through its 5x5 window.

- ``astar-replan``: A* on what it knows (the static map plus the obstacles it has sensed; its
  window overwrites what it knew of those 25 cells every step). It follows its path; whenever
  the move to its next cell is blocked in what it senses (the cell, or a side cell of a diagonal
  step), it plans again from where it stands. When no path exists it forgets the obstacles
  outside its window and tries again, and failing that waits a step and retries, up to
  ``wait_budget`` waits in a row.
- ``astar-once``: its first plan (the same first plan as ``astar-replan``), followed blindly;
  the first move into an obstacle is a collision and ends the run. While it has no first plan
  (an obstacle in its window closes every path) it waits and retries, as ``astar-replan`` does.

Both turn as the learned robot does (one step per 45 or 90 degree turn, two for 135:
:func:`~qnav.robot.motion.turn_actions`), so the step counts compare, and have the learned
planners' step budget (``steps_per_side * (width + height)``, 4 by default).
"""

from __future__ import annotations

import math
import time

import numpy as np

from qnav.planners.astar import AStar
from qnav.planners.result import PlanResult
from qnav.robot.actions import Action
from qnav.robot.headings import N_HEADINGS, heading_towards
from qnav.robot.knowledge import check_known, seen_along
from qnav.robot.motion import DIAGONAL_COST, can_advance
from qnav.robot.sensing import WINDOW_RADIUS
from qnav.world.grid import Cell, Grid
from qnav.world.obstacle_schedule import ObstacleSchedule

#: The two robots' names, ``replan`` true and false.
REPLAN, ONCE = "astar-replan", "astar-once"


def default_budget(grid: Grid, steps_per_side: int = 4) -> int:
    """The step budget of a run: ``steps_per_side * (width + height)``, the learned planners'."""
    return steps_per_side * (grid.width + grid.height)


def static_optimum(schedule: ObstacleSchedule, corner_cutting: bool = False) -> float:
    """The static map's A* length from start to goal under the robots' corner rule (``inf``: none)."""
    return AStar(schedule.grid, corner_cutting=corner_cutting).plan(schedule.start, schedule.goal).length


def finish_run(res: PlanResult, astar_length: float, reason: str, t0: float) -> PlanResult:
    """Close a run among obstacles: its reference, reason, success, extra length and time."""
    res.moving = True
    res.astar_length = astar_length
    res.reason = reason
    res.success = not reason
    extra = res.length - astar_length if res.success and math.isfinite(astar_length) else None
    res.extra_length = None if extra is None else (0.0 if abs(extra) < 1e-9 else extra)  # float dust
    res.seconds = time.perf_counter() - t0
    return res


def turn_toward(heading: int, want: int) -> Action:
    """The one turn that brings ``heading`` nearest to ``want`` (135 degrees: the 90-degree turn
    first, then the 45), so a robot needs :func:`~qnav.robot.motion.turn_actions` of them."""
    d = (int(want) - int(heading)) % N_HEADINGS
    return (
        Action.FORWARD,  # d = 0: nothing to turn
        Action.LEFT45,
        Action.LEFT90,
        Action.LEFT90,
        Action.REVERSE,
        Action.RIGHT90,
        Action.RIGHT90,
        Action.RIGHT45,
    )[d]


def _heading(x: int, y: int, cell: Cell) -> int:
    """The heading from ``(x, y)`` toward the neighbouring ``cell``."""
    return int(heading_towards(cell[0] - x, cell[1] - y))


def _sense_window(known: np.ndarray, world: np.ndarray, x: int, y: int) -> None:
    """Copy what the 5x5 window around ``(x, y)`` shows of ``world`` into ``known``."""
    r = WINDOW_RADIUS
    h, w = world.shape
    sl = (slice(max(0, y - r), min(h, y + r + 1)), slice(max(0, x - r), min(w, x + r + 1)))
    known[sl] = world[sl]


def run_astar(
    schedule: ObstacleSchedule,
    heading: int = 0,
    *,
    replan: bool = True,
    max_steps: int | None = None,
    wait_budget: int | None = None,
    astar_length: float | None = None,
    corner_cutting: bool = False,
    steps_per_side: int = 4,
    known: str = "full",
) -> PlanResult:
    """An A* robot on ``schedule``: ``astar-replan`` (``replan=True``) or ``astar-once``.

    ``max_steps``: the step budget (default :func:`default_budget` with ``steps_per_side``).
    ``wait_budget``: waits in a row allowed when no path exists (default: 4 ticks of obstacle
    motion, at least 8 steps). ``astar_length``: the reference (default: the static A* under
    ``corner_cutting``). ``known``: ``"full"``, the robot knows the static map; ``"sensed"``, it
    knows nothing at the start and plans under the freespace assumption (unseen = free) on what
    its window has shown, walls and obstacles alike (it cannot tell them apart); the result's
    ``seen`` is then the share of the static map's free cells its window covered.
    """
    t0 = time.perf_counter()
    name = REPLAN if replan else ONCE
    grid = schedule.grid
    budget = max_steps if max_steps is not None else default_budget(grid, steps_per_side)
    patience = wait_budget if wait_budget is not None else max(8, 4 * schedule.period)
    world = schedule.world()
    (x, y), goal, h = schedule.start, schedule.goal, int(heading) % N_HEADINGS
    res = PlanResult(name, False, poses=[(x, y, h)], path=[(x, y)], length=0.0, moving=True)
    ref = static_optimum(schedule, corner_cutting) if astar_length is None else astar_length
    # What it knows before sensing: the static map, or nothing (every cell assumed free).
    base = grid.free if check_known(known) == "full" else np.ones_like(grid.free)
    known_map = base.copy()
    searches = 0

    def end(reason: str) -> PlanResult:
        if known != "full":
            res.seen = seen_along(grid.free, res.path)
        return finish_run(res, ref, reason, t0)

    if not math.isfinite(ref):  # no waiting opens a path the walls close
        return end(f"not connected: no path from {schedule.start} to {goal} on the map {grid.name}")

    def search() -> list[Cell] | None:
        """A* from where the robot stands on what it knows; with no path, again on the static
        map plus its window only (what it remembered elsewhere may be gone)."""
        nonlocal known_map, searches
        searches += 1
        if searches > 1:  # the first search is the plan, not a replan
            res.replans += 1
        for attempt in range(2):
            if attempt:
                known_map = base.copy()
                _sense_window(known_map, world.free, x, y)
            plan = AStar(grid.with_free(known_map.copy()), corner_cutting=corner_cutting).plan((x, y), goal)
            if plan.success:
                return plan.path
        return None

    path: list[Cell] | None = None  # once it has one, astar-once keeps it for good
    i = 0  # the robot stands on path[i]
    waited = 0
    while (x, y) != goal:
        if res.steps >= budget:
            return end(f"step budget: {budget} steps without reaching the goal")
        _sense_window(known_map, world.free, x, y)
        nxt = None if path is None else path[i + 1]
        # No plan yet (or, re-planning, none last time), or a re-planner's next move is blocked.
        if nxt is None or (replan and not can_advance(world.free, x, y, _heading(x, y, nxt), corner_cutting)):
            path, i = search(), 0
            nxt = None if path is None else path[1]
        action = Action.STOP
        if nxt is not None:
            nx, ny = nxt
            want = _heading(x, y, nxt)
            action = Action.FORWARD if h == want else turn_toward(h, want)
        res.steps += 1
        if action == Action.FORWARD:
            if not can_advance(world.free, x, y, h, corner_cutting):
                res.collisions += 1
                res.poses.append((x, y, h))  # the crash took its step; the robot stayed put
                return end(f"collision: forward from {(x, y)} into {(nx, ny)}")
            res.length += DIAGONAL_COST if (nx != x and ny != y) else 1.0
            x, y, i = nx, ny, i + 1
            res.path.append((x, y))
            waited = 0
        elif action == Action.STOP:
            res.waits += 1
            waited += 1
        else:
            h = (h + action.rotation) % N_HEADINGS
            res.turns += 1
            waited = 0
        world.step((x, y))
        res.poses.append((x, y, h))
        if waited > patience:
            return end(f"blocked: no path for {waited} steps in a row")
    return end("")


class AStarRobot:
    """``astar-replan`` or ``astar-once`` as a planner among moving obstacles (``astar-replan``'s
    static ``plan``, on what it senses, is :class:`~qnav.planners.sensed.AStarReplanPlanner`'s).

    Args:
        name: :data:`REPLAN` or :data:`ONCE`.
        corner_cutting: its corner rule (and the reference's).
        steps_per_side: the step budget when a run is given none.
        known: what it knows of the static map at the start (:func:`run_astar`).
    """

    def __init__(
        self, name: str = REPLAN, corner_cutting: bool = False, steps_per_side: int = 4, known: str = "full"
    ) -> None:
        self.name = name
        self.replan = name == REPLAN
        self.corner_cutting = bool(corner_cutting)
        self.steps_per_side = steps_per_side
        self.known = check_known(known)

    def run(
        self,
        schedule: ObstacleSchedule,
        heading: int = 0,
        *,
        max_steps: int | None = None,
        astar_length: float | None = None,
    ) -> PlanResult:
        """One run on ``schedule`` from its start facing ``heading`` (:func:`run_astar`)."""
        return run_astar(
            schedule,
            heading,
            replan=self.replan,
            max_steps=max_steps,
            astar_length=astar_length,
            corner_cutting=self.corner_cutting,
            steps_per_side=self.steps_per_side,
            known=self.known,
        ).on_map(schedule.grid)
