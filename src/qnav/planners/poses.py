"""The poses of a plan, ``(x, y, heading)`` in cells and grid headings (0..7), for its exports."""

from __future__ import annotations

from collections.abc import Sequence

from qnav.planners.result import PlanResult
from qnav.robot.headings import heading_towards
from qnav.world.grid import Cell

__all__ = ["path_poses", "travel_poses"]


def travel_poses(cells: Sequence[Cell], start_heading: int = 0) -> list[tuple[int, int, int]]:
    """One ``(x, y, heading)`` pose per cell, facing the next cell (the last keeps the last
    direction; a single cell keeps ``start_heading``)."""
    poses, h = [], int(start_heading)
    for i, (x, y) in enumerate(cells):
        if i + 1 < len(cells):
            nx, ny = cells[i + 1]
            if (nx, ny) != (x, y):
                h = int(heading_towards(nx - x, ny - y))
        poses.append((int(x), int(y), h))
    return poses


def path_poses(result: PlanResult, start_heading: int = 0) -> list[tuple[int, int, int]]:
    """The ``(x, y, heading)`` poses of a plan: a learned planner's own, else one per cell facing
    the direction of travel (the last cell keeps the last direction)."""
    if result.poses:
        return [tuple(p) for p in result.poses]  # type: ignore[misc]
    return travel_poses(result.path, start_heading)
