"""What every planner returns: a :class:`PlanResult` value."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

from qnav.world.grid import Cell


@dataclass
class PlanResult:
    """The outcome of one planning query.

    Attributes:
        planner: the planner's name (``"astar"``, ...).
        success: True only if the path reaches the goal.
        cells: the path as ``(x, y)`` cells from start to goal inclusive; on failure, the cells
            driven (learned planners, ``global-local``) or none (search planners).
        length: path length in cells (1 per orthogonal step, sqrt(2) per diagonal); ``inf`` on failure.
        expansions: nodes taken off the open list (search planners), else 0.
        seconds: wall time of the query.
        reason: why it failed (``""`` on success): a short tag, a colon, then the details;
            evaluations group failures by the tag. The tags: ``not connected`` (no path; search
            planners and ``global-local``), ``loop`` (learned planners: a pose entered too often),
            ``step budget`` (learned planners and ``global-local``), ``replans``
            (``global-local``: a drive to a waypoint stopped short with no replan left; the
            drive's own ``stall:`` or ``loop:`` reason follows in brackets) and ``stuck``
            (``global-local``: with recovery off, a drive that already failed would be
            repeated; with it on, the route follower could not go on, which the shield's
            rules should never allow). ``stall`` is the tag of a single drive toward a waypoint
            (:meth:`~qnav.planners.learned.LearnedPlanner.drive`), never of a whole run.
        poses: ``(x, y, heading)`` after every step, start first (learned planners; A* leaves it
            empty).
        actions: the :class:`~qnav.robot.Action` values executed, ending with ``stop`` on success.
        turns: turn actions executed; steps: actions executed (moves and turns).
        collisions: moves into an obstacle (0 for every shielded planner).
        fallbacks: steps where the planner's own source knew nothing and a fallback chose.
        loops: steps where the preferred action led back to a visited pose and another was taken.
        replans: fresh global paths asked for after the start (``global-local``), else 0.
    """

    planner: str
    success: bool
    cells: list[Cell] = field(default_factory=list)
    length: float = float("inf")
    expansions: int = 0
    seconds: float = 0.0
    reason: str = ""
    poses: list[tuple[int, int, int]] = field(default_factory=list)
    actions: list[int] = field(default_factory=list)
    turns: int = 0
    steps: int = 0
    collisions: int = 0
    fallbacks: int = 0
    loops: int = 0
    replans: int = 0

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dictionary (cells as ``[x, y]`` lists; ``inf`` length as ``None``)."""
        d = asdict(self)
        d["path"] = [list(c) for c in d.pop("cells")]
        d["poses"] = [list(p) for p in d["poses"]]
        if d["length"] == float("inf"):
            d["length"] = None
        return d
