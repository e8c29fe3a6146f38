"""Planners: A* (the yardstick), Dijkstra, the learned planners, global-local and the A* robots
among moving obstacles, each behind the registry (:mod:`qnav.planners.registry`). One interface:
``plan(grid, start, goal) -> PlanResult``."""

from __future__ import annotations

from qnav.planners.astar import AStar, astar
from qnav.planners.result import PlanResult

__all__ = ["AStar", "PlanResult", "astar"]
