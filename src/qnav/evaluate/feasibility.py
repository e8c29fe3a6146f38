"""Whether a pair among moving obstacles can be done at all: a proof that it cannot.

A walker or a patrol that paces a one-cell corridor on the only way from start to goal keeps every
robot out for ever, and no planner should be blamed for that pair. :func:`blocking_obstacle`
proves it, one obstacle at a time, by a search over the joint state (robot cell, obstacle
position) in which each step

- the robot may move to any of its 8 neighbours that the static map's move rule allows (its
  heading and turns ignored) or stay, onto a cell the obstacle does not cover now; then
- the obstacle may take any move of its kind (a walker: a cell east, north, west or south within
  its ``span``; a patrol: a cell either way along its ``axis`` within its ``span``) or stay,
  onto cells of the static map that cover neither the robot, the start nor the goal,

the other obstacles are gone and the step budget is unlimited. Each of these only gives the robot
more than a run does (:class:`~qnav.world.obstacle_schedule.ObstacleWorld`: the robot acts, then
the obstacles take their step and never move onto it), so when even this search cannot reach the
goal, no planner can: the pair is impossible. A blink is never proof (it is absent part of each
cycle). The converse does not hold: the obstacles' actual draws, several obstacles together or the
budget can still make a pair impossible that this does not prove.
"""

from __future__ import annotations

import numba
import numpy as np

from qnav.robot.headings import HEADING_DX, HEADING_DY, N_HEADINGS
from qnav.robot.motion import move_masks
from qnav.world.moving_obstacle import Obstacle
from qnav.world.obstacle_schedule import ObstacleSchedule

# An obstacle's moves: the walker's and the patrol's unit steps are generated from these.
_WALK_STEPS = ((1, 0), (0, -1), (-1, 0), (0, 1))


def blocking_obstacle(schedule: ObstacleSchedule, *, corner_cutting: bool = False) -> int | None:
    """The index of an obstacle of ``schedule`` that alone keeps every robot from its goal, for
    ever and whatever the obstacle's draws (see the module's text), else ``None``.

    ``corner_cutting``: the robot's move rule on the static map. Costs a search over the free
    cells times the obstacle's positions, only for an obstacle whose reach cuts start from goal.
    """
    grid = schedule.grid
    moves = move_masks(grid.free, bool(corner_cutting))
    start = schedule.start[1] * grid.width + schedule.start[0]
    goal = schedule.goal[1] * grid.width + schedule.goal[0]
    for i, o in enumerate(schedule.obstacles):
        if o.kind == "blink":
            continue
        positions, links, box = _reach(o, schedule)
        if len(positions) == 0:
            continue
        covers = _covers(o, positions, box)
        # An obstacle whose every reachable cell the robot can go round never blocks it.
        union = covers.any(axis=0)[None]
        if _reaches(moves, union, box, np.full((1, 1), -1, dtype=np.int32), 0, start, goal):
            continue
        first = positions.index(o.cell)
        if not _reaches(moves, covers, box, links, first, start, goal):
            return i
    return None


def _reach(o: Obstacle, schedule: ObstacleSchedule) -> tuple[list[tuple[int, int]], np.ndarray, np.ndarray]:
    """The top-left cells the obstacle's block may ever take, the moves between them
    (``int32 (P, 4)``, -1: none) and the bounding box ``(x0, y0, w, h)`` of the cells they cover."""
    grid = schedule.grid
    w, h = o.size
    if o.kind == "walk":
        steps = _WALK_STEPS
        ox, oy = o.cell
        inside = lambda x, y: max(abs(x - ox), abs(y - oy)) <= o.span  # noqa: E731
    else:  # patrol: along its axis, up to span cells either side of where it started
        ax, ay = o.axis
        steps = ((ax, ay), (-ax, -ay))
        inside = lambda x, y: abs((x - o.cell[0]) * ax + (y - o.cell[1]) * ay) <= o.span  # noqa: E731
    ends = (schedule.start, schedule.goal)

    def fits(x: int, y: int) -> bool:
        if x < 0 or y < 0 or x + w > grid.width or y + h > grid.height:
            return False
        if not grid.free[y : y + h, x : x + w].all():
            return False
        return not any(x <= cx < x + w and y <= cy < y + h for cx, cy in ends)

    index = {o.cell: 0}
    positions = [o.cell]
    edges: list[list[int]] = [[]]
    for p in positions:  # breadth first over the positions joined by the obstacle's moves
        for dx, dy in steps:
            q = (p[0] + dx, p[1] + dy)
            if not inside(*q) or not fits(*q):
                continue
            if q not in index:
                index[q] = len(positions)
                positions.append(q)
                edges.append([])
            edges[index[p]].append(index[q])
    links = np.full((len(positions), 4), -1, dtype=np.int32)
    for k, e in enumerate(edges):
        links[k, : len(e)] = e
    xs = [p[0] for p in positions]
    ys = [p[1] for p in positions]
    box = np.array([min(xs), min(ys), max(xs) - min(xs) + w, max(ys) - min(ys) + h], dtype=np.int64)
    return positions, links, box


def _covers(o: Obstacle, positions: list[tuple[int, int]], box: np.ndarray) -> np.ndarray:
    """``bool (P, box h, box w)``: the cells each position's block covers, in the box."""
    out = np.zeros((len(positions), int(box[3]), int(box[2])), dtype=np.bool_)
    w, h = o.size
    for k, (x, y) in enumerate(positions):
        out[k, y - box[1] : y - box[1] + h, x - box[0] : x - box[0] + w] = True
    return out


@numba.njit(cache=True, nogil=True)
def _covered(covers: np.ndarray, box: np.ndarray, p: int, x: int, y: int) -> bool:
    bx, by = x - box[0], y - box[1]
    return 0 <= bx < box[2] and 0 <= by < box[3] and covers[p, by, bx]


@numba.njit(cache=True, nogil=True)
def _reaches(
    moves: np.ndarray,
    covers: np.ndarray,
    box: np.ndarray,
    links: np.ndarray,
    first: int,
    start: int,
    goal: int,
) -> bool:
    """True if the joint search of the module's text, from the robot on flat cell ``start`` and
    the obstacle on position ``first``, puts the robot on ``goal``. ``moves``: the static map's
    :func:`~qnav.robot.motion.move_masks`; ``covers``/``box``: :func:`_covers`; ``links``: the
    obstacle's moves between positions (rows of -1: it stays put)."""
    height, width = moves.shape
    cells = height * width
    seen = np.zeros(covers.shape[0] * cells, dtype=np.bool_)
    queue = np.empty(covers.shape[0] * cells, dtype=np.int64)
    seen[first * cells + start] = True
    queue[0] = first * cells + start
    head, tail = 0, 1
    while head < tail:
        state = queue[head]
        head += 1
        p, c = state // cells, state % cells
        x, y = c % width, c // width
        for k in range(N_HEADINGS + 1):
            if k < N_HEADINGS:
                if not (moves[y, x] >> k) & 1:
                    continue
                nx, ny = x + HEADING_DX[k], y + HEADING_DY[k]
            else:
                nx, ny = x, y
            if _covered(covers, box, p, nx, ny):
                continue
            nc = ny * width + nx
            if nc == goal:
                return True
            for j in range(links.shape[1] + 1):
                q = p if j == links.shape[1] else links[p, j]
                if q < 0 or _covered(covers, box, q, nx, ny):
                    continue
                s = q * cells + nc
                if not seen[s]:
                    seen[s] = True
                    queue[tail] = s
                    tail += 1
    return False
