"""What every planner returns: a :class:`PlanResult` value, on a static map or among moving
obstacles."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any

from qnav.world.grid import Cell, Grid


@dataclass
class Decisions:
    """Who decided each executed step of a learned planner's run, in steps, and the shield's
    vetoes (the definitions: :mod:`qnav.planners.drive` and docs/method.md).

    Every executed step counts once: ``escape`` when the loop breaker took another action than
    the ranking's first (whoever ranked), else ``table`` (the Q-table's greedy choice among the
    allowed actions), ``network`` (the network ranked: the table knew nothing of the state, or
    the ``ann`` planner) or ``rule`` (the SCP's goal-seeking fallback of ``qlearning``); ``route``
    (``global-local`` only, else ``None``) the steps of its route follower (the recoveries),
    which are not the policy's. So the counts sum to the run's steps. ``vetoes``: steps whose
    first choice, the policy's best moving action before the SCP mask, the mask refused (never a
    route follower's step).
    """

    table: int = 0
    network: int = 0
    rule: int = 0
    escape: int = 0
    route: int | None = None
    vetoes: int = 0

    @property
    def steps(self) -> int:
        return self.table + self.network + self.rule + self.escape + (self.route or 0)

    def counts(self) -> dict[str, int]:
        """The step counts by decider (``route`` only where the planner has a route follower)."""
        out = {"table": self.table, "network": self.network, "rule": self.rule, "escape": self.escape}
        return out if self.route is None else out | {"route": self.route}

    def shares(self) -> dict[str, float | None]:
        """The counts as shares of the steps (summing to 1; ``None`` for a run of no steps)."""
        n = self.steps
        return {k: (v / n if n else None) for k, v in self.counts().items()}

    def veto_share(self) -> float | None:
        """``vetoes`` as a share of the steps (``None`` for no steps)."""
        return self.vetoes / self.steps if self.steps else None

    def __add__(self, other: Decisions) -> Decisions:
        route = None if self.route is None and other.route is None else (self.route or 0) + (other.route or 0)
        return Decisions(
            self.table + other.table,
            self.network + other.network,
            self.rule + other.rule,
            self.escape + other.escape,
            route,
            self.vetoes + other.vetoes,
        )

    def to_dict(self) -> dict[str, Any]:
        """``decisions`` (shares), ``decision_steps`` (counts) and ``shield_vetoes`` (``count``
        and ``share``), the keys a learned planner's result adds to its JSON."""
        return {
            "decisions": self.shares(),
            "decision_steps": self.counts(),
            "shield_vetoes": {"count": self.vetoes, "share": self.veto_share()},
        }


@dataclass
class PlanResult:
    """The outcome of one planning query, or of one run among moving obstacles.

    Attributes:
        planner: the planner's name (``"astar"``, ...).
        success: True only if the path reaches the goal (among obstacles: within the step budget
            and without a collision).
        path: the path as ``(x, y)`` cells from start to goal inclusive; on failure, the cells
            driven (learned planners, ``global-local``, every run among obstacles) or none
            (search planners). The same name as the JSON's ``path`` key.
        length: path length in cells (1 per orthogonal step, sqrt(2) per diagonal); ``inf`` on
            failure, except among obstacles, where it is the length driven also on failure.
            :attr:`length_m` is the same in metres on a map with a resolution.
        expansions: nodes taken off the open list (search planners), else 0.
        seconds: wall time of the query.
        reason: why it failed (``""`` on success): a short tag, a colon, then the details;
            evaluations group failures by the tag. The tags: ``not connected`` (no path; search
            planners, ``global-local``, the A* robots), ``loop`` (learned planners: a pose
            entered too often; among obstacles a pose with the same window), ``hopeless``
            (learned planners: no new cell for a map-scaled number of steps), ``step budget``
            (learned planners, ``global-local`` and every run among obstacles), ``replans``
            (``global-local``: a drive to a waypoint stopped short with no replan left; the
            drive's own ``stall:`` or ``loop:`` reason follows in brackets), ``stuck``
            (``global-local``: with recovery off, a drive that already failed would be
            repeated; with it on, the route follower could not go on, which the shield's
            rules should never allow), ``collision`` (among obstacles: a move into one,
            ``astar-once`` driving blind) and ``blocked`` (the A* robots: no path through what
            they know for more steps in a row than they may wait). ``stall`` is the tag of a
            single drive toward a waypoint (:meth:`~qnav.planners.learned.LearnedPlanner.drive`),
            never of a whole run.
        poses: ``(x, y, heading)`` after every step, start first (learned planners and every
            run among obstacles: ``steps + 1`` of them there; a search leaves it empty).
        actions: the :class:`~qnav.robot.Action` values executed, ending with ``stop`` on
            success (static runs of the learned planners and ``global-local``).
        turns: turn actions executed; steps: actions executed (moves, turns and waits).
        collisions: moves into an obstacle (0 for every shielded planner).
        fallbacks: steps where the planner's own source knew nothing and a fallback chose.
        loops: steps where the preferred action led back to a visited pose and another was taken.
        replans: fresh global paths asked for after the start (``global-local``; the A* robots:
            one per step on which they planned again), else 0.
        moving: a run among moving obstacles (:mod:`qnav.evaluate.moving`); only such runs
            fill the three fields below, and :meth:`to_dict` gives their keys.
        astar_length: the static map's A* optimum from start to goal (``inf``: none).
        extra_length: ``length - astar_length`` on success, else ``None``.
        waits: steps spent standing still (the A* robots with no path).
        decisions: who decided each step, and the shield's vetoes (:class:`Decisions`): the
            learned planners and ``global-local``; ``None`` for the others. Its keys
            (``decisions``, ``decision_steps``, ``shield_vetoes``) join :meth:`to_dict`'s.
        seen: the share of the true map's free cells the robot had sensed by the end (a robot
            driving on what it knows, :mod:`qnav.planners.sensed`; 1.0 on a known map; any
            planner run with ``known="sensed"``, among moving obstacles too), else ``None``.
            Such a run also fills ``astar_length`` on a static map, and
            :meth:`to_dict` then gives ``seen``, ``astar_length`` and ``length_ratio``.
        resolution: metres per cell of the map planned on (``None``: a map without a metric
            frame); the planners fill it (:meth:`on_map`) so that :attr:`length_m` can be given.
            Not a key of :meth:`to_dict` (the map's own property).
    """

    planner: str
    success: bool
    path: list[Cell] = field(default_factory=list)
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
    moving: bool = False
    astar_length: float = math.inf
    extra_length: float | None = None
    waits: int = 0
    decisions: Decisions | None = None
    seen: float | None = None
    resolution: float | None = None

    @property
    def length_m(self) -> float | None:
        """``length`` in metres (times the map's resolution); ``None`` without a resolution or a length."""
        if self.resolution is None or not math.isfinite(self.length):
            return None
        return self.length * self.resolution

    def on_map(self, grid: Grid) -> PlanResult:
        """Note ``grid``'s resolution (for :attr:`length_m`) and return this result."""
        self.resolution = grid.resolution
        return self

    # ``cells``: the old name of ``path``, kept only while branches written against it are merged;
    # it goes when no module reads ``.cells`` (grep '\.cells\b' src tests).
    @property
    def cells(self) -> list[Cell]:
        return self.path

    @cells.setter
    def cells(self, value: list[Cell]) -> None:
        self.path = value

    @property
    def length_ratio(self) -> float | None:
        """``length / astar_length`` on success with a finite, positive reference, else ``None``."""
        if not self.success or not self.astar_length or not math.isfinite(self.astar_length):
            return None
        return self.length / self.astar_length

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dictionary under the attributes' names (cells as ``[x, y]`` lists). A
        static plan gives every field but the moving-obstacle ones (``inf`` length as ``None``)
        and ``length_m``; a run among obstacles gives its own set: success, collisions, lengths
        (``length``, ``length_m``, ``astar_length``, ``None`` when infinite; ``extra_length``;
        ``length_ratio``), replans, waits, steps, turns, reason, poses, path and seconds. Both
        add the :class:`Decisions` keys where there are decisions."""
        if self.moving:
            return {
                "planner": self.planner,
                "success": self.success,
                "collisions": self.collisions,
                "length": self.length,
                "length_m": self.length_m,
                "astar_length": None if math.isinf(self.astar_length) else self.astar_length,
                "extra_length": self.extra_length,
                "length_ratio": self.length_ratio,
                "replans": self.replans,
                "waits": self.waits,
                "steps": self.steps,
                "turns": self.turns,
                "reason": self.reason,
                "poses": [list(p) for p in self.poses],
                "path": [list(c) for c in self.path],
                "seconds": self.seconds,
                **self._decision_keys(),
                **({} if self.seen is None else {"seen": self.seen}),
            }
        d = asdict(self)
        for key in ("moving", "astar_length", "extra_length", "waits", "decisions", "seen", "resolution"):
            del d[key]
        d.update(self._decision_keys())
        if self.seen is not None:
            finite = math.isfinite(self.astar_length)
            d.update(seen=self.seen, astar_length=self.astar_length if finite else None)
            d["length_ratio"] = self.length_ratio
        d["path"] = [list(c) for c in d["path"]]
        d["length_m"] = self.length_m
        d["poses"] = [list(p) for p in d["poses"]]
        if d["length"] == float("inf"):
            d["length"] = None
        return d

    def _decision_keys(self) -> dict[str, Any]:
        return {} if self.decisions is None else self.decisions.to_dict()
