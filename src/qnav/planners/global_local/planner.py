"""The ``global-local`` planner (:class:`GlobalLocalPlanner`) and its result
(:class:`GlobalLocalResult`); the rules: :mod:`qnav.planners.global_local`."""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from qnav.errors import ArgumentError
from qnav.learn.model import Model
from qnav.planners.astar import AStar
from qnav.planners.global_local.kernel import LegStatus, lengths_left
from qnav.planners.global_local.legs import CUT, LegLoop
from qnav.planners.global_local.recovery import pose_text
from qnav.planners.global_local.sensing import SensedRoute
from qnav.planners.global_local.settings import NAME, GlobalLocalSettings, WaypointRule
from qnav.planners.global_local.walking import run_walking
from qnav.planners.global_local.waypoints import clearance
from qnav.planners.learned import LearnedPlanner, check_query
from qnav.planners.result import Decisions, PlanResult
from qnav.planners.sensed import drive_budget
from qnav.planners.slots import LEG_I, LENGTH, SINCE
from qnav.robot.actions import Action
from qnav.robot.headings import Heading
from qnav.robot.knowledge import check_known, check_radius
from qnav.robot.sensing import WINDOW_RADIUS
from qnav.world.grid import Cell, Grid
from qnav.world.obstacle_schedule import ObstacleSchedule

#: The planner with the SCP's goal-seeking rule driving between the waypoints (no learning).
RULE_NAME = "global-rule"

#: The least step budget of a run, per cell of its first route (a maze route can be far longer
#: than the map's sides; recoveries take up to 4 actions a cell).
STEPS_PER_ROUTE_CELL = 8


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
        if self.moving:  # a run among obstacles has the moving set of keys (PlanResult.to_dict)
            return d
        for key in ("route", "waypoints", "replan_cells", "recovery_cells"):
            d[key] = [list(c) for c in d[key]]
        d |= {"policy_share": self.policy_share, "recovery_share": self.recovery_share}
        d["align_share"] = self.align_share
        return d


class GlobalLocalPlanner:
    """A* waypoints driven by the hybrid policy; see :mod:`qnav.planners.global_local`.

    Args:
        model: a trained model with the network trained on its Q-table (as the hybrid needs).
        local, known, sense_radius: below; every other keyword is a setting by name
            (``spacing``, ``stall_budget``, ``max_replans``, ``steps_per_side``,
            ``max_revisits``, ``recover``, ``waypoints``, ``align``, ``shortest``), checked by
            :class:`~.settings.GlobalLocalSettings` (which says what each does); ``settings``
            holds them, and each is an attribute too.
        local: who drives between waypoints: ``"hybrid"`` (the learned policy, ``global-local``)
            or ``"rule"`` (the SCP's goal-seeking rule, no learning: ``global-rule``, which
            needs no trained model, only its settings).
        known: what the robot knows of the map at the start: ``"full"``, or ``"sensed"`` (none
            of it: it learns the map through its window as it drives, its route from D* Lite
            over what it knows, :mod:`.sensing`); sense_radius: that window's radius.
    """

    name = NAME

    def __init__(
        self,
        model: Model,
        *,
        local: str = "hybrid",
        known: str = "full",
        sense_radius: int = WINDOW_RADIUS,
        **chosen: Any,
    ) -> None:
        names = [f.name for f in dataclasses.fields(GlobalLocalSettings)]
        unknown = [key for key in chosen if key not in names]
        if unknown:
            raise ArgumentError(f"{NAME}: no setting {unknown[0]!r} (its settings: {', '.join(names)})")
        self.settings = settings = GlobalLocalSettings(**chosen)
        self.spacing, self.stall_budget = settings.spacing, settings.stall_budget
        self.max_replans, self.steps_per_side = settings.max_replans, settings.steps_per_side
        self.recover, self.waypoints, self.align = settings.recover, settings.waypoints, settings.align
        self.shortest = settings.shortest
        if local not in ("hybrid", "rule"):
            raise ArgumentError(f"{NAME}: the local driver {local!r} is not one of hybrid, rule")
        self.name = NAME if local == "hybrid" else RULE_NAME
        self.known, self.sense_radius = check_known(known), check_radius(sense_radius)
        if local == "hybrid" and model.network is None:
            raise ArgumentError(
                f"{NAME}: this model has no network trained on its Q-table (the hybrid policy that "
                "drives between waypoints); run the hybrid pipeline first"
            )
        # The legs' drive has the route and its stall budget instead of the reactive memory.
        self.local = LearnedPlanner(
            model, local, settings.max_revisits, settings.steps_per_side, cell_memory=False, stale_sides=None
        )
        #: The model's move rule (the route follower's steps follow it).
        self.corner_cutting = model.config.learning.corner_cutting
        self._maps: dict[str, tuple[AStar, np.ndarray | None]] = {}

    def route_search(self, grid: Grid) -> tuple[AStar, np.ndarray | None]:
        """The map's A* (kept for the next plan on the same map) and, for the clearance rule,
        its clearance (one map at a time: A*'s work arrays are map-sized)."""
        key = grid.digest()
        if key not in self._maps:
            room = clearance(grid.free) if self.waypoints is WaypointRule.CLEARANCE else None
            self._maps = {key: (AStar(grid, 8, self.corner_cutting), room)}
        return self._maps[key]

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
        found = astar.plan(start, goal)  # sensing, the true optimum only: the yardstick
        pose = (start[0], start[1], int(heading) % 8)
        sensed = None
        if self.known == "sensed":
            sensed = SensedRoute(grid, start, goal, self.sense_radius, self.corner_cutting)
            route = sensed.route()
            if room is not None:  # the clearance of the known map at the start
                room = clearance(sensed.km.passable)
        else:
            route = np.array(found.path, dtype=np.int64).reshape(-1, 2)
        out = GlobalLocalResult(
            self.name,
            False,
            [start],
            poses=[pose],
            expansions=0 if sensed else found.expansions,
            route=list(map(tuple, route.tolist())),
            decisions=Decisions(route=0),
            resolution=grid.resolution,  # for length_m
        )
        if sensed is not None:
            out.astar_length = found.length
        if route.shape[0] == 0 or (sensed is None and not found.success):
            out.reason = found.reason if sensed is None else self._unknown_way(grid, start, goal)
            return self._finish(out, t0, sensed)
        if max_steps is None:
            budget = max(budget, math.ceil(STEPS_PER_ROUTE_CELL * found.length) if found.success else 0)
            if sensed is not None:
                budget = max(budget, drive_budget(grid, self.steps_per_side))
        loop = LegLoop(
            self, grid, astar, room, pose, goal, budget, route, lengths_left(route, 0.0), out, sensed
        )
        while True:
            status = loop.drive()
            if status == LegStatus.CUT:
                if loop.reroute():
                    continue
                out.reason = self._unknown_way(grid, loop.pose()[:2], goal)
                break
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
            elif status == LegStatus.REPEAT:  # the route follower takes the leg
                reason = loop.follow()
                if loop.pose()[:2] == goal:  # there, even if it stopped short there
                    break
                if reason == CUT:
                    if loop.reroute():
                        continue
                    reason = self._unknown_way(grid, loop.pose()[:2], goal)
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
        return self._finish(out, t0, sensed)

    def run(
        self,
        schedule: ObstacleSchedule,
        heading: int = 0,
        *,
        max_steps: int | None = None,
        astar_length: float | None = None,
    ) -> GlobalLocalResult:
        """One run among the moving obstacles of ``schedule`` from its start facing ``heading``
        (:mod:`.walking`); the budget ``max_steps``, else
        :func:`~qnav.planners.sensed.drive_budget` (every robot's among obstacles)."""
        grid = schedule.grid
        budget = max_steps if max_steps is not None else drive_budget(grid, self.steps_per_side)
        pose = (schedule.start[0], schedule.start[1], int(heading) % 8)
        out = GlobalLocalResult(
            self.name, False, [schedule.start], poses=[pose], decisions=Decisions(route=0)
        )
        return run_walking(self, schedule, heading, budget, astar_length, out).on_map(schedule.grid)

    @staticmethod
    def _unknown_way(grid: Grid, cell: Cell, goal: Cell) -> str:
        return f"not connected: no path from {cell} to {goal} on what is known of {grid.name}"

    @staticmethod
    def _finish(out: GlobalLocalResult, t0: float, sensed: SensedRoute | None = None) -> GlobalLocalResult:
        if sensed is not None:  # what a robot that learns its map adds
            out.expansions += sensed.expansions
            out.seen = sensed.seen()
        out.seconds = time.perf_counter() - t0
        return out
