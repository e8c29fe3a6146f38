"""The one timing of a plan: wall time around a planner's ``plan`` call, the same for every
planner (A* included), so ``evaluate``'s ``seconds_per_plan`` and ``qnav bench plan`` measure
the same thing. A planner's own ``PlanResult.seconds`` is left as it reports it."""

from __future__ import annotations

import time
from typing import Protocol

from qnav.planners.result import PlanResult
from qnav.world.grid import Cell, Grid


class _Plans(Protocol):
    def plan(self, grid: Grid, start: Cell, goal: Cell, heading: int = 0) -> PlanResult: ...


def timed_plan(
    planner: _Plans, grid: Grid, start: Cell, goal: Cell, heading: int
) -> tuple[PlanResult, float]:
    """``planner.plan(grid, start, goal, heading)`` and its wall time in seconds."""
    t0 = time.perf_counter()
    result = planner.plan(grid, start, goal, heading)
    return result, time.perf_counter() - t0
