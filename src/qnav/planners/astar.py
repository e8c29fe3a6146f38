"""A*: the optimal grid path under the move rule of SPEC section 1, the yardstick for length.

8-connected octile moves (1 straight, sqrt(2) diagonal) without corner cutting by default, as
the MovingAI benchmarks assume; 4-connected moves and corner cutting are options.

Why it is fast: the search is one compiled (numba) function over flat arrays. The grid is padded
with a blocked border so neighbours need no bounds checks; the open list is an indexed binary
heap (decrease-key, so it never holds more than one entry per cell); per-cell arrays are reused
across queries on the same map and invalidated with a generation counter instead of being cleared.
Ties on f are broken toward the larger g, which expands far fewer cells on open maps.
"""

from __future__ import annotations

import time

import numba
import numpy as np

from qnav.errors import ArgumentError
from qnav.planners.result import PlanResult
from qnav.world.grid import Cell, Grid

SQRT2 = 1.4142135623730951


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _less(fa: float, ga: float, fb: float, gb: float) -> bool:
    # Smaller f first; on a tie the deeper node (larger g) first.
    return fa < fb or (fa == fb and ga > gb)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _move_masks(passable: np.ndarray, pw: int, eight: bool, corner_cutting: bool) -> np.ndarray:
    """Per padded cell, a bit per legal move (bit k for offset k of :data:`_OFFSETS`).

    Computed once per map, so the search tests one bit instead of up to three cells.
    """
    n = passable.size
    ox = np.array([1, 0, -1, 0, 1, -1, -1, 1])
    oy = np.array([0, -1, 0, 1, -1, -1, 1, 1])
    masks = np.zeros(n, dtype=np.uint8)
    n_moves = 8 if eight else 4
    for cur in range(pw, n - pw):
        if passable[cur] == 0:
            continue
        m = 0
        for k in range(n_moves):
            nb = cur + oy[k] * pw + ox[k]
            if passable[nb] == 0:
                continue
            side_blocked = passable[cur + ox[k]] == 0 or passable[cur + oy[k] * pw] == 0
            if k >= 4 and not corner_cutting and side_blocked:
                continue
            m |= 1 << k
        masks[cur] = m
    return masks


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _search(
    masks: np.ndarray,  # uint8 per padded cell: legal moves, from _move_masks
    pw: int,  # padded width
    start: int,
    goal: int,
    eight: bool,
    g: np.ndarray,  # float64 per cell
    parent: np.ndarray,  # int64 per cell
    info: np.ndarray,  # int64 per cell: (mark << 32) | heap position; mark 2*gen open, 2*gen+1 closed
    heap_node: np.ndarray,  # int64
    heap_f: np.ndarray,  # float64
    heap_g: np.ndarray,  # float64
    gen: int,
    path_out: np.ndarray,  # int64, room for every cell
) -> tuple[int, int, float]:
    """Returns ``(path_cells, expansions, length)``; ``path_cells`` is 0 if no path exists.

    The path is written to ``path_out[:path_cells]`` as padded indices, goal first. One int64
    per cell holds both the open/closed mark of this query and the cell's heap position, so a
    neighbour test costs one load.
    """
    gx, gy = goal % pw, goal // pw
    ox = np.array([1, 0, -1, 0, 1, -1, -1, 1])
    oy = np.array([0, -1, 0, 1, -1, -1, 1, 1])
    off = oy * pw + ox
    cost = np.array([1.0, 1.0, 1.0, 1.0, SQRT2, SQRT2, SQRT2, SQRT2])
    n_moves = 8 if eight else 4
    open_mark = np.int64(2 * gen) << 32
    closed_mark = np.int64(2 * gen + 1) << 32
    hi = np.int64(-1) << 32
    lo = (np.int64(1) << 32) - 1

    g[start] = 0.0
    parent[start] = -1
    heap_node[0], heap_f[0], heap_g[0] = start, 0.0, 0.0
    info[start] = open_mark
    size = 1
    expansions = 0
    while size > 0:
        cur = heap_node[0]
        size -= 1
        if size > 0:  # move the last entry to the root and sift it down
            node, f, gg = heap_node[size], heap_f[size], heap_g[size]
            i = 0
            while True:
                c = 2 * i + 1
                if c >= size:
                    break
                r = c + 1
                if r < size and _less(heap_f[r], heap_g[r], heap_f[c], heap_g[c]):
                    c = r
                if not _less(heap_f[c], heap_g[c], f, gg):
                    break
                moved = heap_node[c]
                heap_node[i], heap_f[i], heap_g[i] = moved, heap_f[c], heap_g[c]
                info[moved] = open_mark | i
                i = c
            heap_node[i], heap_f[i], heap_g[i] = node, f, gg
            info[node] = open_mark | i
        info[cur] = closed_mark
        expansions += 1
        if cur == goal:
            n = 0
            node = cur
            while node != -1:
                path_out[n] = node
                n += 1
                node = parent[node]
            return n, expansions, g[cur]
        gcur = g[cur]
        cy = cur // pw
        cx = cur - cy * pw
        m = masks[cur]
        for k in range(n_moves):
            if not (m >> k) & 1:
                continue
            nb = cur + off[k]
            st = info[nb]
            tag = st & hi
            if tag == closed_mark:
                continue
            ng = gcur + cost[k]
            is_open = tag == open_mark
            if is_open and ng >= g[nb]:
                continue
            ddx, ddy = abs(cx + ox[k] - gx), abs(cy + oy[k] - gy)
            if eight:
                f = ng + max(ddx, ddy) + (SQRT2 - 1.0) * min(ddx, ddy)
            else:
                f = ng + float(ddx + ddy)
            g[nb] = ng
            parent[nb] = cur
            if is_open:  # decrease-key: sift up from where it stands
                i = st & lo
            else:
                i = size
                size += 1
            while i > 0:
                p = (i - 1) >> 1
                if not _less(f, ng, heap_f[p], heap_g[p]):
                    break
                moved = heap_node[p]
                heap_node[i], heap_f[i], heap_g[i] = moved, heap_f[p], heap_g[p]
                info[moved] = open_mark | i
                i = p
            heap_node[i], heap_f[i], heap_g[i] = nb, f, ng
            info[nb] = open_mark | i
    return 0, expansions, np.inf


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
        self._pw = w + 2
        padded = np.zeros((h + 2, w + 2), dtype=np.uint8)
        padded[1:-1, 1:-1] = grid.free
        self._masks = _move_masks(padded.ravel(), self._pw, connectivity == 8, corner_cutting)
        n = padded.size
        self._g = np.empty(n, dtype=np.float64)
        self._parent = np.empty(n, dtype=np.int64)
        self._info = np.zeros(n, dtype=np.int64)
        cap = int(np.count_nonzero(grid.free)) + 1
        self._heap_node = np.empty(cap, dtype=np.int64)
        self._heap_f = np.empty(cap, dtype=np.float64)
        self._heap_g = np.empty(cap, dtype=np.float64)
        self._path = np.empty(cap, dtype=np.int64)
        self._gen = 0

    def _index(self, cell: Cell) -> int:
        return (cell[1] + 1) * self._pw + cell[0] + 1

    def plan(self, start: Cell, goal: Cell) -> PlanResult:
        """The optimal path from ``start`` to ``goal`` (both free cells, else :class:`InvalidPose`)."""
        t0 = time.perf_counter()
        start = self.grid.require_free(start, "start")
        goal = self.grid.require_free(goal, "goal")
        if 2 * self._gen + 3 >= np.iinfo(np.int32).max:
            self._info[:] = 0
            self._gen = 0
        self._gen += 1
        n, expansions, length = _search(
            self._masks,
            self._pw,
            self._index(start),
            self._index(goal),
            self.connectivity == 8,
            self._g,
            self._parent,
            self._info,
            self._heap_node,
            self._heap_f,
            self._heap_g,
            self._gen,
            self._path,
        )
        seconds = time.perf_counter() - t0
        if n == 0:
            return PlanResult(
                self.name,
                False,
                expansions=int(expansions),
                seconds=seconds,
                reason=f"no path from {start} to {goal}: they are not connected",
            )
        idx = self._path[:n][::-1].astype(np.int64)
        xs, ys = idx % self._pw - 1, idx // self._pw - 1
        cells = list(zip(xs.tolist(), ys.tolist(), strict=True))
        return PlanResult(self.name, True, cells, float(length), int(expansions), seconds)


def astar(
    grid: Grid, start: Cell, goal: Cell, *, connectivity: int = 8, corner_cutting: bool = False
) -> PlanResult:
    """One A* query; for many queries on one map build an :class:`AStar` once and reuse it."""
    return AStar(grid, connectivity, corner_cutting).plan(start, goal)
