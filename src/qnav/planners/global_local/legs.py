"""The Python side of one ``global-local`` plan (:class:`LegLoop`): the compiled loop's state
and output buffers (:func:`~.kernel.drive_legs`), the route follower where the loop hands a leg
back (:func:`~.recovery.follow_route`), and the run's steps and counts into its result."""

from __future__ import annotations

import math

import numpy as np

from qnav.planners.drive import Status
from qnav.planners.global_local.kernel import (
    ALIGN,
    BUDGET,
    GX,
    GY,
    LEG_CAP,
    MAX_REPLANS,
    MAX_REVISITS,
    N_CFG,
    RULE,
    SHORTEST,
    STALL,
    K,
    LegStatus,
    arrive,
    drive_legs,
    failure_row,
    leg_cap,
    lengths_left,
)
from qnav.planners.global_local.recovery import follow_route
from qnav.planners.global_local.sensing import NOTHING_TO_SENSE, SensedRoute
from qnav.planners.global_local.waypoints import WaypointCode
from qnav.planners.result import Decisions
from qnav.planners.slots import (
    ALIGNED,
    AT,
    BEST,
    BY_NETWORK,
    BY_RULE,
    BY_TABLE,
    EXPANSIONS,
    FALLBACKS,
    LEG_I,
    LEG_STATUS,
    LENGTH,
    LOOPS,
    N_FAILED,
    N_FAILED_COLS,
    N_PLAN,
    N_WAYPOINTS,
    REPLANS,
    SINCE,
    SPACING,
    STALLED_AT,
    STEPS,
    TURNS,
    VETOES,
    H,
    X,
    Y,
)
from qnav.robot.headings import Heading

#: What :meth:`LegLoop.follow` returns when a newly seen wall cut the route on its way.
CUT = "cut"


class LegLoop:
    """One ``global-local`` plan's compiled state and output buffers (the Python side of
    :func:`~.kernel.drive_legs`): the settings, the route, the robot's pose and progress (a
    plan's slots of :mod:`qnav.planners.slots`), every step's pose and action, and the run's
    counts, written into ``out`` by :meth:`finish`.

    Args:
        planner: the :class:`~.planner.GlobalLocalPlanner` (its settings and its hybrid drive
            ``local``).
        grid, astar, room: the map, its :class:`~qnav.planners.astar.AStar` and, for the
            clearance rule, its clearance.
        pose, goal: the start ``(x, y, heading)`` and the goal; budget: the plan's step budget.
        route, to_go: the first A* route (int64 ``(n, 2)``) and its length left from each cell.
        out: the result whose ``waypoints``, ``recoveries`` and ``recovery_cells`` it fills as
            it goes (the rest at :meth:`finish`).
        sensed: on a map the robot learns as it drives, its knowledge and D* Lite (``astar``
            is then unused: the waypoints and repairs read the known map); ``None``: known.
    """

    def __init__(
        self, planner, grid, astar, room, pose, goal, budget, route, to_go, out, sensed=None
    ) -> None:  # type: ignore[no-untyped-def]
        local = planner.local
        self.planner, self.grid, self.out = planner, grid, out
        self.policy, self.rules, self.view = local.policy(), local.rules(), local.map_view(grid)
        self.sensed: SensedRoute | None = sensed
        if sensed is None:
            self.free = np.ascontiguousarray(grid.free, dtype=np.bool_)
            self.space = astar.search_space()  # for the local repairs inside the compiled loop
            self.km = NOTHING_TO_SENSE
        else:  # the known map's, updated in place as the robot senses
            self.free, self.space, self.km = sensed.km.passable, sensed.space, sensed.km
        self.room = np.zeros((1, 1)) if room is None else np.ascontiguousarray(room, dtype=np.float64)
        self.budget = int(budget)
        cap = leg_cap(planner.spacing)
        self.mem = local.leg_memory(min(self.budget, cap), empty=True)  # drive_legs keeps it empty
        self.cfg = np.zeros(N_CFG, dtype=np.int64)
        cfg = self.cfg
        cfg[RULE], cfg[K] = int(WaypointCode[planner.waypoints.name]), planner.spacing
        cfg[STALL] = -1 if planner.stall_budget is None else planner.stall_budget
        cfg[ALIGN], cfg[MAX_REVISITS], cfg[BUDGET] = int(planner.align), local.max_revisits, self.budget
        cfg[MAX_REPLANS], cfg[GX], cfg[GY] = planner.max_replans, goal[0], goal[1]
        cfg[SHORTEST], cfg[LEG_CAP] = int(planner.shortest), cap
        self.route = route
        self.to_go = to_go
        self.st = np.zeros(N_PLAN, dtype=np.int64)
        self.st[X], self.st[Y], self.st[H] = pose
        self.st[SPACING] = planner.spacing
        self.fl = np.array([0.0, self.to_go[0], math.inf])  # LENGTH, BEST, STALLED_AT
        self.poses = np.empty((self.budget + 1, 3), dtype=np.int64)
        self.poses[0] = pose
        self.actions = np.empty(max(self.budget, 1), dtype=np.int64)
        self.waypoints = np.empty((64, 2), dtype=np.int64)
        self.replan_cells = np.empty((self.budget + 1, 2), dtype=np.int64)
        self.failed = np.empty((16, N_FAILED_COLS), dtype=np.int64)
        self.recovery_steps = 0
        self._wrote = 0  # waypoints already in out.waypoints

    def pose(self) -> tuple[int, int, int]:
        x, y, h = self.st[X : H + 1].tolist()
        return (x, y, h)

    def drive(self) -> LegStatus:
        """:func:`~.kernel.drive_legs` from the current state (see :class:`~.kernel.LegStatus`
        for what it hands back)."""
        status, self.route, self.to_go, self.waypoints, self.failed = drive_legs(
            (self.policy, self.rules, self.view),
            (self.free, self.room, self.space, self.km),
            self.route,
            self.to_go,
            (self.cfg, self.st, self.fl),
            self.failed,
            self.mem,
            (self.poses, self.actions, self.waypoints, self.replan_cells),
        )
        n = int(self.st[N_WAYPOINTS])
        self.out.waypoints.extend(map(tuple, self.waypoints[self._wrote : n].tolist()))
        self._wrote = n
        return LegStatus(status)

    def leg_reason(self, record: np.ndarray | None = None) -> str:
        """Why a policy drive stopped short (as :meth:`LearnedPlanner.drive` says it): the last
        leg, or a failure ``record``."""
        status, stall, most, _cells, entered, x, y, h = (
            self.st[LEG_STATUS:] if record is None else record[5:]
        ).tolist()
        if status == Status.STALL:
            return f"stall: {stall} steps without getting nearer the goal"
        if status == Status.LOOP:
            return f"loop: pose {(x, y, Heading(h).name.lower())} entered {entered} times"
        return f"step budget: {most} steps without reaching the goal"

    def failure(self) -> str:
        """The reason the drive the last leg would repeat failed with."""
        st = self.st
        i = int(st[LEG_I])
        row = failure_row(self.failed, st[N_FAILED], st[X], st[Y], st[H], self.route[i, 0], self.route[i, 1])
        return self.leg_reason(self.failed[row])

    def follow(self) -> str:
        """The route follower from ``route[AT]`` to the last leg's waypoint (a recovery);
        returns its reason (``""``: it got there, and the progress rules are applied)."""
        x, y, h = self.pose()
        at, i = int(self.st[AT]), int(self.st[LEG_I])
        self.out.waypoints.append((int(self.route[i, 0]), int(self.route[i, 1])))
        self.out.recoveries += 1
        self.out.recovery_cells.append((x, y))
        cells = list(map(tuple, self.route[at : i + 1].tolist()))
        if self.sensed is None:
            reason = self._follow((x, y, h), cells)
        else:  # cell by cell, sensing after each: a newly seen wall may cut the route
            reason = ""
            for j in range(len(cells) - 1):
                reason = self._follow(self.pose(), cells[j : j + 2])
                if reason:
                    return reason
                if self.sensed.sense(cells[j + 1]) and self.sensed.cut(self.route, at):
                    return CUT
        if not reason:
            arrive(self.st, self.fl, self.to_go, i, self.planner.spacing)
        return reason

    def _follow(self, pose: tuple[int, int, int], cells: list) -> str:  # type: ignore[type-arg]
        """The route follower from ``pose`` along ``cells``, its steps added to the run's."""
        used = int(self.st[STEPS])
        leg = follow_route(self.grid, pose, cells, self.budget - used, self.planner.corner_cutting)
        n = len(leg.actions)
        if n:
            self.actions[used : used + n] = leg.actions
            self.poses[used + 1 : used + n + 1] = leg.poses[1:]
        self.st[STEPS] = used + n
        self.recovery_steps += n
        self.st[TURNS] += leg.turns
        self.fl[LENGTH] += leg.length
        self.st[X], self.st[Y], self.st[H] = leg.poses[-1]
        return leg.reason

    def reroute(self) -> bool:
        """A newly seen wall cut the route: D* Lite's route from where the robot stands
        replaces it, a replan that resets the progress rules (the route is new, and longer:
        the old distances to go say nothing of it). False if D* Lite has none (a bug)."""
        assert self.sensed is not None
        st, fl = self.st, self.fl
        x, y, _h = self.pose()
        route = self.sensed.reroute((x, y))
        if route.shape[0] == 0:
            return False
        self.route, self.to_go = route, lengths_left(route, 0.0)
        if st[REPLANS] >= self.replan_cells.shape[0]:
            self.replan_cells = np.concatenate([self.replan_cells, np.empty_like(self.replan_cells)])
        self.replan_cells[st[REPLANS]] = (x, y)
        st[REPLANS] += 1
        st[AT], st[SPACING], st[SINCE] = 0, self.planner.spacing, 0
        fl[BEST], fl[STALLED_AT] = self.to_go[0], math.inf
        return True

    def finish(self, out) -> None:  # type: ignore[no-untyped-def]
        """The run's poses, cells, actions and counts into ``out``."""
        self.planner.local.table_left_empty()  # every leg of drive_legs forgot its poses
        st, n = self.st, int(self.st[STEPS])
        poses = self.poses[: n + 1]
        out.poses = list(map(tuple, poses.tolist()))
        moved = np.ones(n + 1, dtype=bool)
        moved[1:] = (poses[1:, :2] != poses[:-1, :2]).any(axis=1)
        out.path = list(map(tuple, poses[moved, :2].tolist()))
        out.actions = self.actions[:n].tolist()
        out.turns = int(st[TURNS])
        out.fallbacks = int(st[FALLBACKS])
        out.loops = int(st[LOOPS])
        out.replans = int(st[REPLANS])
        out.replan_cells = list(map(tuple, self.replan_cells[: out.replans].tolist()))
        out.expansions += int(st[EXPANSIONS])
        out.recovery_steps = self.recovery_steps
        out.aligned_steps = int(st[ALIGNED])
        out.decisions = Decisions(
            table=int(st[BY_TABLE]),
            network=int(st[BY_NETWORK]),
            rule=int(st[BY_RULE]),
            escape=int(st[LOOPS]),
            route=self.recovery_steps + int(st[ALIGNED]),
            vetoes=int(st[VETOES]),
        )
