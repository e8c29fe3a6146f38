"""D* Lite (Koenig and Likhachev, 2002): shortest paths to a fixed goal, repaired incrementally as
the robot moves and learns of blocked cells, instead of searched again from scratch.

The algorithm is the optimized version of the paper (its Figure 4). The search runs backward from
the goal; each vertex ``s`` has ``g(s)`` and the one-step lookahead
``rhs(s) = min over successors s' of c(s, s') + g(s')`` (0 at the goal), and the priority queue
holds the vertices with ``g != rhs`` keyed
``[min(g, rhs) + h(s_start, s) + km, min(g, rhs)]``, compared lexicographically. When edge costs
change, ``km`` grows by ``h(s_last, s_start)`` (the robot has moved since ``km`` last caught up,
so every old key stays a lower bound without reordering the queue), the changed edges' tail vertices get
their ``rhs`` fixed edge by edge (a cheaper edge can only lower it; a dearer one matters only if
``rhs`` came through it) and ComputeShortestPath runs again from the queue as it stands.

**The graph** is A*'s move rule (:mod:`qnav.planners.astar`) on the robot's known map under the
freespace assumption (unseen cells count as free): 8-connected moves of cost 1 and sqrt(2) (or
4-connected), and a diagonal step only when both side cells are passable unless corner cutting
is on. A cell changing state changes the edges at it and, for the corner rule, the diagonal
edges between its four side neighbours; those are the edges repaired. ``h`` is the octile
(Manhattan when 4-connected) distance, consistent for both rules.

**Exact arithmetic.** Every cost is ``a + b*sqrt(2)`` with integer ``a``, ``b``, so g, rhs,
``km`` and the keys are kept as the counts packed in one ``int64`` (``a << 32 | b``; adding two
costs adds the words), and compared through ``float(a) + float(b) * sqrt(2)``, one expression
per value: equal costs give equal floats, however they were summed, so the paper's equality
tests (``rhs(s) == c(s, u) + g_old``) and the tie-breaking are exact. ``INF`` (2**62) is
infinity.

**The route** is the paper's: from ``s_start`` step to ``argmin over successors s' of
c(s, s') + g(s')``, ties to the first move in A*'s move order (east, north, west, south,
north-east, north-west, south-west, south-east). The route is a shortest path on the known
map, but among equally short paths it may pick another than A*'s (which prefers the deepest
cell among equal f values); its length is always the same.

**Compiled.** The search is numba functions over flat arrays of the map padded with a blocked
border (no bounds checks): g and rhs as one ``(2, cells)`` array, the queue a binary heap with
decrease-key (a position per cell, :mod:`qnav.planners.keyed_heap`).
"""

from __future__ import annotations

import numba
import numpy as np

from qnav.errors import ArgumentError
from qnav.planners.astar import MOVE_DX, MOVE_DY
from qnav.planners.keyed_heap import heap_remove, heap_set, key_less
from qnav.robot.headings import DIAGONAL_COST as SQRT2
from qnav.world.grid import Cell

#: Infinity as a packed cost (no real cost comes near: a map has at most 2**28 cells).
INF = np.int64(1) << np.int64(62)
_LOW = (np.int64(1) << np.int64(32)) - np.int64(1)
_STRAIGHT = np.int64(1) << np.int64(32)  # cost 1: one straight step
_DIAGONAL = np.int64(1)  # cost sqrt(2): one diagonal step
# The scalar state, one int64 array: the heap's size (first: the heap reads it there), where
# the robot stands, where it stood when km last caught up, km, the goal, the padded width, the
# move rule (bit 0: 8-connected, bit 1: corner cutting) and the expansions so far.
SIZE, START, LAST, KM, GOAL, PW, RULE, EXPANSIONS = range(8)
_G, _RHS = 0, 1


@numba.njit(cache=True, nogil=True, inline="always")
def _val(p: np.int64) -> float:
    """The value of a packed cost."""
    if p >= INF:
        return np.inf
    return float(p >> 32) + float(p & _LOW) * SQRT2


@numba.njit(cache=True, nogil=True, inline="always")
def _add(a: np.int64, b: np.int64) -> np.int64:
    return INF if a >= INF or b >= INF else a + b


@numba.njit(cache=True, nogil=True)
def _h(a: int, b: int, st: np.ndarray) -> np.int64:
    """The heuristic between padded cells ``a`` and ``b``, packed: octile or Manhattan."""
    pw = st[PW]
    ay = a // pw
    by = b // pw
    dx = abs((a - ay * pw) - (b - by * pw))
    dy = abs(ay - by)
    if st[RULE] & 1:
        lo = min(dx, dy)
        return np.int64(max(dx, dy) - lo) * _STRAIGHT + np.int64(lo)
    return np.int64(dx + dy) * _STRAIGHT


@numba.njit(cache=True, nogil=True)
def _cost(pas: np.ndarray, u: int, k: int, st: np.ndarray) -> np.int64:
    """The packed cost of move ``k`` from padded cell ``u`` on passable ``pas`` (``INF``: no edge).
    Symmetric: the reverse move has the same cells, so the same cost."""
    rule = st[RULE]
    if k >= 4 and not rule & 1:
        return INF
    pw = st[PW]
    if pas[u] == 0 or pas[u + MOVE_DY[k] * pw + MOVE_DX[k]] == 0:
        return INF
    if k < 4:
        return _STRAIGHT
    if not rule & 2 and (pas[u + MOVE_DX[k]] == 0 or pas[u + MOVE_DY[k] * pw] == 0):
        return INF
    return _DIAGONAL


@numba.njit(cache=True, nogil=True)
def _catch_up(st: np.ndarray) -> None:
    """``km += h(s_last, s_start)``, ``s_last = s_start``: the robot moved since the keys were made."""
    if st[START] != st[LAST]:
        st[KM] += _h(st[LAST], st[START], st)
        st[LAST] = st[START]


@numba.njit(cache=True, nogil=True)
def _key(gr: np.ndarray, u: int, st: np.ndarray) -> tuple[float, float]:
    g = gr[_G, u]
    r = gr[_RHS, u]
    m = g if _val(g) <= _val(r) else r
    if m >= INF:
        return np.inf, np.inf
    return _val(m + _h(st[START], u, st) + st[KM]), _val(m)


@numba.njit(cache=True, nogil=True)
def _update_vertex(
    gr: np.ndarray, hkey: np.ndarray, hnode: np.ndarray, pos: np.ndarray, st: np.ndarray, u: int
) -> None:
    """The paper's UpdateVertex: queue ``u`` (with its key now) while ``g != rhs``, else unqueue it."""
    if gr[_G, u] != gr[_RHS, u]:
        k1, k2 = _key(gr, u, st)
        heap_set(hkey, hnode, pos, st, u, k1, k2)
    elif pos[u] >= 0:
        heap_remove(hkey, hnode, pos, st, u)


@numba.njit(cache=True, nogil=True)
def _min_succ(pas: np.ndarray, gr: np.ndarray, s: int, st: np.ndarray, off: np.ndarray) -> np.int64:
    """``min over successors s' of c(s, s') + g(s')``, packed (``INF``: none)."""
    best = INF
    best_v = np.inf
    for k in range(8):
        c = _cost(pas, s, k, st)
        if c >= INF:
            continue
        t = _add(c, gr[_G, s + off[k]])
        v = _val(t)
        if v < best_v:
            best_v = v
            best = t
    return best


@numba.njit(cache=True, nogil=True)
def compute_shortest_path(
    pas: np.ndarray,
    gr: np.ndarray,
    hkey: np.ndarray,
    hnode: np.ndarray,
    pos: np.ndarray,
    st: np.ndarray,
    off: np.ndarray,
) -> int:
    """The paper's ComputeShortestPath (optimized); returns the vertices expanded."""
    _catch_up(st)
    start = st[START]
    goal = st[GOAL]
    expanded = 0
    while True:
        s1, s2 = _key(gr, start, st)
        t1 = hkey[0, 0] if st[SIZE] > 0 else np.inf
        t2 = hkey[0, 1] if st[SIZE] > 0 else np.inf
        if not (key_less(t1, t2, s1, s2) or _val(gr[_RHS, start]) > _val(gr[_G, start])):
            break
        if st[SIZE] == 0:  # nothing left to expand: start is as good as it gets (unreachable)
            break
        u = hnode[0]
        n1, n2 = _key(gr, u, st)
        if key_less(t1, t2, n1, n2):  # its key grew with km since it was queued
            heap_set(hkey, hnode, pos, st, u, n1, n2)
            continue
        expanded += 1
        if _val(gr[_G, u]) > _val(gr[_RHS, u]):  # overconsistent: settle it
            gu = gr[_RHS, u]
            gr[_G, u] = gu
            heap_remove(hkey, hnode, pos, st, u)
            for k in range(8):
                c = _cost(pas, u, k, st)
                if c >= INF:
                    continue
                s = u + off[k]
                if s != goal:
                    t = c + gu
                    if _val(t) < _val(gr[_RHS, s]):
                        gr[_RHS, s] = t
                _update_vertex(gr, hkey, hnode, pos, st, s)
        else:  # underconsistent: raise it to infinity, fix what leaned on it
            g_old = gr[_G, u]
            gr[_G, u] = INF
            if u != goal and gr[_RHS, u] == g_old:
                gr[_RHS, u] = _min_succ(pas, gr, u, st, off)
            _update_vertex(gr, hkey, hnode, pos, st, u)
            for k in range(8):
                c = _cost(pas, u, k, st)
                if c >= INF:
                    continue
                s = u + off[k]
                if s != goal and gr[_RHS, s] == _add(c, g_old):
                    gr[_RHS, s] = _min_succ(pas, gr, s, st, off)
                _update_vertex(gr, hkey, hnode, pos, st, s)
    st[EXPANSIONS] += expanded
    return expanded


@numba.njit(cache=True, nogil=True)
def _edge_changed(
    pas: np.ndarray,
    gr: np.ndarray,
    hkey: np.ndarray,
    hnode: np.ndarray,
    pos: np.ndarray,
    st: np.ndarray,
    off: np.ndarray,
    u: int,
    v: int,
    c_old: np.int64,
    c_new: np.int64,
) -> None:
    """The paper's repair of the directed edge ``(u, v)`` whose cost went from ``c_old`` to ``c_new``."""
    if u != st[GOAL]:
        if _val(c_old) > _val(c_new):
            t = _add(c_new, gr[_G, v])
            if _val(t) < _val(gr[_RHS, u]):
                gr[_RHS, u] = t
        elif gr[_RHS, u] == _add(c_old, gr[_G, v]):
            gr[_RHS, u] = _min_succ(pas, gr, u, st, off)
    _update_vertex(gr, hkey, hnode, pos, st, u)


@numba.njit(cache=True, nogil=True)
def apply_changes(
    pas: np.ndarray,
    gr: np.ndarray,
    hkey: np.ndarray,
    hnode: np.ndarray,
    pos: np.ndarray,
    st: np.ndarray,
    off: np.ndarray,
    cells: np.ndarray,
    state: np.ndarray,
) -> int:
    """Cells ``cells`` (flat indices ``y * width + x`` of the unpadded map) changed: each is now
    passable where ``state`` (the whole map, flat) is nonzero (a ``bool`` map, or a known map:
    free and unseen are nonzero). Repair the edges whose cost that changed; returns the cells
    whose passability flipped. Before the first flip ``km``
    catches up with the robot's moves (the paper's main loop)."""
    pw = st[PW]
    corner_rule = st[RULE] & 1 and not st[RULE] & 2
    tail = np.empty(12, dtype=np.int64)
    move = np.empty(12, dtype=np.int64)
    old = np.empty(12, dtype=np.int64)
    # The diagonal edges past a cell c: from c+E north-west to c+N, c+N south-west to c+W, c+W
    # south-east to c+S, c+S north-east to c+E.
    corner_from = (1, -pw, -1, pw)
    corner_move = (5, 6, 7, 4)
    flips = 0
    w = pw - 2
    for j in range(cells.size):
        v = 1 if state[cells[j]] != 0 else 0
        c = cells[j] + pw + 1 + 2 * (cells[j] // w)  # padded
        if pas[c] == v:
            continue
        if flips == 0:
            _catch_up(st)
        flips += 1
        n = 0
        for k in range(8):
            tail[n] = c
            move[n] = k
            n += 1
        if corner_rule:
            for i in range(4):
                tail[n] = c + corner_from[i]
                move[n] = corner_move[i]
                n += 1
        for i in range(n):
            old[i] = _cost(pas, tail[i], move[i], st)
        pas[c] = v
        for i in range(n):
            a = tail[i]
            b = a + off[move[i]]
            new = _cost(pas, a, move[i], st)
            if new == old[i]:
                continue
            _edge_changed(pas, gr, hkey, hnode, pos, st, off, a, b, old[i], new)
            _edge_changed(pas, gr, hkey, hnode, pos, st, off, b, a, old[i], new)
    return flips


@numba.njit(cache=True, nogil=True)
def extract_path(pas: np.ndarray, gr: np.ndarray, st: np.ndarray, off: np.ndarray, out: np.ndarray) -> int:
    """The route from ``s_start`` (argmin of ``c + g`` over the successors, ties to the first move)
    into ``out`` as padded cells; returns its cell count, 0 when the goal is unreachable, -1 if it
    did not reach the goal within ``out.size`` cells (inconsistent values: a bug)."""
    s = st[START]
    goal = st[GOAL]
    if gr[_RHS, s] >= INF:
        return 0
    out[0] = s
    n = 1
    while s != goal:
        if n >= out.size:
            return -1
        best = -1
        best_v = np.inf
        for k in range(8):
            c = _cost(pas, s, k, st)
            if c >= INF:
                continue
            v = _val(_add(c, gr[_G, s + off[k]]))
            if v < best_v:
                best_v = v
                best = s + off[k]
        if best < 0:
            return 0
        s = best
        out[n] = s
        n += 1
    return n


class DStarLite:
    """D* Lite toward one goal on a map the robot learns.

    Args:
        passable: ``bool (H, W)``, the known map under the freespace assumption (True: free or
            unseen); copied.
        start, goal: cells ``(x, y)``.
        connectivity: 8 (default) or 4; corner_cutting: A*'s corner rule.

    :meth:`compute` plans; then, as the robot moves, :meth:`move_to`, :meth:`update` with the
    cells whose state changed, and :meth:`compute` again repair the plan; :meth:`path` is the
    route from where the robot stands.
    """

    def __init__(
        self,
        passable: np.ndarray,
        start: Cell,
        goal: Cell,
        connectivity: int = 8,
        corner_cutting: bool = False,
    ) -> None:
        if connectivity not in (4, 8):
            raise ArgumentError(f"connectivity {connectivity} must be 4 or 8")
        h, w = passable.shape
        self._w, self._pw = w, w + 2
        padded = np.zeros((h + 2, w + 2), dtype=np.uint8)
        padded[1:-1, 1:-1] = passable
        self._pas = padded.ravel()
        n = self._pas.size
        self._gr = np.full((2, n), INF, dtype=np.int64)
        self._hkey = np.empty((n, 2), dtype=np.float64)
        self._hnode = np.empty(n, dtype=np.int64)
        self._pos = np.full(n, -1, dtype=np.int64)
        self._off = np.array([MOVE_DY[k] * self._pw + MOVE_DX[k] for k in range(8)], dtype=np.int64)
        self._out = np.empty(n, dtype=np.int64)
        rule = (1 if connectivity == 8 else 0) | (2 if corner_cutting else 0)
        s, g = self._index(start), self._index(goal)
        self._st = np.array([0, s, s, 0, g, self._pw, rule, 0], dtype=np.int64)
        self._gr[_RHS, g] = 0  # Initialize(): the goal queued with key [h(start, goal), 0]
        _update_vertex(self._gr, self._hkey, self._hnode, self._pos, self._st, g)

    def _index(self, cell: Cell) -> int:
        return (int(cell[1]) + 1) * self._pw + int(cell[0]) + 1

    @property
    def expansions(self) -> int:
        """Vertices expanded by every :meth:`compute` so far."""
        return int(self._st[EXPANSIONS])

    @property
    def cost(self) -> float:
        """The planned cost from where the robot stands to the goal (``inf``: unreachable)."""
        return _val(self._gr[_RHS, self._st[START]])

    def move_to(self, cell: Cell) -> None:
        """The robot now stands on ``cell``."""
        self._st[START] = self._index(cell)

    def update(self, changed: np.ndarray, state: np.ndarray) -> int:
        """Cells ``changed`` (``int64`` flat indices ``y * width + x``) changed state: each is now
        passable where ``state`` (``(H, W)``, ``bool``, or a known map whose free and unseen
        cells are nonzero) is nonzero. Repairs their edges; returns the cells whose
        passability flipped (0: the plan stands as it was)."""
        return apply_changes(
            self._pas, self._gr, self._hkey, self._hnode, self._pos, self._st, self._off,
            changed, state.reshape(-1),
        )  # fmt: skip

    def compute(self) -> int:
        """ComputeShortestPath; returns the vertices it expanded."""
        return compute_shortest_path(
            self._pas, self._gr, self._hkey, self._hnode, self._pos, self._st, self._off
        )

    def path(self) -> list[Cell] | None:
        """The route from where the robot stands to the goal, start and goal included; ``None``
        when the goal is unreachable on what is known."""
        n = extract_path(self._pas, self._gr, self._st, self._off, self._out)
        if n < 0:
            raise RuntimeError("D* Lite: the route does not reach the goal (inconsistent g values)")
        if n == 0:
            return None
        idx = self._out[:n]
        ys = idx // self._pw - 1
        xs = idx - (ys + 1) * self._pw - 1
        return list(zip(xs.tolist(), ys.tolist(), strict=True))
