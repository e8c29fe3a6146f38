"""The one timing of a plan: wall time around a planner's ``plan`` call, the same for every
planner (A* included), so ``evaluate``'s ``seconds_per_plan`` and ``qnav bench plan`` measure
the same thing. A planner's own ``PlanResult.seconds`` is left as it reports it.

No time reported includes numba's compilation: :func:`timed_plan` leaves out the seconds spent
compiling inside its window (:func:`qnav.compiling.compile_seconds`), and :func:`warm_up` plans
once on a small map so that a planner's kernels are compiled (or loaded from the cache) before
the plan whose own ``seconds`` a command reports."""

from __future__ import annotations

import time
from typing import Protocol

import numpy as np

from qnav.compiling import compile_seconds
from qnav.planners.result import PlanResult
from qnav.world.grid import Cell, Grid

#: The warm-up map: a 12x12 room with a wall across most of it, so a plan from one corner to the
#: other turns, follows the wall and goes round its end (every kernel of a drive and a search).
WARM_MAP = np.ones((12, 12), dtype=bool)
WARM_MAP[[0, -1], :] = WARM_MAP[:, [0, -1]] = False
WARM_MAP[6, 1:9] = False


class _Plans(Protocol):
    def plan(self, grid: Grid, start: Cell, goal: Cell, heading: int = 0) -> PlanResult: ...


def timed_plan(
    planner: _Plans, grid: Grid, start: Cell, goal: Cell, heading: int
) -> tuple[PlanResult, float]:
    """``planner.plan(grid, start, goal, heading)`` and its wall time in seconds, compilation
    during the call left out."""
    c0 = compile_seconds()
    t0 = time.perf_counter()
    result = planner.plan(grid, start, goal, heading)
    took = time.perf_counter() - t0
    return result, max(took - (compile_seconds() - c0), 0.0)


def warm_up(planner: _Plans) -> None:
    """Plan once on a small walled room (the result is dropped), so that the kernels ``planner``
    uses are compiled or loaded from the cache before a timed plan."""
    planner.plan(Grid(WARM_MAP.copy(), name="warm-up"), (1, 1), (10, 10), 0)
