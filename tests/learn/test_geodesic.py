"""Path distances for the trainer (qnav.learn.geodesic) and the two training options that read
them: the goal radius of random episodes and the path-distance potential."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from qnav.errors import ArgumentError
from qnav.learn.geodesic import new_field, settle
from qnav.learn.qlearning import QLearningConfig, TrainConfig, train
from qnav.learn.reward import RewardConfig
from qnav.planners.dijkstra import Dijkstra
from qnav.robot.map_arrays import MapSet
from qnav.world.builtin import load_builtin
from qnav.world.generators.random_field import random_field


@pytest.mark.slow
@settings(max_examples=15, deadline=None)
@given(
    st.integers(4, 14),
    st.integers(4, 14),
    st.sampled_from([0.0, 0.2, 0.35]),
    st.integers(0, 2**31),
    st.data(),
)
def test_settle_gives_dijkstra_distances(w, h, density, seed, data) -> None:
    # random_field keeps one region; the cells it blocked around it are unreached
    grid = random_field(w, h, density, seed=seed, single_component=True)
    cells = grid.free_cells()
    goal = tuple(int(v) for v in cells[data.draw(st.integers(0, len(cells) - 1))])
    view = MapSet.build([grid], False).view(0)
    field = new_field(grid.width * grid.height)
    settle(view, field, 0, 0, np.inf) if grid.is_free((0, 0)) else None  # a previous search to reset
    n = settle(view, field, goal[0], goal[1], np.inf)
    search = Dijkstra(grid, 8, False)
    reached = 0
    for x, y in grid.free_cells().tolist():
        found = search.plan((x, y), goal)
        d = field.dist[y * grid.width + x]
        if found.success:
            assert abs(d - found.length) < 1e-9
            reached += 1
        else:
            assert d == np.inf
    assert n == reached
    order = field.dist[field.order[:n]]
    assert np.all(np.diff(order) >= 0) and field.order[0] == goal[1] * grid.width + goal[0]


@pytest.mark.slow
def test_settle_stops_at_its_bound() -> None:
    grid = load_builtin("random-64-64-20")
    view = MapSet.build([grid], False).view(0)
    field = new_field(grid.width * grid.height)
    goal = tuple(int(v) for v in grid.free_cells()[500])
    n = settle(view, field, goal[0], goal[1], 7.5)
    finite = np.isfinite(field.dist)
    assert n == finite.sum() > 10
    assert field.dist[finite].max() <= 7.5
    full = new_field(grid.width * grid.height)
    settle(view, full, goal[0], goal[1], np.inf)
    # the bounded search settled exactly the cells within the bound, at their true distances
    np.testing.assert_array_equal(np.flatnonzero(finite), np.flatnonzero(full.dist <= 7.5))
    np.testing.assert_allclose(field.dist[finite], full.dist[finite])


def _config(**learning) -> TrainConfig:
    return TrainConfig(learning=QLearningConfig(episodes=300, start_goal="random", **learning))


@pytest.mark.slow
def test_goal_radius_draws_starts_that_near_the_goal() -> None:
    grid = random_field(40, 40, 0.25, seed=5, single_component=True)
    result = train([grid], _config(goal_radius=6.0), seed=3)
    search = Dijkstra(grid, 8, False)
    lengths = [search.plan((int(x), int(y)), (int(gx), int(gy))).length for x, y, _h, gx, gy in result.starts]
    assert min(lengths) > 0 and max(lengths) <= 6.0 + 1e-9
    anywhere = train([grid], _config(), seed=3)
    far = [search.plan((int(s[0]), int(s[1])), (int(s[3]), int(s[4]))).length for s in anywhere.starts]
    assert np.median(far) > 12  # without the radius the pairs spread over the map


@pytest.mark.slow
def test_options_off_leave_training_unchanged_and_on_change_it() -> None:
    grid = load_builtin("paper-20x20")
    base = train([grid], _config(), seed=1)
    explicit = train([grid], _config(goal_radius=0.0), seed=1)
    np.testing.assert_array_equal(base.table.export()[1], explicit.table.export()[1])
    geo = dataclasses.replace(_config(), reward=RewardConfig(w_geodesic=1.0))
    shaped = train([grid], geo, seed=1)
    np.testing.assert_array_equal(base.starts[0], shaped.starts[0])  # the same first episode ...
    assert not np.array_equal(base.stats["return"], shaped.stats["return"])  # ... scored anew


@pytest.mark.slow
def test_path_potential_scores_a_shortest_step_as_its_turns_only() -> None:
    # With the path distance as the only potential, gamma 1 and no turn cost, a forward step
    # along a shortest path is rewarded exactly -move + (g(s) - g(s')) = 0.
    grid = load_builtin("empty-room")
    reward = RewardConfig(w_distance=0.0, w_bearing=0.0, w_clearance=0.0, w_geodesic=1.0, turn_cost=0.0)
    cfg = dataclasses.replace(_config(), reward=reward)
    result = train([grid], cfg, seed=0, trace_capacity=5000)
    trace = result.trace
    assert len(trace) > 100
    rewards = trace[:, 2]
    # no step can beat a shortest path's, and the best ones reach it (up to the goal bonus)
    finals = trace[:, 4] == 1
    assert np.all(rewards[~finals] <= 1e-9)
    assert np.isclose(rewards[~finals].max(), 0.0, atol=1e-9)


@pytest.mark.slow
def test_a_goal_radius_no_start_can_meet_is_refused() -> None:
    for bad in (0.5, -1.0, float("inf"), float("nan")):
        with pytest.raises(ArgumentError, match="goal_radius"):
            QLearningConfig(goal_radius=bad)
