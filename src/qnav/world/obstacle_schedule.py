"""Moving obstacles: a seeded schedule of blocks that appear, vanish or move while a run goes on.

Units: time is counted in robot steps (one action, a move or a turn or a wait, per step; ``t = 0``
is the start); cells are ``(x, y)`` = (column, row) with ``(0, 0)`` top-left, as everywhere in
qnav. Obstacles act every ``period`` steps (a *tick*: at ``t = period, 2 period, ...``).

An obstacle is a single cell or a small block (``size`` cells a side at most) of one of three
kinds:

- ``blink``: stays in one place and appears and vanishes: present ``on`` ticks, absent ``off``
  ticks, starting ``phase`` ticks into that cycle.
- ``walk``: a random walk, one cell (east, north, west, south, or stay) per tick, within
  ``span`` cells (Chebyshev) of where it started.
- ``patrol``: back and forth along a line, one cell per tick along ``axis``, up to ``span``
  cells either side of where it started; it turns back at the ends and when a wall is in the way.

The rules that keep a run fair: the static map's walls never change (obstacles only cover free
cells); no obstacle ever covers the start or the goal; and no obstacle moves or appears onto
the robot's current cell: it waits for the tick after (a walk or patrol keeps its place, a
blink stays absent). So a collision is only ever the robot moving into something.

Obstacles may overlap one another. What the obstacles do depends on where the robot is (the
waiting rule), so the layout over time is kept by an :class:`ObstacleWorld` that is stepped
along with the robot; everything random is drawn from the schedule's ``seed`` and the tick
number alone, so the same seed and the same robot trajectory give the same layouts, and two
robots on the same schedule meet the same obstacles until one of them makes an obstacle wait.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from qnav.errors import ArgumentError
from qnav.world.grid import Cell, Grid, as_cell
from qnav.world.moving_obstacle import MAX_BLOCK, OBSTACLE_KINDS, Obstacle, checked_int

__all__ = [
    "MAX_BLOCK",
    "MAX_COUNT",
    "OBSTACLE_KINDS",
    "PLACEMENTS",
    "SCHEDULE_KINDS",
    "Obstacle",
    "ObstacleSchedule",
    "ObstacleSpec",
    "ObstacleWorld",
]

#: The schedule kinds (``mixed`` draws one of the three obstacle kinds per obstacle).
SCHEDULE_KINDS = (*OBSTACLE_KINDS, "mixed")
#: Where obstacles start: on the static A* path between start and goal (``path``), or anywhere.
PLACEMENTS = ("path", "uniform")
#: The most obstacles a spec may draw (a schedule steps every one of them on every tick).
MAX_COUNT = 1000

# Random-walk moves: east, north, west, south, stay (x right, y down).
_WALK = ((1, 0), (0, -1), (-1, 0), (0, 1), (0, 0))
_AXES = ((1, 0), (0, 1))
#: Ticks whose random draws are made at once.
_DRAW_BLOCK = 64


@dataclass(frozen=True)
class ObstacleSchedule:
    """Dynamic obstacles on a map for one run from ``start`` to ``goal``.

    Build one with :meth:`generate` (seeded) or directly from :class:`Obstacle` values. Time is in
    robot steps; obstacles act at every multiple of ``period``. Equal schedules (same map digest,
    start, goal, obstacles, period and seed) compare equal.

    Attributes:
        grid: the static map (its walls never change).
        start, goal: ``(x, y)`` cells no obstacle ever covers; the robot starts on ``start``.
        obstacles: the obstacles as they are at ``t = 0``.
        period: steps between two ticks (>= 1).
        seed: the seed of every random draw after ``t = 0`` (walk directions).
    """

    grid: Grid = field(compare=False, repr=False)
    start: Cell
    goal: Cell
    obstacles: tuple[Obstacle, ...] = ()
    period: int = 4
    seed: int = 0
    #: The map's :meth:`~qnav.world.grid.Grid.digest`, set from ``grid`` (part of the value).
    map_digest: str = field(init=False, default="", repr=False)
    # A cache, not part of the value (no eq, repr or init): the world :meth:`free_at` replays,
    # kept in a list so that the frozen dataclass can update it in place. Mutating it never
    # changes what the schedule is or compares equal to.
    _cursor: list[ObstacleWorld] = field(init=False, default_factory=list, compare=False, repr=False)

    def __post_init__(self) -> None:
        start, goal = _ends(self.grid, self.start, self.goal)
        object.__setattr__(self, "start", start)
        object.__setattr__(self, "goal", goal)
        checked_int(self.period, "period", 1)
        checked_int(self.seed, "seed", 0)
        if isinstance(self.obstacles, str | bytes | Obstacle) or not hasattr(self.obstacles, "__iter__"):
            raise ArgumentError(
                f"obstacles must be a sequence of Obstacle values, got {type(self.obstacles).__name__}"
            )
        obstacles = tuple(self.obstacles)
        for i, o in enumerate(obstacles):
            if not isinstance(o, Obstacle):
                raise ArgumentError(f"obstacles[{i}] must be an Obstacle, got {type(o).__name__}")
            cells = o.cells_at(o.cell)
            if not all(self.grid.is_free(c) for c in cells):
                raise ArgumentError(f"obstacles[{i}] at {o.cell} covers a wall or lies outside the map")
            if self.start in cells or self.goal in cells:
                raise ArgumentError(f"obstacles[{i}] at {o.cell} covers the start or the goal")
        object.__setattr__(self, "obstacles", obstacles)
        object.__setattr__(self, "map_digest", self.grid.digest())

    @classmethod
    def generate(
        cls,
        grid: Grid,
        start: Cell,
        goal: Cell,
        *,
        seed: int,
        count: int = 8,
        period: int = 4,
        kind: str = "mixed",
        size: int = 1,
        placement: str = "path",
        route: Sequence[Cell] | None = None,
    ) -> ObstacleSchedule:
        """A seeded schedule of ``count`` obstacles of ``kind`` (``blink``, ``walk``, ``patrol`` or
        ``mixed``), blocks of 1 to ``size`` cells a side, acting every ``period`` steps.

        ``placement = "path"`` starts every obstacle on ``route``, the static A* path's cells from
        ``start`` to ``goal`` (more than 2 cells from either end), where it is in the way;
        ``"uniform"`` (or a route too short for it) anywhere on the map's free cells. The same
        arguments give the same schedule. ``count`` is at most :data:`MAX_COUNT` and at most the
        map's free cells other than start and goal; ``grid`` must be a
        :class:`~qnav.world.grid.Grid`.
        """
        spec = ObstacleSpec(count=count, period=period, kind=kind, size=size, placement=placement)
        return spec.schedule(grid, start, goal, seed, route=route)

    # -- time ----------------------------------------------------------------------------------
    def world(self) -> ObstacleWorld:
        """A fresh :class:`ObstacleWorld` at ``t = 0``, to step along with a robot."""
        return ObstacleWorld(self)

    def free_at(self, t: int) -> np.ndarray:
        """The map's free cells at time ``t`` (``bool (H, W)``, read-only) when no robot makes an
        obstacle wait (the robot-free layout; a run's own layouts come from :meth:`world`).

        Replays ``t / period`` ticks from the last call's time (from 0 when ``t`` is earlier), so
        calls in increasing ``t`` cost one tick each.
        """
        t = checked_int(t, "t", 0)
        if not self._cursor or self._cursor[0].time > t:
            self._cursor[:] = [self.world()]
        w = self._cursor[0]
        while w.time < t:
            w.step(None)
        out = w.free.copy()
        out.setflags(write=False)
        return out

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready description (the map by name and digest)."""
        return {
            "map": self.grid.name,
            "map_digest": self.map_digest,
            "start": list(self.start),
            "goal": list(self.goal),
            "period": self.period,
            "seed": self.seed,
            "obstacles": [o.to_dict() for o in self.obstacles],
        }


@dataclass(frozen=True)
class ObstacleSpec:
    """How to draw a schedule (what a suite's ``obstacles = {...}`` holds); see
    :meth:`ObstacleSchedule.generate` for the fields."""

    count: int = 8
    period: int = 4
    kind: str = "mixed"
    size: int = 1
    placement: str = "path"

    def __post_init__(self) -> None:
        checked_int(self.count, "count", 0, MAX_COUNT)
        checked_int(self.period, "period", 1)
        checked_int(self.size, "size", 1, MAX_BLOCK)
        if self.kind not in SCHEDULE_KINDS:
            raise ArgumentError(f"kind {self.kind!r} is not one of {', '.join(SCHEDULE_KINDS)}")
        if self.placement not in PLACEMENTS:
            raise ArgumentError(f"placement {self.placement!r} is not one of {', '.join(PLACEMENTS)}")

    def schedule(
        self, grid: Grid, start: Cell, goal: Cell, seed: int, *, route: Sequence[Cell] | None = None
    ) -> ObstacleSchedule:
        """The schedule of this spec for one run, drawn from ``seed``.

        ``route`` is the static A* path's cells from ``start`` to ``goal`` (the caller plans it:
        the world knows no planner), which ``placement = "path"`` starts the obstacles on; it is
        unused for ``"uniform"`` (and may be left out), and an empty route (no path) falls back to
        uniform placement. ``"path"`` without a route is refused rather than silently uniform.

        Refuses (:class:`~qnav.errors.ArgumentError`) a ``grid`` that is not a
        :class:`~qnav.world.grid.Grid`, malformed cells, ``start == goal``, and a ``count`` larger
        than the map's free cells other than start and goal.
        """
        seed = checked_int(seed, "seed", 0)
        start, goal = _ends(grid, start, goal)
        room = grid.free_count - 2
        if self.count > room:
            raise ArgumentError(
                f"count {self.count}: the map {grid.name} has only {max(room, 0)} free cells "
                "besides the start and the goal to hold obstacles"
            )
        if route is None and self.placement == "path":
            raise ArgumentError(
                "placement 'path' needs route= (the static A* path's cells from start to goal)"
            )
        rng = np.random.default_rng([seed, 0])
        anchors = _anchors(grid, start, goal, self.placement, route)
        uniform = grid.free_cells()
        obstacles = []
        for _ in range(self.count):
            kind = OBSTACLE_KINDS[int(rng.integers(3))] if self.kind == "mixed" else self.kind
            w, h = (int(v) for v in rng.integers(1, self.size + 1, size=2))
            cell = _place(grid, start, goal, (w, h), anchors, uniform, rng)
            if cell is None:  # no room for a block: a single cell anywhere
                w, h = 1, 1
                cell = _place(grid, start, goal, (1, 1), uniform, uniform, rng)
            if cell is None:
                raise ArgumentError(f"map {grid.name}: no free cell can hold an obstacle")
            if kind == "blink":
                on, off = (int(v) for v in rng.integers(2, 6, size=2))
                phase = int(rng.integers(on + off))
                obstacles.append(Obstacle("blink", cell, (w, h), on=on, off=off, phase=phase))
            elif kind == "walk":
                obstacles.append(Obstacle("walk", cell, (w, h), span=int(rng.integers(2, 5))))
            else:
                axis = _AXES[int(rng.integers(2))]
                direction = 1 if rng.integers(2) else -1
                span = int(rng.integers(2, 6))
                obstacles.append(Obstacle("patrol", cell, (w, h), axis=axis, span=span, direction=direction))
        return ObstacleSchedule(grid, start, goal, tuple(obstacles), self.period, seed)

    def to_dict(self) -> dict[str, Any]:
        return {
            "count": self.count,
            "period": self.period,
            "kind": self.kind,
            "size": self.size,
            "placement": self.placement,
        }


def _ends(grid: Grid, start: object, goal: object) -> tuple[Cell, Cell]:
    """``start`` and ``goal`` as cells: ``grid`` a :class:`Grid` and the cells well formed and
    different (else :class:`ArgumentError`), both free on ``grid`` (else
    :class:`~qnav.errors.InvalidPose`)."""
    if not isinstance(grid, Grid):
        shown = f" {grid!r}" if isinstance(grid, str) else ""
        raise ArgumentError(
            f"grid must be a Grid (load one with qnav.world.load_map), got {type(grid).__name__}{shown}"
        )
    s = grid.require_free(as_cell(start, "start"), "start")
    g = grid.require_free(as_cell(goal, "goal"), "goal")
    if s == g:
        raise ArgumentError(f"start and goal {s} must differ")
    return s, g


def _anchors(grid: Grid, start: Cell, goal: Cell, placement: str, route: Sequence[Cell] | None) -> np.ndarray:
    """Cells ``(n, 2)`` that obstacles start on: the route's inner cells, or all free."""
    if placement == "path":
        inner = [
            c
            for c in route or ()
            if max(abs(c[0] - start[0]), abs(c[1] - start[1])) > 2
            and max(abs(c[0] - goal[0]), abs(c[1] - goal[1])) > 2
        ]
        if inner:
            return np.asarray(inner, dtype=np.int64)
    return grid.free_cells()


def _place(
    grid: Grid,
    start: Cell,
    goal: Cell,
    size: tuple[int, int],
    anchors: np.ndarray,
    fallback: np.ndarray,
    rng: np.random.Generator,
    tries: int = 64,
) -> Cell | None:
    """A top-left cell for a block of ``size`` covering one of ``anchors`` (then of
    ``fallback``), on free cells only and clear of start and goal."""
    w, h = size
    for pool in (anchors, fallback):
        if len(pool) == 0:
            continue
        for _ in range(tries):
            ax, ay = (int(v) for v in pool[rng.integers(len(pool))])
            x0, y0 = ax - int(rng.integers(w)), ay - int(rng.integers(h))
            if _fits(grid, (x0, y0), size, (start, goal)):
                return (x0, y0)
    return None


def _fits(grid: Grid, cell: Cell, size: tuple[int, int], forbidden: tuple[Cell | None, ...]) -> bool:
    """True if a block of ``size`` at ``cell`` lies on free cells and covers none of ``forbidden``."""
    x0, y0 = cell
    w, h = size
    if x0 < 0 or y0 < 0 or x0 + w > grid.width or y0 + h > grid.height:
        return False
    if not grid.free[y0 : y0 + h, x0 : x0 + w].all():
        return False
    for c in forbidden:
        if c is not None and x0 <= c[0] < x0 + w and y0 <= c[1] < y0 + h:
            return False
    return True


class ObstacleWorld:
    """The obstacles of a schedule as a run goes on: step it once per robot step.

    ``free`` is the current map (static free cells not covered by an obstacle), ``bool (H, W)``,
    read-only; ``time`` the steps taken. :meth:`step` takes the robot's cell *after* its action
    (obstacles never move onto it) and returns the cells whose occupancy changed.
    """

    def __init__(self, schedule: ObstacleSchedule) -> None:
        self.schedule = schedule
        self.time = 0
        grid = schedule.grid
        self._static = grid.free
        self._count = np.zeros(grid.shape, dtype=np.int16)
        n = len(schedule.obstacles)
        self._cell = [o.cell for o in schedule.obstacles]
        self._present = [True] * n
        self._timer = [0] * n
        self._offset = [0] * n
        self._direction = [o.direction for o in schedule.obstacles]
        self._block = -1
        self._block_draws = np.zeros((0, n), dtype=np.int64)
        for i, o in enumerate(schedule.obstacles):
            if o.kind == "blink":
                self._present[i] = o.phase < o.on
                self._timer[i] = (o.on - o.phase) if self._present[i] else (o.on + o.off - o.phase)
            if self._present[i]:
                self._stamp(i, 1)
        self._free = self._static & (self._count == 0)

    @property
    def free(self) -> np.ndarray:
        """The current free cells, ``bool (H, W)``: a read-only view that follows the world as it
        steps (copy it to keep a layout)."""
        view = self._free.view()
        view.setflags(write=False)
        return view

    @property
    def occupied(self) -> np.ndarray:
        """Cells covered by an obstacle now, ``bool (H, W)``."""
        return self._count > 0

    def obstacle_cells(self) -> list[list[Cell]]:
        """Per obstacle, the cells it covers now (empty while a blink is absent)."""
        return [
            o.cells_at(self._cell[i]) if self._present[i] else []
            for i, o in enumerate(self.schedule.obstacles)
        ]

    def _draws(self, tick: int) -> np.ndarray:
        """The walk draws of ``tick``, one per obstacle: a pure function of the seed and the tick
        (drawn a block of ticks at a time)."""
        block = tick // _DRAW_BLOCK
        if self._block != block:
            rng = np.random.default_rng([self.schedule.seed, block + 1])
            self._block_draws = rng.integers(len(_WALK), size=(_DRAW_BLOCK, len(self.schedule.obstacles)))
            self._block = block
        return self._block_draws[tick % _DRAW_BLOCK]

    def _stamp(self, i: int, delta: int) -> None:
        x0, y0 = self._cell[i]
        w, h = self.schedule.obstacles[i].size
        self._count[y0 : y0 + h, x0 : x0 + w] += delta

    def step(self, robot: Cell | None = None) -> np.ndarray:
        """Advance one robot step; ``robot`` is the cell the robot now stands on (``None``: no
        robot). Returns the flat indices ``y * width + x`` (``int64``) of the cells whose
        occupancy changed, sorted; empty between ticks."""
        self.time += 1
        sched = self.schedule
        if self.time % sched.period or not sched.obstacles:
            return np.zeros(0, dtype=np.int64)
        draws = self._draws(self.time // sched.period)
        forbidden = (sched.start, sched.goal, robot)
        grid = sched.grid
        touched: list[tuple[int, int, int, int]] = []
        for i, o in enumerate(sched.obstacles):
            x0, y0 = self._cell[i]
            if o.kind == "blink":
                self._timer[i] -= 1
                if self._timer[i] > 0:
                    continue
                if self._present[i]:
                    self._stamp(i, -1)
                    self._present[i] = False
                    self._timer[i] = o.off
                elif _fits(grid, (x0, y0), o.size, forbidden):
                    self._stamp(i, 1)
                    self._present[i] = True
                    self._timer[i] = o.on
                else:  # the robot stands there: appear at the next tick instead
                    continue
                touched.append((x0, y0, *o.size))
                continue
            if o.kind == "walk":
                dx, dy = _WALK[int(draws[i])]
                nx, ny = x0 + dx, y0 + dy
                ox, oy = o.cell
                if (dx, dy) == (0, 0) or max(abs(nx - ox), abs(ny - oy)) > o.span:
                    continue
                if not _fits(grid, (nx, ny), o.size, forbidden):
                    continue
            else:  # patrol
                if abs(self._offset[i] + self._direction[i]) > o.span:
                    self._direction[i] = -self._direction[i]
                    if abs(self._offset[i] + self._direction[i]) > o.span:  # no room either way
                        continue
                step = self._direction[i]
                nx, ny = x0 + step * o.axis[0], y0 + step * o.axis[1]
                if not _fits(grid, (nx, ny), o.size, (None,)):  # a wall: turn back, go next tick
                    self._direction[i] = -step
                    continue
                if not _fits(grid, (nx, ny), o.size, forbidden):  # start, goal or robot: wait
                    continue
                self._offset[i] += step
            self._stamp(i, -1)
            self._cell[i] = (nx, ny)
            self._stamp(i, 1)
            touched.append((min(x0, nx), min(y0, ny), o.size[0] + abs(nx - x0), o.size[1] + abs(ny - y0)))
        changed: list[np.ndarray] = []
        width = grid.width
        for x0, y0, w, h in touched:
            sl = (slice(y0, y0 + h), slice(x0, x0 + w))
            new = self._static[sl] & (self._count[sl] == 0)
            diff = np.nonzero(new != self._free[sl])
            if diff[0].size:
                self._free[sl] = new
                changed.append((diff[0] + y0) * width + diff[1] + x0)
        if not changed:
            return np.zeros(0, dtype=np.int64)
        return np.unique(np.concatenate(changed).astype(np.int64))
