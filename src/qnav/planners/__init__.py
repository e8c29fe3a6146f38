"""Planners: A* (the yardstick) and, later, the learned planners. One interface:
``plan(grid, start, goal) -> PlanResult``."""

from __future__ import annotations

from qnav.planners.astar import AStar, astar
from qnav.planners.result import PlanResult

__all__ = ["AStar", "PlanResult", "astar"]
