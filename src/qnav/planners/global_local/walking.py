"""``global-local`` among moving obstacles (:meth:`~.planner.GlobalLocalPlanner.run`): the same
split as on a still map, the route from a search over what the robot believes of the static
map and the learned policy driving from waypoint to waypoint behind the SCP shield, one action
per time step, the obstacles taking their step after each (as every robot of
:mod:`qnav.evaluate.moving`; the robot senses them only through its 5x5 window).

What the robot believes (:class:`~.belief.Belief`): the static map (``known="full"``), or (``"sensed"``)
every cell free until its window showed it, then free once it was ever seen free, else a wall.
A cell free in that belief that the window shows blocked now is a moving obstacle: a
*temporary* block, which the route search avoids only when the robot must decide around it
(the obstacles move: a route planned around where they were is a detour around nothing). A
walker that stood still in the window long enough passes for a wall; when no route is left on
the belief, the search takes the walls out of sight for free and the robot goes to look
(:meth:`~.belief.Belief.route`).

Each step, in order:

- **Walls**: in sensed mode, a newly seen wall that cuts the route left gives a new route, A*
  on the belief from where the robot stands (``replans`` counts it); so does a route cell in
  the window that the belief holds a wall (a route planned through a doubtful wall, one seen
  blocked only briefly, that the window shows blocked again).
- **An obstacle on the leg**: a route cell between the robot and its waypoint (or a side cell
  of a diagonal step there) blocked now. The robot compares the route round the obstacles it
  senses (A* on the belief minus them) with the route through them (A* on the belief): if the
  way round is at most :data:`DETOUR_SLACK` cells longer it takes it (a replan); else it goes
  on along its route up to the obstacle and **waits** there (a stop, no length) while the move
  to its next route cell is blocked, and after ``patience`` waits in a row (4 ticks of obstacle
  motion, at least 8 steps: the A* robots' rule) takes the way round if there is one, else
  waits on. Waiting costs steps, not length: an obstacle that steps aside in
  a tick or two is cheaper to wait for than a detour. After ``4 * patience`` waits with no way
  round it **gives way**: the obstacle may be one it holds in (a walker that can leave its
  corridor or room only by the robot's cell), so it backs off
  :data:`~.give_way.GIVE_WAY_CELLS` cells the way it came (waiting while a walker stands on
  it), holds still until ``2 * patience`` steps have passed, and goes on from there. Giving way
  again where it gave way before (within the window's radius of that cell) doubles both, up to
  :data:`~.give_way.GIVE_WAY_DOUBLINGS` times (:mod:`.give_way`): a walker held in a long
  one-cell corridor can come out only once the robot has left the whole corridor, and the
  robot cannot see how long it is.
- **An obstacle in sight, none on the leg**: while the window shows a moving obstacle and the
  robot stands on its route, the route follower takes the step (below): a policy trained on a
  still world swerves from an obstacle beside its way, stalls and replans, which drove 10% more
  length than the route follower on room-32-32-4 (30 pairs, docs/results.md).
- **Turn first**: toward the waypoint's bearing, one turn a step, the turns the shield allows
  (as on a still map, :func:`~.recovery.align_turns`).
- **The policy drives** one step toward the waypoint (the next by the ``sight`` rule on the
  belief, at most ``spacing`` cells on) in the live world: a leg is one
  :class:`~qnav.planners.drive.DriveRun` stepped once per time step, its stall budget and loop
  rule the still map's. A leg that stalls or loops is a replan: from the route cell the robot
  stands on, else A* from there; the spacing halves (down to 1) and is ``spacing`` again at the
  next waypoint reached. A leg at spacing 1 that fails from where it failed before is taken by
  the route follower: turn to face the next route cell, then forward if the window shows the
  move free (else a wait).

Who decided: the policy's steps as on a still map; ``route`` counts the turns first, the route
follower's steps and the waits (the global layer's), so the counts sum to the steps. Every
move goes through the shield (the policy) or a free-move test on the live world (the route
follower), so no run collides. ``seen`` (sensed) is the share of the static map's free cells
the window covered along the path, as for the A* robots.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from qnav.planners.drive import DriveRun, Status
from qnav.planners.global_local.belief import Belief
from qnav.planners.global_local.give_way import backoff
from qnav.planners.global_local.kernel import leg_cap
from qnav.planners.global_local.recovery import align_turns
from qnav.planners.global_local.sensing import route_cut
from qnav.planners.global_local.waypoints import WaypointCode, next_waypoint
from qnav.planners.replanning import finish_run, static_optimum, turn_toward
from qnav.planners.result import Decisions
from qnav.planners.slots import BY_NETWORK, BY_RULE, BY_TABLE, LOOPS, VETOES
from qnav.robot.actions import Action
from qnav.robot.headings import DIAGONAL_COST, N_HEADINGS, heading_towards
from qnav.robot.knowledge import seen_along
from qnav.robot.map_arrays import MapSet
from qnav.robot.motion import can_advance
from qnav.robot.moving_map_arrays import LiveMaps
from qnav.robot.sensing import WINDOW_RADIUS
from qnav.world.grid import Cell
from qnav.world.obstacle_schedule import ObstacleSchedule

#: The most a way round the sensed obstacles may be longer (cells) than the way through them
#: for the robot to take it rather than wait: a step aside, not a detour.
DETOUR_SLACK = 2.0


def patience(period: int) -> int:
    """Waits in a row before the robot takes a longer way round: 4 ticks of obstacle motion, at
    least 8 steps (the A* robots' ``wait_budget``)."""
    return max(8, 4 * int(period))


def _length(route: np.ndarray) -> float:
    d = np.abs(np.diff(route, axis=0))
    return float(np.where((d[:, 0] > 0) & (d[:, 1] > 0), DIAGONAL_COST, 1.0).sum())


class WalkingRun:
    """One run of ``planner`` (a :class:`~.planner.GlobalLocalPlanner`) on ``schedule``; see the
    module docstring. :meth:`result` drives it to the end."""

    def __init__(self, planner: Any, schedule: ObstacleSchedule, heading: int, budget: int) -> None:
        self.planner, self.schedule, self.budget = planner, schedule, int(budget)
        grid, cc = schedule.grid, bool(planner.corner_cutting)
        self.cc = cc
        self.live = LiveMaps(MapSet.build([grid], cc), schedule, cc)
        local = planner.local
        self.policy, self.rules = local.policy(), local.rules()
        self.leg_cap = leg_cap(planner.spacing)
        self.mem = local.leg_memory(min(self.budget, self.leg_cap))
        self.patience = patience(schedule.period)
        self.belief = Belief(grid, planner.known, cc, self.patience)
        self.x, self.y = schedule.start
        self.h = int(heading) % N_HEADINGS
        self.goal = schedule.goal
        self.belief.sense(self.live.free, (self.x, self.y))
        self.route = self.belief.route((self.x, self.y), self.goal, avoid=False)
        self.at = 0  # the route index of the leg's start (the robot stood there)
        self.spacing = planner.spacing
        self.leg: DriveRun | None = None
        self.wp = 0  # the leg's waypoint (a route index)
        self.leg_start: tuple[int, int, int, int] | None = None
        self.failed: set[tuple[int, int, int, int]] = set()
        self.follow = False  # the route follower takes the next route cell
        self.waited = 0
        # Giving way: the cells still to back off to, then the steps to hold still there.
        self.retreat: list[Cell] = []
        self.hold = 0
        self.gave_way_at: Cell | None = None  # where it last began giving way, and how often there
        self.gave_way_times = 0
        self.poses = [(self.x, self.y, self.h)]
        self.cells = [(self.x, self.y)]
        self.length = 0.0
        self.counts = dict.fromkeys(("table", "network", "rule", "escape", "vetoes"), 0)
        self.route_steps = self.waits = self.turns = self.replans = self.collisions = 0
        self.aligned = self.recovery_steps = self.recoveries = 0
        self.waypoints: list[Cell] = []
        self.replan_cells: list[Cell] = []
        self.recovery_cells: list[Cell] = []

    # -- the global layer ----------------------------------------------------------------------
    def _new_route(self, route: np.ndarray) -> None:
        self._end_leg()
        self.route, self.at, self.wp = route, 0, 0
        self.replans += 1
        self.replan_cells.append((self.x, self.y))

    def _end_leg(self) -> None:
        """Stop the leg being driven (its counts join the run's)."""
        run = self.leg
        if run is not None:
            for key, slot in (("table", BY_TABLE), ("network", BY_NETWORK), ("rule", BY_RULE)):
                self.counts[key] += run.count(slot)
            self.counts["escape"] += run.count(LOOPS)
            self.counts["vetoes"] += run.count(VETOES)
        self.leg = None

    def _on_route(self) -> int:
        """The route index of the robot's cell from the leg's start on (to its waypoint), else -1."""
        assert self.route is not None
        end = min(max(self.wp, self.at), self.route.shape[0] - 1)
        for j in range(end, self.at - 1, -1):
            if self.route[j, 0] == self.x and self.route[j, 1] == self.y:
                return j
        return -1

    def _leg_blocked(self) -> bool:
        """Whether an obstacle sensed now stands on the route from the robot to its waypoint."""
        assert self.route is not None
        j = self._on_route()
        lo = j if j >= 0 else self.at
        hi = max(self.wp, lo + 1) if self.leg is not None else lo + self.planner.spacing
        part = self.route[lo : min(hi, self.route.shape[0] - 1) + 1]
        return bool(route_cut(part, 1 if j >= 0 else 0, ~self.belief.blocked_now, self.cc))

    def _next_blocked(self) -> bool:
        """Whether the move to the next route cell is blocked now (True off the route)."""
        assert self.route is not None
        j = self._on_route()
        if j < 0 or j + 1 >= self.route.shape[0]:
            return True
        return bool(route_cut(self.route[j : j + 2], 0, ~self.belief.blocked_now, self.cc))

    def _walled_in_sight(self) -> bool:
        """Whether the route ahead, as far as the window reaches, crosses a cell believed a wall.
        A route planned through a doubtful wall (:meth:`~.belief.Belief.route`) meets it here
        when the window shows the wall again: no new wall, but the route is cut all the same.
        From the robot's route cell (else the leg's start): a route steps one cell at a time, so
        it leaves the window within ``WINDOW_RADIUS + 1`` cells."""
        assert self.route is not None
        j = self._on_route()
        start = j if j >= 0 else self.at
        ahead = self.route[start : start + WINDOW_RADIUS + 2]
        far = np.abs(ahead - (self.x, self.y)).max(axis=1) > WINDOW_RADIUS
        end = int(np.argmax(far)) if far.any() else ahead.shape[0]
        return bool(route_cut(ahead[:end], 0, self.belief.static, self.cc))

    def _around(self) -> bool:
        """An obstacle blocks the leg: take the way round (True) or wait (False)."""
        here = (self.x, self.y)
        way = self.belief.route(here, self.goal, avoid=True)
        if way is None:
            return False
        through = self.belief.route(here, self.goal, avoid=False)
        short = through is not None and _length(way) <= _length(through) + DETOUR_SLACK
        if short or self.waited >= self.patience:
            self._new_route(way)
            return True
        return False

    # -- one step ------------------------------------------------------------------------------
    def _act(self, action: int, by_route: bool) -> None:
        """Account one executed action (the move itself is done by the caller)."""
        if by_route:
            self.route_steps += 1
        if action == Action.STOP:
            self.waits += 1
            self.waited += 1
        else:
            self.waited = 0
            if action != Action.FORWARD:
                self.turns += 1

    def _moved_to(self, x: int, y: int, h: int) -> None:
        if (x, y) != (self.x, self.y):
            self.length += DIAGONAL_COST if (x != self.x and y != self.y) else 1.0
            self.cells.append((x, y))
        self.x, self.y, self.h = x, y, h
        self.poses.append((x, y, h))

    def _wait(self) -> None:
        if self.leg is not None:  # the leg is given up where it stands
            self._end_leg()
            self._resync()
        self._act(Action.STOP, True)
        self.poses.append((self.x, self.y, self.h))

    def _resync(self) -> None:
        """After a leg ended short: the route index the robot stands on, else a route from there."""
        j = self._on_route()
        if j >= 0:
            self.at = j
            return
        way = self.belief.route((self.x, self.y), self.goal, avoid=True)
        way = way if way is not None else self.belief.route((self.x, self.y), self.goal, avoid=False)
        if way is not None:
            self._new_route(way)

    def _give_way(self) -> bool:
        """Start giving way (True) after ``4 * patience`` waits in a row with no way round: the
        obstacle it waits for may be one it holds in (a walker that can leave a corridor only
        by the robot's cell), so back off along the cells it came by, then hold still a while."""
        if self.waited < 4 * self.patience or len(self.cells) < 2:
            return False
        self._end_leg()
        here, last = (self.x, self.y), self.gave_way_at
        again = last is not None and max(abs(here[0] - last[0]), abs(here[1] - last[1])) <= WINDOW_RADIUS
        self.gave_way_times = self.gave_way_times + 1 if again else 0
        if not again:
            self.gave_way_at = here
        self.retreat, self.hold = backoff(self.cells, self.gave_way_times, self.patience)
        return True

    def _giving_way_step(self) -> None:
        """One step of giving way: toward the next cell to back off to (waiting while a walker
        stands there), then holding still; every step counts against the hold, and at its end a
        route from where it stands."""
        while self.retreat and self.retreat[0] == (self.x, self.y):
            self.retreat.pop(0)
        if self.retreat:
            tx, ty = self.retreat[0]
            want = int(heading_towards(tx - self.x, ty - self.y))
            if self.h != want:
                action = turn_toward(self.h, want)
                self._act(action, True)
                self._moved_to(self.x, self.y, (self.h + action.rotation) % N_HEADINGS)
                return
            if can_advance(self.live.free, self.x, self.y, self.h, self.cc):
                self._act(Action.FORWARD, True)
                self._moved_to(tx, ty, self.h)
                self.hold -= 1
                return
        self._wait()
        self.hold -= 1
        if self.hold <= 0:
            self.waited = 0
            self._resync()

    def _follower_step(self) -> None:
        """The route follower: one action toward the next route cell (the robot stands on the
        route at ``at``)."""
        assert self.route is not None
        here = np.flatnonzero((self.route[:, 0] == self.x) & (self.route[:, 1] == self.y))
        if here.size == 0 or here[-1] == self.route.shape[0] - 1:  # off its route: a new one
            self.follow = False
            self._resync()
            r = self.route
            if r is None or self.at + 1 >= r.shape[0] or (r[self.at, 0], r[self.at, 1]) != (self.x, self.y):
                self._wait()
                return
        else:
            self.at = int(here[-1])
        nx, ny = (int(v) for v in self.route[self.at + 1])
        want = int(heading_towards(nx - self.x, ny - self.y))
        if self.h != want:
            action = turn_toward(self.h, want)
            self._act(action, True)
            self.recovery_steps += 1
            self._moved_to(self.x, self.y, (self.h + action.rotation) % N_HEADINGS)
        elif can_advance(self.live.free, self.x, self.y, self.h, self.cc):
            self._act(Action.FORWARD, True)
            self.recovery_steps += 1
            self._moved_to(nx, ny, self.h)
            self.at += 1
            self.follow = False
        else:
            self._wait()

    def _start_leg(self) -> bool:
        """The next waypoint, and the turn first toward it if one is due (True: it took this
        step)."""
        assert self.route is not None
        pl = self.planner
        self.wp = int(
            next_waypoint(
                int(WaypointCode.SIGHT), self.route, self.at, self.spacing, self.belief.static, _NO_ROOM
            )
        )
        tx, ty = (int(v) for v in self.route[self.wp])
        if pl.align:
            poses, actions = np.zeros((2, 3), np.int64), np.zeros(1, np.int64)
            h, n = align_turns(self.live.view, self.x, self.y, self.h, tx, ty, 1, poses, actions, 0)
            if n:
                self._act(int(actions[0]), True)
                self.aligned += 1
                self._moved_to(self.x, self.y, int(h))
                return True
        self.leg_start = (self.x, self.y, self.h, self.wp)
        if self.leg_start in self.failed and self.spacing == 1:
            self.follow = True
            self.recoveries += 1
            self.recovery_cells.append((self.x, self.y))
            return False
        self.waypoints.append((tx, ty))
        left = self.budget - (len(self.poses) - 1)
        self.leg = DriveRun(
            self.policy,
            self.rules,
            self.live.view,
            (self.x, self.y, self.h),
            (tx, ty),
            min(left, self.leg_cap),  # a leg at its cap ends; the next starts where it stopped
            pl.stall_budget,
            pl.local.max_revisits,
            self.mem,
            shortest=pl.shortest,
        )
        return False

    def _leg_step(self) -> None:
        """One step of the policy's leg, and what its end means for the route."""
        run = self.leg
        assert run is not None and self.route is not None
        before = run.steps
        status = run.step(1)
        if status == Status.COLLISION:  # the shield's promise broken
            self.collisions += 1
        if run.steps > before:
            action = int(self.mem.actions[run.steps - 1])
            self._act(action, False)
            self._moved_to(*run.pose)
        if status in (Status.RUNNING, Status.COLLISION):
            return
        self._end_leg()
        if status == Status.ARRIVED:
            self.at, self.spacing = self.wp, self.planner.spacing
            return
        if status == Status.STEP_BUDGET:
            return
        # Stalled or looped: remember it, replan from where the robot stands.
        assert self.leg_start is not None
        self.failed.add(self.leg_start)
        self.spacing = max(1, self.spacing // 2)
        self._resync()

    def step(self) -> str:
        """One time step (robot, then obstacles); a reason to stop (``""``: go on)."""
        if len(self.poses) - 1 >= self.budget:
            return f"step budget: {self.budget} steps without reaching the goal"
        if self.route is None:  # no way on what it believes: wait for the window to show one
            way = self.belief.route((self.x, self.y), self.goal, avoid=False)
            if way is not None:
                self._new_route(way)
        steps = len(self.poses)
        if self.hold > 0:
            self._giving_way_step()
        elif self.route is None or (self._leg_blocked() and not self._around() and self._next_blocked()):
            if self.route is not None and self._give_way():
                self._giving_way_step()
            else:
                self._wait()
        elif self.belief.blocked_now.any() and self._on_route() >= 0:  # an obstacle in sight
            self._end_leg()
            self.at = self._on_route()
            self._follower_step()
        elif self.leg is None and not self.follow and self._start_leg():
            pass  # a turn first took the step
        elif self.follow:
            self._follower_step()
        else:
            self._leg_step()
        if len(self.poses) == steps:  # a leg that ended without a step (it arrived, say)
            return ""
        self.live.advance((self.x, self.y))
        walled = self.belief.sense(self.live.free, (self.x, self.y))
        if self.route is not None and (
            (walled and route_cut(self.route, self.at, self.belief.static, self.cc))
            or self._walled_in_sight()
        ):
            way = self.belief.route((self.x, self.y), self.goal, avoid=False)
            if way is None:
                self._end_leg()
                self.route = None
            else:
                self._new_route(way)
        return ""

    def result(self, out: Any, astar_length: float, t0: float) -> Any:
        """Drive to the end; the run's figures into ``out``."""
        out.route = [] if self.route is None else list(map(tuple, self.route.tolist()))
        reason, idle = "", 0
        while (self.x, self.y) != self.goal and not reason and not self.collisions:
            steps = len(self.poses)
            reason = self.step()
            idle = idle + 1 if len(self.poses) == steps else 0
            if idle > 3:  # every call takes a step or ends a leg: a bug in qnav
                raise RuntimeError(f"global-local: no step taken at {(self.x, self.y, self.h)}")
        self._end_leg()
        if self.collisions:
            reason = f"collision: forward from {(self.x, self.y)}"
        out.path, out.poses, out.length = self.cells, self.poses, self.length
        out.steps = len(self.poses) - 1
        out.turns, out.waits, out.replans = self.turns, self.waits, self.replans
        out.collisions = self.collisions
        out.waypoints, out.replan_cells = self.waypoints, self.replan_cells
        out.recoveries, out.recovery_steps = self.recoveries, self.recovery_steps
        out.recovery_cells, out.aligned_steps = self.recovery_cells, self.aligned
        c = self.counts
        out.decisions = Decisions(
            c["table"], c["network"], c["rule"], c["escape"], self.route_steps, c["vetoes"]
        )
        if not self.belief.full:
            out.seen = seen_along(self.schedule.grid.free, self.cells)
        return finish_run(out, astar_length, reason, t0)


_NO_ROOM = np.zeros((1, 1))


def run_walking(
    planner: Any,
    schedule: ObstacleSchedule,
    heading: int,
    budget: int,
    astar_length: float | None,
    out: Any,
) -> Any:
    """One run of ``planner`` among the moving obstacles of ``schedule`` (module docstring)."""
    t0 = time.perf_counter()
    ref = static_optimum(schedule, bool(planner.corner_cutting)) if astar_length is None else astar_length
    if not math.isfinite(ref):
        start, goal = schedule.start, schedule.goal
        return finish_run(out, ref, f"not connected: no path from {start} to {goal} on the map", t0)
    return WalkingRun(planner, schedule, heading, budget).result(out, ref, t0)
