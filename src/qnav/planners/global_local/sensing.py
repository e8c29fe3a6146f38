"""``global-local`` on a map it learns as it drives (``known="sensed"``): what the robot knows,
kept where the compiled waypoint loop reads it, and the D* Lite route over it.

The robot starts knowing nothing; its window (radius ``R``, the paper's 5x5 by default) is
sensed at the start and after every step that moves it (:func:`learn_at`, the known map's
compiled update, :func:`~qnav.robot.knowledge.sense_window`). What the global layer reads is
the known map under the freespace assumption (unseen = free): the waypoints' line of sight and
the local A* repair (a :class:`~qnav.planners.astar.SearchSpace` whose legal moves follow each
newly blocked cell, :func:`~qnav.planners.astar.block_cell`). The robot itself, its policy's
window, the SCP shield and its moves, reads the true map: that is what it perceives.

When a newly sensed blocked cell cuts the route left to drive (a route cell, or a side cell of
one of its diagonal steps: :func:`route_cut`), the compiled loop hands back to Python and
:meth:`SensedRoute.reroute` tells D* Lite the cells that became blocked and takes its new route
from where the robot stands. On a still map the known map only gains walls, so a route that is
not cut is still a shortest one on what is known.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import numba
import numpy as np

from qnav.planners.astar import SearchSpace, block_cell, move_bytes, new_search_space
from qnav.planners.dstar_lite import DStarLite
from qnav.robot.knowledge import BLOCKED, Knowledge, sense_window
from qnav.world.grid import Cell, Grid


class KnownMap(NamedTuple):
    """What the compiled loop reads and updates of the robot's knowledge.

    ``known`` int8 ``(H, W)`` (:mod:`qnav.robot.knowledge`), ``truth`` bool ``(H, W)`` the true
    map, ``passable`` bool ``(H, W)`` the known map under the freespace assumption, ``padded``
    uint8 the same padded by a blocked border and flat (what ``space`` was built from),
    ``changed`` int64 a window's room of changed cells, ``blocked`` int64 the flat indices of
    the cells seen blocked since D* Lite was last told (``count[0]`` of them), ``radius`` the
    window's radius as ``count[1]``, the corner rule as ``count[2]``."""

    known: np.ndarray
    truth: np.ndarray
    passable: np.ndarray
    padded: np.ndarray
    changed: np.ndarray
    blocked: np.ndarray
    count: np.ndarray


#: A map known in full: the loop senses nothing (``count[1]``, the radius, is 0).
NOTHING_TO_SENSE = KnownMap(
    np.zeros((1, 1), np.int8),
    np.zeros((1, 1), np.bool_),
    np.zeros((1, 1), np.bool_),
    np.zeros(1, np.uint8),
    np.zeros(1, np.int64),
    np.zeros(1, np.int64),
    np.zeros(3, np.int64),
)


@numba.njit(cache=True, nogil=True)
def learn_at(km, space, x, y):  # type: ignore[no-untyped-def]
    """Sense the window around ``(x, y)`` into ``km`` (a :class:`KnownMap`) and ``space`` (the
    known map's A* work arrays); returns how many cells it newly showed blocked."""
    known = km.known
    w = known.shape[1]
    n = sense_window(known, km.truth, x, y, km.count[1], km.changed)
    new = 0
    for j in range(n):
        c = km.changed[j]
        cy, cx = c // w, c % w
        if known[cy, cx] == BLOCKED:
            km.passable[cy, cx] = False
            block_cell(space, km.padded, cx, cy, km.count[2] != 0)
            km.blocked[km.count[0]] = c
            km.count[0] += 1
            new += 1
    return new


@numba.njit(cache=True, nogil=True)
def route_cut(route, at, passable, corner_cutting):  # type: ignore[no-untyped-def]
    """Whether the route (int64 ``(n, 2)``) from index ``at`` on crosses a cell ``passable``
    (bool ``[y, x]``) says is blocked, or a diagonal step of it one whose side cell is (without
    corner cutting)."""
    n = route.shape[0]
    for j in range(at, n):
        x, y = route[j, 0], route[j, 1]
        if not passable[y, x]:
            return True
        if j + 1 < n and not corner_cutting:
            x1, y1 = route[j + 1, 0], route[j + 1, 1]
            if x1 != x and y1 != y and not (passable[y, x1] and passable[y1, x]):
                return True
    return False


@functools.lru_cache(maxsize=4)
def _open_moves(height: int, width: int, corner_cutting: bool) -> np.ndarray:
    """The legal-move bytes (:attr:`~qnav.planners.astar.SearchSpace.cellb`, 8-connected) of an
    open map of this size: what every sensed plan's known map is before its first window.
    Read-only: a plan takes a copy."""
    padded = np.zeros((height + 2, width + 2), dtype=np.uint8)
    padded[1:-1, 1:-1] = 1
    moves = move_bytes(padded, True, corner_cutting)
    moves.flags.writeable = False
    return moves


@numba.njit(cache=True, nogil=True)
def _block_all(space, padded, cells, width, corner_cutting):  # type: ignore[no-untyped-def]
    """:func:`~qnav.planners.astar.block_cell` for each flat cell index of ``cells``."""
    for c in cells:
        block_cell(space, padded, c % width, c // width, corner_cutting)


class SensedRoute:
    """One sensed plan's knowledge and its D* Lite (the Python side of :class:`KnownMap`).

    Args:
        grid: the true map; start, goal: the query; radius: the window's radius;
        corner_cutting: the move rule (the model's).

    Senses the start's window, then :meth:`route` is D* Lite's first route. ``space`` is the
    known map's A* work arrays (the local repairs), ``km`` what the compiled loop updates.
    """

    def __init__(self, grid: Grid, start: Cell, goal: Cell, radius: int, corner_cutting: bool) -> None:
        self.truth = np.ascontiguousarray(grid.free, dtype=np.bool_)
        self.knowledge = Knowledge.unseen(grid.shape, radius)
        self.knowledge.sense(self.truth, start)
        passable = np.ascontiguousarray(self.knowledge.passable())
        # The known map's A* arrays: an open map's legal moves (built once per map size), then
        # the walls the start's window showed, blocked one by one as later sensings block them.
        h, w = grid.shape
        padded = np.zeros((h + 2, w + 2), dtype=np.uint8)
        padded[1:-1, 1:-1] = 1
        moves = _open_moves(h, w, corner_cutting).copy()
        self.space: SearchSpace = new_search_space(moves, w + 2, True, h * w)
        _block_all(self.space, padded.ravel(), np.flatnonzero(~passable), w, corner_cutting)
        self.km = KnownMap(
            self.knowledge.known,
            self.truth,
            passable,
            padded.ravel(),
            np.empty((2 * radius + 1) ** 2, dtype=np.int64),
            np.empty(grid.width * grid.height, dtype=np.int64),
            np.array([0, radius, int(corner_cutting)], dtype=np.int64),
        )
        self.dstar = DStarLite(passable, start, goal, 8, corner_cutting)
        self.dstar.compute()
        self.corner_cutting = corner_cutting

    @property
    def expansions(self) -> int:
        """D* Lite's expansions so far."""
        return self.dstar.expansions

    def route(self) -> np.ndarray:
        """D* Lite's route from where the robot stands (int64 ``(n, 2)``; ``(0, 2)``: none on
        what is known, which a still map never leaves: its known walls are true walls)."""
        path = self.dstar.path()
        return np.array(path if path else [], dtype=np.int64).reshape(-1, 2)

    def sense(self, cell: Cell) -> int:
        """Sense the window at ``cell`` (a step the route follower took); the cells newly blocked."""
        return int(learn_at(self.km, self.space, int(cell[0]), int(cell[1])))

    def cut(self, route: np.ndarray, at: int) -> bool:
        """Whether what is known now cuts ``route`` from index ``at`` on."""
        return bool(route_cut(route, at, self.km.passable, self.corner_cutting))

    def reroute(self, cell: Cell) -> np.ndarray:
        """Tell D* Lite the cells seen blocked since it was last told and that the robot stands
        on ``cell``; its repaired route from there (:meth:`route`)."""
        count = self.km.count
        self.dstar.move_to(cell)
        self.dstar.update(self.km.blocked[: count[0]], self.km.passable)
        count[0] = 0
        # Always: the robot may stand off the last route, where g is not settled yet.
        self.dstar.compute()
        return self.route()

    def seen(self) -> float:
        """The share of the true map's free cells sensed so far."""
        return self.knowledge.seen_share(self.truth)
