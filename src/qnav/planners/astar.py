"""A*: the optimal grid path under the move rule (:mod:`qnav.robot.motion`), the yardstick for length.

8-connected octile moves (1 straight, sqrt(2) diagonal) without corner cutting by default, as
the MovingAI benchmarks assume; 4-connected moves and corner cutting are options. The heuristic
is the plain octile (Manhattan when 4-connected) distance, so ``expansions`` means the textbook
thing: cells taken off the open list.

Why it is fast: the search is one compiled (numba) function over flat arrays.

* The grid is padded with a blocked border, and each cell carries a byte of legal moves, so
  neighbours need no bounds or corner checks.
* g is kept exactly, as the counts of straight and diagonal moves (g = a + b*sqrt(2)), and f is
  computed from the summed counts in one expression, so equal f values compare equal as floats.
* Open cells whose f equals the f just expanded (the common case of walking straight at the
  goal) go on a LIFO stack instead of the heap: they are minimal already, and the top is the
  deepest (largest g), the usual tie-break. Only the other cells go through the heap.
* The heap is 4-ary with decrease-key, keyed on f alone, and picks the smallest child without
  branches; the per-cell ``info`` word holds the query's open/closed mark and the heap position.
* A relaxation that cannot improve is skipped before it is tried: a neighbour that the parent
  of the expanded cell also reaches, more cheaply, already has a g at least as good (see
  :func:`_prune_table`). The search is unchanged; only the no-op relaxations are gone.
* Indices are cast to unsigned, so numba emits no negative-index wraparound code.
* Per-cell arrays are reused across queries on the same map and invalidated with a generation
  counter instead of being cleared.
"""

from __future__ import annotations

import time
from typing import NamedTuple

import numba
import numpy as np

from qnav.errors import ArgumentError
from qnav.planners.result import PlanResult
from qnav.robot.headings import DIAGONAL_COST as SQRT2
from qnav.robot.headings import HEADING_DX, HEADING_DY
from qnav.world.grid import Cell, Grid

#: Index of the lowest set bit of each byte, to walk a move mask bit by bit (public numba has no
#: count-trailing-zeros, and its internal one may move).
_LOWEST_BIT = np.array([(b & -b).bit_length() - 1 if b else 0 for b in range(256)], dtype=np.int64)

# Indexing with an unsigned integer lets numba skip its negative-index wraparound, which is on
# the critical path of every heap step; the hot loops index as ``a[U(i)]``.
U = np.uint64

# Move k: the heading steps reordered, 0-3 straight (east, north, west, south), 4-7 diagonal
# (north-east, north-west, south-west, south-east); the order decides ties between equal paths.
# Entry 8 is "no move", the parent entry of the start cell.
_MOVE_HEADINGS = np.array([0, 2, 4, 6, 1, 3, 5, 7])
MOVE_DX = np.append(HEADING_DX[_MOVE_HEADINGS], 0)
MOVE_DY = np.append(HEADING_DY[_MOVE_HEADINGS], 0)


def _prune_table() -> np.ndarray:
    """``table[k_in, parent_moves]``: the moves of a cell, reached by move ``k_in``, not worth trying.

    When cell ``c`` is expanded its parent ``p`` has been, and every legal neighbour ``n`` of
    ``p`` then got ``g(n) <= g(p) + cost(p, n)`` (directly, or by this argument one step back
    if ``p`` skipped it). So if ``n`` is also a neighbour of ``c`` and
    ``cost(p, n) < cost(p, c) + cost(c, n)`` (true by a margin of at least 0.41, so rounding
    cannot matter), relaxing ``n`` from ``c`` cannot lower ``g(n)``. ``parent_moves`` is ``p``'s
    legal-move byte, so blocked cells and the corner rule are respected. The parent itself is
    always skipped (it is closed). Row 8 is for the start, which has no parent.
    """
    moves = [(int(MOVE_DX[k]), int(MOVE_DY[k])) for k in range(8)]
    cost = [1.0] * 4 + [SQRT2] * 4
    parent_moves = np.arange(256, dtype=np.uint8)
    table = np.zeros((9, 256), dtype=np.uint8)
    for k_in, (dx, dy) in enumerate(moves):
        for e, (ex, ey) in enumerate(moves):
            via = (dx + ex, dy + ey)  # n relative to p
            if via == (0, 0):
                table[k_in] |= np.uint8(1 << e)
            elif via in moves:
                j = moves.index(via)
                if cost[j] < cost[k_in] + cost[e] - 0.1:
                    table[k_in] |= ((parent_moves >> j) & 1) << e
    return table


_PRUNE = _prune_table()


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _cell_bytes(passable: np.ndarray, pw: int, eight: bool, corner_cutting: bool) -> np.ndarray:
    """Two bytes per padded cell: its legal moves (bit k for move k), then room for the move
    that reached it in the current query.

    The moves are computed once per map, so the search tests one byte instead of up to three
    cells; the two bytes share a cache line.
    """
    n = passable.size
    out = np.zeros(2 * n, dtype=np.uint8)
    n_moves = 8 if eight else 4
    for cur in range(pw, n - pw):
        if passable[cur] != 0:
            out[2 * cur] = _moves_of(passable, cur, pw, n_moves, corner_cutting)
    return out


@numba.njit(cache=True, nogil=True, inline="always")
def _moves_of(passable: np.ndarray, cur: int, pw: int, n_moves: int, corner_cutting: bool) -> int:
    """The legal-move byte of the passable padded cell ``cur`` (bit k for move k)."""
    m = 0
    for k in range(n_moves):
        if passable[cur + MOVE_DY[k] * pw + MOVE_DX[k]] == 0:
            continue
        side_blocked = passable[cur + MOVE_DX[k]] == 0 or passable[cur + MOVE_DY[k] * pw] == 0
        if k >= 4 and not corner_cutting and side_blocked:
            continue
        m |= 1 << k
    return m


@numba.njit(cache=True, nogil=True)
def block_cell(space: SearchSpace, padded: np.ndarray, x: int, y: int, corner_cutting: bool) -> None:
    """Cell ``(x, y)`` is blocked now: ``padded`` (uint8, the flat padded passable map ``space``
    was built from, ``(H + 2) * (W + 2)``) and the legal moves of the cell and its 8 neighbours
    in ``space`` follow (a diagonal's corner rule reads its side cells, so only those change)."""
    pw = space.pw
    c = (y + 1) * pw + x + 1
    padded[c] = 0
    n_moves = 8 if space.eight else 4
    for dy in range(-1, 2):
        for dx in range(-1, 2):
            cur = c + dy * pw + dx
            if padded[cur] == 0:
                space.cellb[2 * cur] = 0
            else:
                space.cellb[2 * cur] = _moves_of(padded, cur, pw, n_moves, corner_cutting)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _search(
    cellb: np.ndarray,  # uint8, 2 per padded cell: legal moves, move that reached it
    pw: int,  # padded width
    start: int,
    goal: int,
    eight: bool,
    cell: np.ndarray,  # int64, 2 per padded cell: g as (straight << 32 | diagonal), info
    heap_f: np.ndarray,  # float64
    heap_node: np.ndarray,  # int32
    stack: np.ndarray,  # int32
    gen: int,
    path: np.ndarray,  # int64, room for 2 per free cell
) -> tuple[int, int, float]:
    """Returns ``(path_cells, expansions, length)``; ``path_cells`` is 0 if no path exists.

    The path is written to ``path[:2 * path_cells]`` as ``x, y`` pairs (unpadded), start first.
    ``info`` is ``gen << 33 | closed << 32 | heap position`` (position all ones: on the stack),
    so one load tells whether a cell was seen in this query and where it is.
    """
    gy = goal // pw
    gx = goal - gy * pw
    off = np.empty(9, dtype=np.int64)
    for k in range(9):
        off[k] = MOVE_DY[k] * pw + MOVE_DX[k]
    # h = (hi + h_sign * lo) + (h_diag * lo) * sqrt2 with hi, lo the larger and smaller of
    # |dx|, |dy|: octile when 8-connected, Manhattan when 4-connected.
    h_sign = -1 if eight else 1
    h_diag = 1 if eight else 0
    open_mark = np.int64(gen) << 33
    closed_mark = open_mark | (np.int64(1) << 32)
    low = (np.int64(1) << 32) - 1
    on_stack = open_mark | low
    closed_g = np.int64(-(2**31)) << 32  # g = -2^31 for closed cells: no new g is better

    sy = start // pw
    ddx = abs(start - sy * pw - gx)
    ddy = abs(sy - gy)
    f_cur = float(max(ddx, ddy) + h_sign * min(ddx, ddy)) + float(h_diag * min(ddx, ddy)) * SQRT2
    cell[U(2 * start)] = 0
    cell[U(2 * start + 1)] = on_stack
    cellb[U(2 * start + 1)] = 8
    stack[U(0)] = start
    n_stack = 1
    heap_f[U(0)] = np.inf
    size = 0
    expansions = 0
    while True:
        if n_stack > 0:
            n_stack -= 1
            cur = np.int64(stack[U(n_stack)])
        elif size > 0:
            cur = np.int64(heap_node[U(0)])
            f_cur = heap_f[U(0)]
            size -= 1
            if size > 0:  # refill the root: move the hole down, then place the last entry
                node = heap_node[U(size)]
                f = heap_f[U(size)]
                # Slots past the end of the last sibling group hold +inf, so every node has
                # four children to compare and a missing one never wins.
                heap_f[U(size)] = np.inf
                i = 0
                while True:
                    c = 4 * i + 1
                    if c >= size:
                        break
                    f1 = heap_f[U(c)]
                    f2 = heap_f[U(c + 1)]
                    f3 = heap_f[U(c + 2)]
                    f4 = heap_f[U(c + 3)]
                    s12 = f2 < f1
                    s34 = f4 < f3
                    fa = f2 if s12 else f1
                    fb = f4 if s34 else f3
                    sb = fb < fa
                    c += np.int64(s12) + sb * (2 + np.int64(s34) - np.int64(s12))
                    moved = heap_node[U(c)]
                    heap_node[U(i)] = moved
                    heap_f[U(i)] = heap_f[U(c)]
                    cell[U(2 * np.int64(moved) + 1)] = open_mark | i
                    i = c
                while i > 0:  # the last entry is large: this rarely climbs
                    p = (i - 1) >> 2
                    fp = heap_f[U(p)]
                    if not f < fp:
                        break
                    moved = heap_node[U(p)]
                    heap_node[U(i)] = moved
                    heap_f[U(i)] = fp
                    cell[U(2 * np.int64(moved) + 1)] = open_mark | i
                    i = p
                heap_node[U(i)] = node
                heap_f[U(i)] = f
                cell[U(2 * np.int64(node) + 1)] = open_mark | i
        else:
            break
        g_counts = cell[U(2 * cur)]
        cell[U(2 * cur)] = closed_g
        cell[U(2 * cur + 1)] = closed_mark
        expansions += 1
        a = g_counts >> 32
        b = g_counts & low
        k_in = np.int64(cellb[U(2 * cur + 1)])
        if cur == goal:
            n = 1
            node = cur
            while node != start:
                node -= off[U(cellb[U(2 * node + 1)])]
                n += 1
            node = cur
            j = n
            while j > 0:
                j -= 1
                y = node // pw
                path[U(2 * j)] = node - y * pw - 1
                path[U(2 * j + 1)] = y - 1
                node -= off[U(cellb[U(2 * node + 1)])]
            return n, expansions, float(a) + float(b) * SQRT2
        cy = cur // pw
        dx0 = cur - cy * pw - gx
        dy0 = cy - gy
        parent_moves = cellb[U(2 * (cur - off[U(k_in)]))]
        m = np.int64(cellb[U(2 * cur)] & ~_PRUNE[U(k_in), U(parent_moves)])
        g_straight = float(a + 1) + float(b) * SQRT2
        g_diagonal = float(a) + float(b + 1) * SQRT2
        while m != 0:
            k = _LOWEST_BIT[U(m)]
            m &= m - 1
            nb = cur + off[U(k)]
            info = cell[U(2 * nb + 1)]
            diagonal = k >= 4
            ng = g_diagonal if diagonal else g_straight
            seen = (info >> 33) == gen
            if seen:
                q = cell[U(2 * nb)]
                if ng >= float(q >> 32) + float(q & low) * SQRT2:
                    continue
            ddx = abs(dx0 + MOVE_DX[U(k)])
            ddy = abs(dy0 + MOVE_DY[U(k)])
            lo = min(ddx, ddy)
            na = a + 1 - diagonal
            nd = b + diagonal
            f = float(na + max(ddx, ddy) + h_sign * lo) + float(nd + h_diag * lo) * SQRT2
            cell[U(2 * nb)] = (na << 32) | nd
            cellb[U(2 * nb + 1)] = k
            if seen:
                i = info & low
                if i == low:  # on the stack (f cannot drop below f_cur): the new g is enough
                    continue
            elif f == f_cur:
                stack[U(n_stack)] = nb
                n_stack += 1
                cell[U(2 * nb + 1)] = on_stack
                continue
            else:
                i = size
                size += 1
                if i & 3 == 1:  # first of a new sibling group: its empty slots must lose
                    heap_f[U(i + 1)] = np.inf
                    heap_f[U(i + 2)] = np.inf
                    heap_f[U(i + 3)] = np.inf
            while i > 0:  # insert or decrease-key: sift up from where it stands
                p = (i - 1) >> 2
                fp = heap_f[U(p)]
                if not f < fp:
                    break
                moved = heap_node[U(p)]
                heap_node[U(i)] = moved
                heap_f[U(i)] = fp
                cell[U(2 * np.int64(moved) + 1)] = open_mark | i
                i = p
            heap_node[U(i)] = nb
            heap_f[U(i)] = f
            cell[U(2 * nb + 1)] = open_mark | i
    return 0, expansions, np.inf


class SearchSpace(NamedTuple):
    """One map's A* work arrays, as compiled code reads them (:meth:`AStar.search_space`; a
    caller's own compiled loop passes it to :func:`find_path`).

    ``cellb`` uint8 (2 per padded cell: legal moves, the move that reached it), ``pw`` the
    padded width, ``eight`` 8-connected, ``cell`` int64 (2 per padded cell: g, info),
    ``heap_f`` float64, ``heap_node`` and ``stack`` int32 (a free cell's room each, + 8),
    ``path`` int64 (``x, y`` pairs of the last path found, start first), ``gen`` int64 ``(1,)``
    the generation of the last query (marks the per-cell arrays as this query's).
    """

    cellb: np.ndarray
    pw: int
    eight: bool
    cell: np.ndarray
    heap_f: np.ndarray
    heap_node: np.ndarray
    stack: np.ndarray
    path: np.ndarray
    gen: np.ndarray


def move_bytes(padded: np.ndarray, eight: bool = True, corner_cutting: bool = False) -> np.ndarray:
    """The legal-move bytes of :attr:`SearchSpace.cellb` (uint8, 2 per padded cell) for the
    passable map ``padded`` (uint8 ``(H + 2, W + 2)``, 1 passable, a blocked border)."""
    flat = np.ascontiguousarray(padded, dtype=np.uint8).ravel()
    return _cell_bytes(flat, padded.shape[1], eight, corner_cutting)


def new_search_space(cellb: np.ndarray, pw: int, eight: bool, free_cells: int) -> SearchSpace:
    """Fresh work arrays round ``cellb`` (a map's legal-move bytes, :class:`SearchSpace`) for a
    map of padded width ``pw`` with at most ``free_cells`` free cells."""
    cap = free_cells + 8  # + the heap's sentinel slots
    return SearchSpace(
        cellb,
        pw,
        eight,
        np.zeros(cellb.size, dtype=np.int64),  # 2 per padded cell, as cellb
        np.empty(cap, dtype=np.float64),
        np.empty(cap, dtype=np.int32),
        np.empty(cap, dtype=np.int32),
        np.empty(2 * cap, dtype=np.int64),
        np.zeros(1, dtype=np.int64),
    )


@numba.njit(cache=True, nogil=True)
def find_path(space: SearchSpace, sx: int, sy: int, gx: int, gy: int) -> tuple[int, int, float]:
    """A* on ``space`` from cell ``(sx, sy)`` to ``(gx, gy)`` (both free); returns ``(cells,
    expansions, length)``, ``cells`` 0 if no path exists, the path in ``space.path[: 2 * cells]``
    as ``x, y`` pairs, start first. Each query takes the next generation, so the per-cell arrays
    need no clearing; only when the generation would overflow its bits are they cleared."""
    gen = space.gen[0] + 1
    if gen >= 1 << 29:  # the mark would overflow info: forget every query so far
        space.cell[:] = 0
        gen = 1
    space.gen[0] = gen
    pw = space.pw
    return _search(
        space.cellb, pw, (sy + 1) * pw + sx + 1, (gy + 1) * pw + gx + 1, space.eight, space.cell,
        space.heap_f, space.heap_node, space.stack, gen, space.path,
    )  # fmt: skip


class AStar:
    """A* on one map, reusing its work arrays across queries.

    Args:
        grid: the map.
        connectivity: 8 (octile, default) or 4.
        corner_cutting: allow a diagonal step past a blocked side cell (off by default, the
            MovingAI rule).

    ``plan(start, goal)`` returns a :class:`PlanResult` whose ``length`` is the optimal cost.
    """

    name = "astar"

    def __init__(self, grid: Grid, connectivity: int = 8, corner_cutting: bool = False) -> None:
        if connectivity not in (4, 8):
            raise ArgumentError(f"connectivity {connectivity} must be 4 or 8")
        self.grid = grid
        self.connectivity = connectivity
        self.corner_cutting = corner_cutting
        h, w = grid.shape
        self._w, self._h, self._pw = w, h, w + 2
        padded = np.zeros((h + 2, w + 2), dtype=np.uint8)
        padded[1:-1, 1:-1] = grid.free
        self._free = padded.tobytes()  # for the fast validity test in plan()
        self._eight = connectivity == 8
        # Grid caps maps at 2^28 cells, so padded indices and heap positions fit int32.
        cellb = move_bytes(padded, self._eight, corner_cutting)
        self._space = new_search_space(cellb, self._pw, self._eight, int(np.count_nonzero(grid.free)))

    def search_space(self) -> SearchSpace:
        """The map's work arrays, for a compiled caller's own queries (:func:`find_path`) that
        must share the generations of this object's (a caller that repairs a route in a
        compiled loop on this map)."""
        return self._space

    def plan(self, start: Cell, goal: Cell) -> PlanResult:
        """The optimal path from ``start`` to ``goal`` (both free cells, else :class:`InvalidPose`)."""
        t0 = time.perf_counter()
        w, h, pw, free = self._w, self._h, self._pw, self._free
        sx, sy, gx, gy = int(start[0]), int(start[1]), int(goal[0]), int(goal[1])
        s = (sy + 1) * pw + sx + 1
        g = (gy + 1) * pw + gx + 1
        if not (0 <= sx < w and 0 <= sy < h and free[s]):
            self.grid.require_free(start, "start")  # raises, with the reason
        if not (0 <= gx < w and 0 <= gy < h and free[g]):
            self.grid.require_free(goal, "goal")
        n, expansions, length = find_path(self._space, sx, sy, gx, gy)
        if n == 0:
            return PlanResult(
                self.name,
                False,
                expansions=expansions,
                seconds=time.perf_counter() - t0,
                reason=f"not connected: no path from {(sx, sy)} to {(gx, gy)}",
            )
        xy = iter(self._space.path[: 2 * n].tolist())
        cells = list(zip(xy, xy, strict=True))
        return PlanResult(self.name, True, cells, length, expansions, time.perf_counter() - t0)


def astar(
    grid: Grid, start: Cell, goal: Cell, *, connectivity: int = 8, corner_cutting: bool = False
) -> PlanResult:
    """One A* query; for many queries on one map build an :class:`AStar` once and reuse it."""
    return AStar(grid, connectivity, corner_cutting).plan(start, goal)
