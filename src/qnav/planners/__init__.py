"""Planners: A* (the yardstick), Dijkstra, the learned planners, global-local and the A* robots
among moving obstacles, each behind the registry (:mod:`qnav.planners.registry`). One interface:
``plan(grid, start, goal) -> PlanResult``."""

from __future__ import annotations

from qnav._lazy import lazy_exports

# Imported on first use: the registry's names and the command line need no compiled search.
# (The function ``astar`` is ``qnav.planners.astar.astar``: the package's ``astar`` is its module.)
_WHERE = {"AStar": "astar", "PlanResult": "result"}
__all__ = sorted(_WHERE)
__getattr__, __dir__ = lazy_exports(__name__, _WHERE)
