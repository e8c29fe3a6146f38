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
        cells: the path as ``(x, y)`` cells from start to goal inclusive (empty on failure).
        length: path length in cells (1 per orthogonal step, sqrt(2) per diagonal); ``inf`` on failure.
        expansions: nodes taken off the open list (search planners), else 0.
        seconds: wall time of the query.
        reason: why it failed (``""`` on success): a short tag (``not connected``, ``loop``,
            ``step budget``), a colon, then the details; evaluations group failures by the tag.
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
