"""Exactly optimal actions by value iteration over the SCP-restricted pose graph, and how many
of a Q-table's greedy actions are among them (its label optimality).

The graph: a pose is a free cell and one of the 8 headings; its edges are the six moving
actions the robot may take there (forward and the five turns), restricted by the SCP's mask
when the learner uses the SCP (forward only when the cell ahead can be entered; only forward
when the goal lies within 45 degrees). Without the SCP every turn is allowed and forward is
allowed where the cell ahead can be entered (a collision ends the episode with a penalty larger
than any path, so it is never optimal). An edge costs what the reward charges for it besides
the potential: ``move_cost`` times the distance moved (1 or sqrt 2) for forward,
``turn_cost`` for a turn, ``step_cost`` for either. The potential-based shaping of the reward
leaves the optimal policy unchanged, so it has no part here. Episodes end at the goal cell, in
any heading: its poses cost 0.

Value iteration (Bellman-Ford sweeps, every pose at once in numpy) gives the cost-to-go V of
every pose; an action is optimal at a pose when its cost plus V of the pose it leads to equals
V (to 1e-9). Maps are limited to :data:`MAX_SIDE` cells a side.

A table state (a key) is shared by many poses. The poses that count are those reached from the
training start(s) by actions the SCP allows, before the goal, from which the goal can be
reached. A key's greedy action counts as optimal under ``rule="majority"`` (the default) when
it is optimal at more than half of the key's poses: a key is one decision for all its poses,
so under aliasing no label can be optimal at all of them, and the majority asks whether the
label is right where the key is most often met. ``rule="all"`` asks it at every pose (the
stricter figure, which counts aliasing as well as noise). Keys with no such pose (states of
other maps or goals) are left out.
"""

from __future__ import annotations

from collections.abc import Sequence

import numba
import numpy as np

from qnav.errors import ArgumentError
from qnav.learn.qlearning import TrainConfig
from qnav.learn.reward import RewardConfig
from qnav.learn.scp import MOVING, scp_mask
from qnav.learn.state import encode
from qnav.learn.table import QTable
from qnav.robot.actions import ACTION_ROTATION, N_ACTIONS
from qnav.robot.headings import DIAGONAL_COST, HEADING_DX, HEADING_DY, N_HEADINGS
from qnav.robot.motion import move_masks
from qnav.robot.sensing import bearing, window_masks
from qnav.world.grid import Cell, Grid

MAX_SIDE = 64
#: The moving actions, the edges of the pose graph (stop is the goal rule, not an edge).
N_MOVES = N_ACTIONS - 1
RULES = ("majority", "all")
_TOL = 1e-9


@numba.njit(cache=True, nogil=True)
def _edges(
    free: np.ndarray, moves: np.ndarray, gx: int, gy: int, scp: bool, costs: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per pose ``p = (y * W + x) * 8 + h`` and move ``a``: the next pose, the edge cost and
    whether the edge exists, each ``(H * W * 8, 6)``. ``costs`` is (orthogonal step, diagonal
    step, turn)."""
    h_, w_ = free.shape
    n = h_ * w_ * N_HEADINGS
    nxt = np.zeros((n, N_MOVES), dtype=np.int64)
    cost = np.zeros((n, N_MOVES), dtype=np.float64)
    ok = np.zeros((n, N_MOVES), dtype=np.bool_)
    for y in range(h_):
        for x in range(w_):
            if not free[y, x]:
                continue
            for h in range(N_HEADINGS):
                p = (y * w_ + x) * N_HEADINGS + h
                ahead = ((moves[y, x] >> h) & 1) == 1
                if scp:
                    mask = int(scp_mask(ahead, bearing(x, y, h, gx, gy)))
                else:
                    mask = int(MOVING) if ahead else int(MOVING) & ~1
                for a in range(N_MOVES):
                    if a == 0:
                        dx, dy = HEADING_DX[h], HEADING_DY[h]
                        nxt[p, a] = ((y + dy) * w_ + x + dx) * N_HEADINGS + h if ahead else p
                        cost[p, a] = costs[0] if dx == 0 or dy == 0 else costs[1]
                    else:
                        nxt[p, a] = (y * w_ + x) * N_HEADINGS + (h + ACTION_ROTATION[a]) % N_HEADINGS
                        cost[p, a] = costs[2]
                    ok[p, a] = (mask >> a) & 1 == 1
    return nxt, cost, ok


def _check(grid: Grid, goal: Cell) -> None:
    if grid.width > MAX_SIDE or grid.height > MAX_SIDE:
        raise ArgumentError(
            f"value iteration is limited to maps of {MAX_SIDE}x{MAX_SIDE} cells; {grid.name} is "
            f"{grid.width}x{grid.height}"
        )
    grid.require_free(goal, "goal")


def pose_graph(
    grid: Grid, goal: Cell, reward: RewardConfig | None = None, scp: bool = True, corner_cutting: bool = False
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The edges of the pose graph toward ``goal``: ``(next, cost, allowed)``, each
    ``(H * W * 8, 6)``, pose index ``(y * W + x) * 8 + heading``. Edges out of the goal cell and
    out of blocked cells are removed."""
    _check(grid, goal)
    reward = reward or RewardConfig()
    costs = np.array(
        [
            reward.move_cost + reward.step_cost,
            reward.move_cost * DIAGONAL_COST + reward.step_cost,
            reward.turn_cost + reward.step_cost,
        ]
    )
    free = np.ascontiguousarray(grid.free, dtype=np.bool_)
    nxt, cost, ok = _edges(free, move_masks(free, corner_cutting), int(goal[0]), int(goal[1]), scp, costs)
    gx, gy = goal
    ok[(gy * grid.width + gx) * N_HEADINGS : (gy * grid.width + gx + 1) * N_HEADINGS] = False
    return nxt, cost, ok


def cost_to_go(nxt: np.ndarray, cost: np.ndarray, ok: np.ndarray, goal_poses: np.ndarray) -> np.ndarray:
    """V of every pose, ``(n,)``: the least total cost to a goal pose (``inf`` if none can be
    reached), by value iteration until no value changes."""
    v = np.full(len(nxt), np.inf)
    v[goal_poses] = 0.0
    edge = np.where(ok, cost, np.inf)
    for _ in range(len(nxt) + 1):
        new = np.minimum(v, (edge + v[nxt]).min(axis=1))
        if np.array_equal(new, v):
            return v
        v = new
    raise AssertionError("value iteration did not settle; an edge cost is negative")  # pragma: no cover


def _goal_poses(grid: Grid, goal: Cell) -> np.ndarray:
    base = (goal[1] * grid.width + goal[0]) * N_HEADINGS
    return np.arange(base, base + N_HEADINGS)


def _start_poses(grid: Grid, start: Cell | None, heading: int | None) -> np.ndarray:
    """Pose indices of a start cell (every free cell if ``None``), one heading or all 8."""
    if start is None:
        return np.flatnonzero(np.repeat(grid.free.ravel(), N_HEADINGS))
    base = (start[1] * grid.width + start[0]) * N_HEADINGS
    return np.arange(base, base + N_HEADINGS) if heading is None else np.array([base + heading % 8])


def optimal_actions(
    grid: Grid, goal: Cell, reward: RewardConfig | None = None, scp: bool = True, corner_cutting: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """``(V, optimal)``: V ``(H, W, 8)`` and ``optimal`` ``(H, W, 8, 6)``, True for each moving
    action that is optimal at the pose (none at the goal or where the goal cannot be reached)."""
    nxt, cost, ok = pose_graph(grid, goal, reward, scp, corner_cutting)
    v = cost_to_go(nxt, cost, ok, _goal_poses(grid, goal))
    best = ok & np.isfinite(v)[:, None] & (cost + v[nxt] <= v[:, None] + _TOL)
    shape = (grid.height, grid.width, N_HEADINGS)
    return v.reshape(shape), best.reshape((*shape, N_MOVES))


def reachable(nxt: np.ndarray, ok: np.ndarray, starts: np.ndarray) -> np.ndarray:
    """Poses reached from the pose indices ``starts`` by allowed edges, ``bool (n,)``."""
    seen = np.zeros(len(nxt), dtype=bool)
    seen[starts] = True
    frontier = seen.copy()
    while frontier.any():
        new = np.zeros_like(seen)
        new[nxt[frontier][ok[frontier]]] = True
        frontier = new & ~seen
        seen |= new
    return seen


def key_optimality(
    table: QTable,
    grid: Grid,
    pairs: Sequence[tuple[Cell | None, Cell]],
    config: TrainConfig | None = None,
    heading: int | None = None,
    rule: str = "majority",
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per table state with a learned action: ``(keys, counted, optimal)``, the keys of
    :meth:`QTable.greedy` with a learned action, whether each has a pose that counts (see the
    module docstring), and whether its greedy action is optimal by ``rule``.

    ``pairs`` are the training (start, goal) pairs; a start ``None`` means every free cell.
    Pairs of one goal share one value iteration (under random starts and goals, pass the
    distinct pairs of the training run's ``starts``).
    ``heading`` is the start heading (``None``: any, as training draws it at random).
    """
    if rule not in RULES:
        raise ArgumentError(f"label optimality rule {rule!r} is not one of {', '.join(RULES)}")
    if not pairs:
        raise ArgumentError("label optimality needs at least one (start, goal) pair")
    config = config or TrainConfig()
    kind, de, ae = config.state.arrays()
    keys, best = table.greedy()
    learned = best >= 0
    keys, best = keys[learned], best[learned]
    hits = np.zeros(len(keys), dtype=np.int64)
    poses = np.zeros(len(keys), dtype=np.int64)
    windows = window_masks(np.ascontiguousarray(grid.free, dtype=np.bool_))
    cc = config.learning.corner_cutting
    by_goal: dict[tuple[int, int], list[Cell | None]] = {}
    for start, goal in pairs:
        by_goal.setdefault((int(goal[0]), int(goal[1])), []).append(start)
    for goal, starts in by_goal.items():  # one value iteration per goal
        nxt, cost, ok = pose_graph(grid, goal, config.reward, config.learning.scp, cc)
        v = cost_to_go(nxt, cost, ok, _goal_poses(grid, goal))
        opt = ok & np.isfinite(v)[:, None] & (cost + v[nxt] <= v[:, None] + _TOL)
        first = np.concatenate([_start_poses(grid, start, heading) for start in starts])
        counted = reachable(nxt, ok, first) & np.isfinite(v)
        counted[_goal_poses(grid, goal)] = False
        idx = np.flatnonzero(counted)
        cell, h = np.divmod(idx, N_HEADINGS)
        y, x = np.divmod(cell, grid.width)
        pose_keys = np.array(
            [
                encode(
                    kind,
                    int(windows[yy, xx]),
                    int(xx),
                    int(yy),
                    int(hh),
                    goal[0],
                    goal[1],
                    grid.width,
                    grid.height,
                    de,
                    ae,
                )
                for xx, yy, hh in zip(x, y, h, strict=True)
            ],
            dtype=np.int64,
        )
        row = np.searchsorted(keys, pose_keys)
        found = (row < len(keys)) & (keys[np.minimum(row, len(keys) - 1)] == pose_keys)
        row, idx = row[found], idx[found]
        np.add.at(poses, row, 1)
        np.add.at(hits, row, opt[idx, best[row]])
    counted_keys = poses > 0
    optimal = hits == poses if rule == "all" else 2 * hits > poses
    return keys, counted_keys, counted_keys & optimal


def label_optimality(
    table: QTable,
    grid: Grid,
    pairs: Sequence[tuple[Cell | None, Cell]],
    config: TrainConfig | None = None,
    heading: int | None = None,
    rule: str = "majority",
) -> float:
    """The share of the table's states (those :func:`key_optimality` counts) whose greedy action
    is exactly optimal; ``nan`` if no state counts."""
    _, counted, optimal = key_optimality(table, grid, pairs, config, heading, rule)
    return float(optimal.sum() / counted.sum()) if counted.any() else float("nan")
