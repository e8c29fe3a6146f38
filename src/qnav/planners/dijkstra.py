"""Dijkstra by scipy.sparse.csgraph: an independent reference for A*'s optimal lengths.

Slower than :mod:`qnav.planners.astar` (it settles the whole map from the start) but written
by other hands, so tests and ``qnav bench astar`` use it to check and time A*.
"""

from __future__ import annotations

import time

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from qnav.planners.result import PlanResult
from qnav.robot.headings import DIAGONAL_COST, HEADING_DX, HEADING_DY
from qnav.world.grid import Cell, Grid

#: The heading steps in the order of the graph's edges (east, south, west, north, then south-east,
#: north-east, south-west, north-west); the diagonal four only when 8-connected.
_EDGE_HEADINGS = (0, 6, 4, 2, 7, 1, 5, 3)


def grid_graph(grid: Grid, connectivity: int = 8, corner_cutting: bool = False) -> csr_matrix:
    """The move graph of ``grid`` as a sparse matrix over cells ``y * width + x``.

    Edges follow the move rule: orthogonal weight 1, diagonal sqrt(2), a diagonal only when
    both side cells are free unless ``corner_cutting``.
    """
    h, w = grid.shape
    free = grid.free
    ids = np.arange(h * w).reshape(h, w)
    rows, cols, weights = [], [], []
    for heading in _EDGE_HEADINGS[: 8 if connectivity == 8 else 4]:
        dx, dy = int(HEADING_DX[heading]), int(HEADING_DY[heading])
        ys0, ys1 = max(0, -dy), h - max(0, dy)
        xs0, xs1 = max(0, -dx), w - max(0, dx)
        ok = free[ys0:ys1, xs0:xs1] & free[ys0 + dy : ys1 + dy, xs0 + dx : xs1 + dx]
        if dx != 0 and dy != 0 and not corner_cutting:
            ok &= free[ys0:ys1, xs0 + dx : xs1 + dx] & free[ys0 + dy : ys1 + dy, xs0:xs1]
        src = ids[ys0:ys1, xs0:xs1][ok]
        dst = ids[ys0 + dy : ys1 + dy, xs0 + dx : xs1 + dx][ok]
        rows.append(src)
        cols.append(dst)
        weights.append(np.full(src.size, DIAGONAL_COST if dx and dy else 1.0))
    return csr_matrix(
        (np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))),
        shape=(h * w, h * w),
    )


class Dijkstra:
    """Reference planner: scipy's Dijkstra on :func:`grid_graph`. ``expansions`` is the number
    of cells it settled (every cell reachable from the start)."""

    name = "dijkstra"

    def __init__(self, grid: Grid, connectivity: int = 8, corner_cutting: bool = False) -> None:
        self.grid = grid
        self.graph = grid_graph(grid, connectivity, corner_cutting)

    def distances(self, start: Cell) -> np.ndarray:
        """Optimal lengths from ``start`` to every cell, shape ``(height, width)``; ``inf`` where
        unreachable."""
        start = self.grid.require_free(start, "start")
        d = dijkstra(self.graph, indices=start[1] * self.grid.width + start[0])
        return np.asarray(d).reshape(self.grid.shape)

    def plan(self, start: Cell, goal: Cell) -> PlanResult:
        """The optimal path from ``start`` to ``goal``."""
        t0 = time.perf_counter()
        start = self.grid.require_free(start, "start")
        goal = self.grid.require_free(goal, "goal")
        w = self.grid.width
        dist, pred = dijkstra(self.graph, indices=start[1] * w + start[0], return_predecessors=True)
        target = goal[1] * w + goal[0]
        settled = int(np.count_nonzero(np.isfinite(dist)))
        if not np.isfinite(dist[target]):
            return PlanResult(
                self.name,
                False,
                expansions=settled,
                seconds=time.perf_counter() - t0,
                reason=f"not connected: no path from {start} to {goal}",
            )
        chain = [target]
        while chain[-1] != start[1] * w + start[0]:
            chain.append(int(pred[chain[-1]]))
        cells = [(c % w, c // w) for c in reversed(chain)]
        return PlanResult(self.name, True, cells, float(dist[target]), settled, time.perf_counter() - t0)
