"""Value iteration over the SCP-restricted pose graph against Dijkstra, label optimality of
tables built from optimal and from corrupted actions, and the map size limit."""

from __future__ import annotations

import heapq
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from qnav.errors import ArgumentError
from qnav.learn.optimal import (
    MAX_SIDE,
    N_MOVES,
    key_optimality,
    label_optimality,
    optimal_actions,
    pose_graph,
    reachable,
)
from qnav.learn.qlearning import QLearningConfig, TrainConfig
from qnav.learn.reward import RewardConfig
from qnav.learn.scp import allowed_mask
from qnav.learn.state import StateConfig, encode
from qnav.learn.table import QTable
from qnav.robot.headings import Heading
from qnav.robot.motion import Pose, step_raw
from qnav.robot.sensing import window_masks
from qnav.world.grid import Grid
from qnav.world.load import load_map

from ..strategies import grids_with_pair


def dijkstra(grid: Grid, goal, reward: RewardConfig, scp: bool, cc: bool) -> np.ndarray:
    """Cost-to-go of every pose by Dijkstra on the reversed pose graph, built from the robot's
    own step rule and the SCP's mask (not from qnav.learn.optimal)."""
    h_, w_ = grid.shape
    edges: dict[tuple[int, int, int], list[tuple[tuple[int, int, int], float]]] = {}
    for y in range(h_):
        for x in range(w_):
            if not grid.free[y, x] or (x, y) == tuple(goal):
                continue
            for h in range(8):
                mask = allowed_mask(grid, Pose(x, y, Heading(h)), goal, cc) if scp else np.ones(7)
                for a in range(N_MOVES):
                    if not mask[a]:
                        continue
                    nx, ny, nh, dist, hit = step_raw(grid.free, x, y, h, a, cc)
                    if hit:
                        continue
                    cost = reward.move_cost * dist + reward.step_cost + (reward.turn_cost if a else 0.0)
                    edges.setdefault((nx, ny, nh), []).append(((x, y, h), cost))
    v = np.full((h_, w_, 8), np.inf)
    heap = [(0.0, (goal[0], goal[1], h)) for h in range(8)]
    while heap:
        d, (x, y, h) = heapq.heappop(heap)
        if d >= v[y, x, h]:
            continue
        v[y, x, h] = d
        for prev, c in edges.get((x, y, h), []):
            if d + c < v[prev[1], prev[0], prev[2]]:
                heapq.heappush(heap, (d + c, prev))
    return v


@given(
    grids_with_pair(max_side=7),
    st.booleans(),
    st.booleans(),
    st.sampled_from(
        [RewardConfig(), RewardConfig(turn_cost=0.0), RewardConfig(move_cost=2.0, step_cost=0.5)]
    ),
)
def test_value_iteration_equals_dijkstra_on_small_maps(case, scp, cc, reward):
    grid, _, goal = case
    v, best = optimal_actions(grid, goal, reward, scp, cc)
    expected = dijkstra(grid, goal, reward, scp, cc)
    assert np.array_equal(np.isinf(v), np.isinf(expected))
    assert np.allclose(v[np.isfinite(v)], expected[np.isfinite(expected)], atol=1e-9)
    # Every finite pose off the goal has an optimal action; none is optimal elsewhere.
    off_goal = np.ones(grid.shape, dtype=bool)
    off_goal[goal[1], goal[0]] = False
    finite = np.isfinite(v) & off_goal[:, :, None]
    assert np.all(best.any(axis=3) == finite)


def _start_poses(grid: Grid, start) -> np.ndarray:
    base = (start[1] * grid.width + start[0]) * 8
    return np.arange(base, base + 8)


def _optimal_table(
    grid: Grid, config: TrainConfig, wrong: float = 0.0, seed: int = 0
) -> tuple[QTable, float]:
    """A table whose greedy action at each key is the action optimal at the most of the key's
    reached poses (exactly optimal when keys are poses); a ``wrong`` share of keys gets a
    non-optimal one. Also the share of keys where that action is optimal at more than half of
    their poses (1 when keys are poses; below under the paper's aliasing)."""
    v, best = optimal_actions(grid, grid.goal, config.reward, config.learning.scp)
    nxt, _, ok = pose_graph(grid, grid.goal, config.reward, config.learning.scp)
    seen = reachable(nxt, ok, _start_poses(grid, grid.start)) & np.isfinite(v).ravel()
    kind, de, ae = config.state.arrays()
    windows = window_masks(grid.free)
    votes: dict[int, np.ndarray] = {}
    poses: dict[int, int] = {}
    for p in np.flatnonzero(seen):
        cell, h = divmod(int(p), 8)
        y, x = divmod(cell, grid.width)
        if (x, y) == grid.goal:
            continue
        key = int(encode(kind, int(windows[y, x]), x, y, h, *grid.goal, grid.width, grid.height, de, ae))
        votes.setdefault(key, np.zeros(N_MOVES, dtype=np.int64))
        votes[key] += best[y, x, h]
        poses[key] = poses.get(key, 0) + 1
    keys = np.array(sorted(votes), dtype=np.int64)
    q = np.zeros((len(keys), 7))
    rng = np.random.default_rng(seed)
    for i, k in enumerate(keys):
        a = int(np.argmax(votes[int(k)]))
        if rng.random() < wrong:
            never = np.flatnonzero(votes[int(k)] == 0)
            a = int(never[0]) if len(never) else a
        q[i, a] = 1.0
    ceiling = float(np.mean([2 * votes[int(k)].max() > poses[int(k)] for k in keys]))
    return QTable.from_arrays(keys, q, np.ones((len(keys), 7), dtype=np.int64)), ceiling


@pytest.mark.parametrize("encoder", ["full", "paper"])
def test_label_optimality_is_one_for_optimal_labels_and_lower_for_corrupted(encoder):
    grid = load_map("builtin:paper-20x20")
    config = TrainConfig(state=StateConfig(encoder=encoder))
    pairs = [(grid.start, grid.goal)]
    exact, ceiling = _optimal_table(grid, config)
    assert label_optimality(exact, grid, pairs, config) == pytest.approx(ceiling)
    if encoder == "full":  # keys are poses: optimal at every pose
        assert ceiling == 1.0 and label_optimality(exact, grid, pairs, config, rule="all") == 1.0
    else:  # aliased keys: the best single action is not always optimal at most of its poses
        assert 0.8 < ceiling < 1.0
        assert label_optimality(exact, grid, pairs, config, rule="all") < ceiling
    corrupted, _ = _optimal_table(grid, config, wrong=0.3, seed=1)
    share = label_optimality(corrupted, grid, pairs, config)
    assert 0.5 < share < ceiling - 0.15
    keys, counted, optimal = key_optimality(corrupted, grid, pairs, config)
    assert counted.all() and len(keys) == len(corrupted)
    assert share == pytest.approx(optimal.mean())


def test_keys_of_other_maps_are_left_out_and_bad_arguments_refused():
    grid = load_map("builtin:paper-20x20")
    config = TrainConfig(state=StateConfig(encoder="full"))
    table, _ = _optimal_table(grid, config)
    keys, q, visits = table.export()
    stranger = QTable.from_arrays(
        np.r_[keys, keys.max() + 8 * 400 * 400], np.r_[q, q[:1]], np.r_[visits, visits[:1]]
    )
    _, counted, _ = key_optimality(stranger, grid, [(grid.start, grid.goal)], config)
    assert counted.sum() == len(keys) and not counted[-1]
    with pytest.raises(ArgumentError, match="rule"):
        label_optimality(table, grid, [(grid.start, grid.goal)], config, rule="most")
    with pytest.raises(ArgumentError, match="pair"):
        label_optimality(table, grid, [], config)


def test_maps_larger_than_64_a_side_are_refused():
    big = Grid(np.ones((10, MAX_SIDE + 1), dtype=bool), name="wide")
    with pytest.raises(ArgumentError, match="64x64"):
        optimal_actions(big, (0, 0))
    with pytest.raises(ArgumentError, match="64x64"):
        label_optimality(QTable(), big, [((1, 1), (0, 0))])
    ok = Grid(np.ones((MAX_SIDE, MAX_SIDE), dtype=bool), name="max")
    v, _ = optimal_actions(ok, (0, 0))
    assert v[0, 0].max() == 0 and math.isfinite(v[MAX_SIDE - 1, MAX_SIDE - 1, 0])


def test_without_the_scp_every_turn_is_allowed_and_paths_are_no_longer():
    grid = load_map("builtin:paper-20x20")
    with_scp, _ = optimal_actions(grid, grid.goal, scp=True)
    free_run, _ = optimal_actions(grid, grid.goal, scp=False)
    finite = np.isfinite(with_scp)
    assert np.all(free_run[finite] <= with_scp[finite] + 1e-9)
    assert np.isfinite(free_run).sum() >= finite.sum()
    _ = QLearningConfig  # the SCP switch the learner uses is QLearningConfig.scp


def test_pairs_of_one_goal_pool_their_poses():
    grid = load_map("builtin:paper-20x20")
    config = TrainConfig(state=StateConfig(encoder="full"))
    table, _ = _optimal_table(grid, config)
    one = key_optimality(table, grid, [(grid.start, grid.goal)], config)
    twice = key_optimality(table, grid, [(grid.start, grid.goal)] * 2, config)
    assert all(np.array_equal(a, b) for a, b in zip(one, twice, strict=True))
    # Every free cell as a start reaches every pose the fixed start reaches, and the table's
    # keys (built from the fixed start) are all counted.
    _, counted, _ = key_optimality(table, grid, [(None, grid.goal)], config)
    assert counted.all()
    # One start heading reaches no more poses than all eight.
    _, east, _ = key_optimality(table, grid, [(grid.start, grid.goal)], config, heading=0)
    assert east.sum() <= one[1].sum()
