"""Distances to a goal along the free cells (the geodesic distance), for training only.

The robot never senses these: it plans from its 5x5 window and the goal's bearing and straight-line
distance. The trainer knows its own generated maps, though, and can use the distance a shortest
path still has to go as the potential of the reward's shaping (``RewardConfig.w_geodesic``) and to
draw starts a set path distance from the goal (``QLearningConfig.goal_radius``). With that
potential a step along a shortest path is rewarded 0 and any other step less, from the first
visit on, so the table's greedy action is already the right one in a state met once; potential
shaping leaves the optimal policy unchanged (Ng, Harada and Russell, 1999), so the learner still
minimises the path's real costs.

:func:`settle` is Dijkstra's search from the goal over the map's legal moves (``MapView.moves``,
which already holds the corner rule; moves are symmetric, so distances *from* the goal are
distances *to* it), stopped past a bound, in work arrays the caller owns so that one episode
after another allocates nothing.

Training where the map is sensed (``QLearningConfig.known = "sensed"``) takes the potential over
what the robot knows instead: the walls its 5x5 window has shown it this episode
(:func:`sense_walls` into :class:`SeenWalls`), every cell it has not seen taken as free (the
freespace assumption D* Lite plans under). :func:`settle` with ``walls`` searches that map, and
:func:`believed_distance` settles it again whenever a wall the robot sees could change the
distance of the cell it stands on, so a step into what turns out to be a dead end is charged the
moment the window shows it.
"""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np

from qnav.learn.reward import Shaping
from qnav.robot.headings import HEADING_DX, HEADING_DY, N_HEADINGS
from qnav.robot.motion import DIAGONAL_COST
from qnav.robot.sensing import WINDOW_CELLS, WINDOW_OFFSETS


class Field(NamedTuple):
    """Work arrays of :func:`settle` for maps of at most ``cells`` cells: ``dist`` float64
    ``(cells,)`` (``inf`` where unsettled), ``order`` int64 ``(cells,)`` (the settled cells,
    nearest first), ``touched`` int64 ``(cells,)`` (every cell given a distance, to reset),
    ``heap_d`` float64 and ``heap_c`` int64 ``(8 * cells + 1,)`` (the queue), and ``count`` int64
    ``[2]`` (settled cells, touched cells)."""

    dist: np.ndarray
    order: np.ndarray
    touched: np.ndarray
    heap_d: np.ndarray
    heap_c: np.ndarray
    count: np.ndarray


class SeenWalls(NamedTuple):
    """The walls a training episode's robot has seen: ``stamp`` int64 ``(cells,)``, a cell's entry
    equal to ``epoch[0]`` once seen blocked in this episode, and ``epoch`` int64 ``[1]``, the
    episode's number. A new episode forgets the walls by counting on, not by clearing the array."""

    stamp: np.ndarray
    epoch: np.ndarray


def new_walls(cells: int) -> SeenWalls:
    """A :class:`SeenWalls` for maps of at most ``cells`` cells (one entry when 0: unused)."""
    return SeenWalls(np.zeros(max(int(cells), 1), dtype=np.int64), np.zeros(1, dtype=np.int64))


def new_field(cells: int) -> Field:
    """Work arrays for maps of at most ``cells`` cells (one entry when ``cells`` is 0: unused)."""
    n = max(int(cells), 1)
    return Field(
        np.full(n, np.inf),
        np.zeros(n, dtype=np.int64),
        np.zeros(n, dtype=np.int64),
        np.zeros(8 * n + 1),
        np.zeros(8 * n + 1, dtype=np.int64),
        np.zeros(2, dtype=np.int64),
    )


@numba.njit(cache=True, nogil=True)
def _push(heap_d: np.ndarray, heap_c: np.ndarray, n: int, d: float, c: int) -> int:
    i = n
    heap_d[i], heap_c[i] = d, c
    while i > 0:
        parent = (i - 1) >> 1
        if heap_d[parent] <= heap_d[i]:
            break
        heap_d[i], heap_d[parent] = heap_d[parent], heap_d[i]
        heap_c[i], heap_c[parent] = heap_c[parent], heap_c[i]
        i = parent
    return n + 1


@numba.njit(cache=True, nogil=True)
def _pop(heap_d: np.ndarray, heap_c: np.ndarray, n: int) -> tuple[float, int, int]:
    d, c = heap_d[0], heap_c[0]
    n -= 1
    heap_d[0], heap_c[0] = heap_d[n], heap_c[n]
    i = 0
    while True:
        left = 2 * i + 1
        if left >= n:
            break
        child = left
        if left + 1 < n and heap_d[left + 1] < heap_d[left]:
            child = left + 1
        if heap_d[i] <= heap_d[child]:
            break
        heap_d[i], heap_d[child] = heap_d[child], heap_d[i]
        heap_c[i], heap_c[child] = heap_c[child], heap_c[i]
        i = child
    return d, c, n


@numba.njit(cache=True, nogil=True, inline="always")
def _believed_open(view, walls, x: int, y: int, h: int, corner_cutting: bool) -> bool:  # type: ignore[no-untyped-def]
    """Whether forward along heading ``h`` from ``(x, y)`` is legal on the map the robot believes:
    the cell ahead inside the map and not seen blocked, and for a diagonal without corner cutting
    neither side cell seen blocked (every cell not seen is taken as free)."""
    w, x2, y2 = view.width, x + HEADING_DX[h], y + HEADING_DY[h]
    if not (0 <= x2 < w and 0 <= y2 < view.height):
        return False
    stamp, now = walls.stamp, walls.epoch[0]
    if stamp[y2 * w + x2] == now:
        return False
    if h & 1 and not corner_cutting:
        return stamp[y * w + x2] != now and stamp[y2 * w + x] != now
    return True


@numba.njit(cache=True, nogil=True)
def settle(view, field, gx: int, gy: int, bound: float, walls=None, corner_cutting=False) -> int:  # type: ignore[no-untyped-def]
    """Path distances from ``(gx, gy)`` on ``view`` into ``field.dist`` (cells ``y * width + x``
    of the map, ``inf`` beyond ``bound`` or unreached), the settled cells nearest first into
    ``field.order``; returns how many were settled. The cells the previous call touched are
    reset first, so calls follow one another without clearing the whole array.

    With ``walls`` (:class:`SeenWalls`) the search runs on the map the robot believes: the
    walls seen so far blocked, every other cell free, under the move rule ``corner_cutting``."""
    dist, order, touched = field.dist, field.order, field.touched
    heap_d, heap_c, count = field.heap_d, field.heap_c, field.count
    for i in range(count[1]):
        dist[touched[i]] = np.inf
    w = view.width
    n_touched, settled, n = 1, 0, 0
    start = gy * w + gx
    dist[start] = 0.0
    touched[0] = start
    n = _push(heap_d, heap_c, n, 0.0, start)
    while n > 0:
        d, c, n = _pop(heap_d, heap_c, n)
        if d > bound:  # every queued distance is at least this one
            break
        if d > dist[c]:  # a stale entry: the cell was settled nearer
            continue
        order[settled] = c
        settled += 1
        x, y = c % w, c // w
        bits = view.moves[view.base + c]
        for h in range(N_HEADINGS):
            legal = (bits >> h) & 1 != 0
            if walls is not None and not legal:  # a move the map forbids may look open
                legal = _believed_open(view, walls, x, y, h, corner_cutting)
            if legal:
                c2 = (y + HEADING_DY[h]) * w + x + HEADING_DX[h]
                d2 = d + (DIAGONAL_COST if h & 1 else 1.0)
                if d2 < dist[c2]:
                    if dist[c2] == np.inf:
                        touched[n_touched] = c2
                        n_touched += 1
                    dist[c2] = d2
                    n = _push(heap_d, heap_c, n, d2, c2)
    # A cell reached but not settled lies beyond the bound (a nearer one would have come off
    # the queue before it): it reads as unreached.
    for i in range(n_touched):
        if dist[touched[i]] > bound:
            dist[touched[i]] = np.inf
    count[0], count[1] = settled, n_touched
    return settled


@numba.njit(cache=True, nogil=True)
def sense_walls(view, walls, dist, bound: float, x: int, y: int) -> float:  # type: ignore[no-untyped-def]
    """Mark the blocked cells of the window at ``(x, y)`` (the map's 24 window bits) as seen, and
    return the lowest path distance a new one can change: cells of ``dist`` below it keep theirs.

    Why: blocking cells only lengthens paths, so a cell ``p`` keeps its distance when its
    shortest path survives. Every cell ``u`` of that path has ``dist[u] <= dist[p]``; a new wall
    ``c`` on it, or beside one of its diagonal steps, is such a ``u`` or an orthogonal neighbour
    of one, so ``dist[c] <= dist[p] + 1``. A cell with ``dist[p] < dist[c] - 1`` for every new
    ``c`` therefore keeps its distance. A wall past the search's bound (``inf``) is at least ``bound``
    away; one with no neighbour within the bound cannot touch a settled cell at all. ``inf``:
    nothing new that matters. Cells outside the map are left alone: no move reaches them."""
    w, h = view.width, view.height
    bits = view.windows[view.base + y * w + x]
    stamp, now = walls.stamp, walls.epoch[0]
    lowest = np.inf
    for i in range(WINDOW_CELLS):
        x2, y2 = x + WINDOW_OFFSETS[i, 0], y + WINDOW_OFFSETS[i, 1]
        if not (bits >> i) & 1 and 0 <= x2 < w and 0 <= y2 < h and stamp[y2 * w + x2] != now:
            stamp[y2 * w + x2] = now
            near = np.inf  # the nearest settled cell of the wall's 3x3
            for ny in range(max(y2 - 1, 0), min(y2 + 2, h)):
                for nx in range(max(x2 - 1, 0), min(x2 + 2, w)):
                    near = min(near, dist[ny * w + nx])
            if near < np.inf:
                d = dist[y2 * w + x2]
                lowest = min(lowest, (d if d < np.inf else bound) - 1.0)
    return lowest


@numba.njit(cache=True, nogil=True)
def believed_distance(  # type: ignore[no-untyped-def]
    view, field, walls, gx: int, gy: int, bound: float, corner_cutting: bool, x: int, y: int, stale: float
) -> tuple[float, float]:
    """The robot at ``(x, y)`` senses its window; returns ``(g, stale)``: its path distance to
    ``(gx, gy)`` on the map it now believes (capped at ``bound``), and the distance from which
    ``field`` may be out of date (``inf``: nowhere). The caller passes back the ``stale`` it got
    last; the field is settled again only when the robot's own cell is at or past it
    (:func:`sense_walls` says why the cells below keep their distances)."""
    stale = min(stale, sense_walls(view, walls, field.dist, bound, x, y))
    c = y * view.width + x
    if stale <= field.dist[c] < np.inf:
        settle(view, field, gx, gy, bound, walls, corner_cutting)
        stale = np.inf
    return min(field.dist[c], bound), stale


_POTENTIAL, _DIFFERENCE = int(Shaping.POTENTIAL), int(Shaping.DIFFERENCE)


@numba.njit(cache=True, nogil=True, inline="always")
def path_shaping(shaping: int, gamma: float, weight: float, g1: float, g2: float, terminal: bool) -> float:
    """The path-distance term of the step's shaping, from the path distances ``g1`` before and
    ``g2`` after the step (each capped at the search's bound): its potential is ``-weight`` times
    the path distance to the goal, 0 at the end of an episode under potential shaping, as the rest
    of the potential (:mod:`qnav.learn.reward`). ``g1`` is the value the step before took as its
    ``g2``, so the terms telescope even when the distances change in between."""
    if shaping == _POTENTIAL:
        return weight * g1 - (0.0 if terminal else gamma * weight * g2)
    if shaping == _DIFFERENCE:
        return weight * (g1 - g2)
    return 0.0
