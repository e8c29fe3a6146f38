"""Training where the map is sensed (``QLearningConfig.known = "sensed"``): the path-distance
potential over the walls the robot's window has shown it, every other cell free."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from qnav.errors import ArgumentError
from qnav.learn.geodesic import believed_distance, new_field, new_walls, sense_walls, settle
from qnav.learn.qlearning import QLearningConfig, TrainConfig, train
from qnav.learn.reward import RewardConfig
from qnav.planners.dijkstra import Dijkstra
from qnav.robot.map_arrays import MapSet
from qnav.world.builtin import load_builtin
from qnav.world.generators.random_field import random_field
from qnav.world.grid import Grid


def _believed(grid: Grid, seen: list[tuple[int, int]]) -> Grid:
    """``grid`` as a robot that stood on the cells ``seen`` believes it: the blocked cells of their
    5x5 windows blocked, every other cell free (written here from the rule, not from the code)."""
    believed = np.ones_like(grid.free)
    for x, y in seen:
        for yy in range(max(y - 2, 0), min(y + 3, grid.height)):
            for xx in range(max(x - 2, 0), min(x + 3, grid.width)):
                believed[yy, xx] = grid.free[yy, xx]
    return Grid(believed, name="believed")


@pytest.mark.slow
@settings(max_examples=20, deadline=None)
@given(
    st.integers(5, 16),
    st.integers(5, 16),
    st.sampled_from([0.15, 0.3]),
    st.booleans(),
    st.integers(0, 2**31),
    st.data(),
)
def test_believed_distances_are_dijkstras_on_the_map_of_the_seen_walls(
    w, h, density, corner_cutting, seed, data
) -> None:
    grid = random_field(w, h, density, seed=seed, single_component=True)
    cells = [tuple(int(v) for v in c) for c in grid.free_cells()]
    pick = st.integers(0, len(cells) - 1)
    goal = cells[data.draw(pick)]
    stood = [cells[data.draw(pick)] for _ in range(data.draw(st.integers(1, 4)))]
    view = MapSet.build([grid], corner_cutting).view(0)
    field, walls = new_field(w * h), new_walls(w * h)
    walls.epoch[0] = 7  # walls of an earlier episode (stamp 6) are forgotten
    walls.stamp[:] = 6
    for x, y in stood:
        sense_walls(view, walls, field.dist, np.inf, x, y)
    believed = _believed(grid, stood)
    np.testing.assert_array_equal((walls.stamp == 7).reshape(h, w), ~believed.free)
    settle(view, field, goal[0], goal[1], np.inf, walls, corner_cutting)
    want = Dijkstra(believed, 8, corner_cutting).distances(goal).ravel()
    np.testing.assert_allclose(field.dist, want)


@pytest.mark.slow
@settings(max_examples=20, deadline=None)
@given(
    st.integers(6, 16),
    st.integers(6, 16),
    st.sampled_from([0.15, 0.3]),
    st.booleans(),
    st.sampled_from([6.0, np.inf]),
    st.integers(0, 2**31),
    st.data(),
)
def test_the_distance_on_a_walk_is_always_that_of_the_map_believed_then(
    w, h, density, corner_cutting, bound, seed, data
) -> None:
    # The field is settled again only when a new wall can change the robot's own distance; at
    # every step of a random walk that distance is Dijkstra's on the map of the walls seen so far.
    grid = random_field(w, h, density, seed=seed, single_component=True)
    cells = [tuple(int(v) for v in c) for c in grid.free_cells()]
    goal = cells[data.draw(st.integers(0, len(cells) - 1))]
    x, y = cells[data.draw(st.integers(0, len(cells) - 1))]
    view = MapSet.build([grid], corner_cutting).view(0)
    field, walls = new_field(w * h), new_walls(w * h)
    walls.epoch[0] = 1
    sense_walls(view, walls, field.dist, bound, x, y)
    settle(view, field, goal[0], goal[1], bound, walls, corner_cutting)
    stale, stood = np.inf, [(x, y)]
    rng = np.random.default_rng(seed)
    for _ in range(40):
        steps = [(x + dx, y + dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1) if (dx, dy) != (0, 0)]
        steps = [c for c in steps if grid.is_free(c)]
        x, y = steps[rng.integers(len(steps))]
        stood.append((x, y))
        g, stale = believed_distance(view, field, walls, goal[0], goal[1], bound, corner_cutting, x, y, stale)
        want = Dijkstra(_believed(grid, stood), 8, corner_cutting).distances(goal)[y, x]
        assert g == pytest.approx(min(want, bound), abs=1e-9)


@pytest.mark.slow
def test_a_wall_seen_marks_the_distances_it_can_change() -> None:
    grid = load_builtin("u-trap")
    view = MapSet.build([grid], False).view(0)
    field, walls = new_field(grid.width * grid.height), new_walls(grid.width * grid.height)
    walls.epoch[0] = 1
    goal = tuple(int(v) for v in grid.free_cells()[0])
    settle(view, field, goal[0], goal[1], 3.0, walls, False)  # distances near the goal only
    # cells whose window shows a wall of the map
    blocked = [
        (x, y)
        for x, y in grid.free_cells().tolist()
        if not grid.free[max(y - 2, 0) : y + 3, max(x - 2, 0) : x + 3].all()
    ]
    far = [c for c in blocked if abs(c[0] - goal[0]) + abs(c[1] - goal[1]) > 12]
    near = [c for c in blocked if max(abs(c[0] - goal[0]), abs(c[1] - goal[1])) <= 2]
    assert far and near
    assert sense_walls(view, walls, field.dist, 3.0, *far[0]) == np.inf  # walls far past the bound
    assert sense_walls(view, walls, field.dist, 3.0, *near[0]) < 3.0
    assert sense_walls(view, walls, field.dist, 3.0, *near[0]) == np.inf  # the same walls: nothing new


def _shaping_only(known: str) -> TrainConfig:
    # The path distance the only reward: an episode that reaches the goal earns exactly the
    # potential it started from (the terms telescope to w * g(start), the goal's potential 0).
    reward = RewardConfig(
        w_distance=0.0,
        w_bearing=0.0,
        w_clearance=0.0,
        w_geodesic=1.0,
        move_cost=0.0,
        turn_cost=0.0,
        goal_bonus=0.0,
    )
    learning = QLearningConfig(episodes=400, start_goal="random", goal_radius=10.0, known=known)
    return TrainConfig(reward=reward, learning=learning)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["u-trap", "small-maze"])
def test_an_episode_earns_the_path_distance_it_believed_at_its_start(name) -> None:
    grid = load_builtin(name)
    sensed = train([grid], _shaping_only("sensed"), seed=4, trace_capacity=20_000)
    full = train([grid], _shaping_only("full"), seed=4, trace_capacity=20_000)
    # On a map that stays put a step changes the distance by at most its length (sqrt 2); a wall
    # the window shows can raise it by more, at once: the field is settled again mid-episode.
    assert full.trace[:, 2].min() >= -np.sqrt(2) - 1e-9
    assert sensed.trace[:, 2].min() < -2.0
    np.testing.assert_array_equal(sensed.starts[0], full.starts[0])  # pairs drawn on the map alike
    ok = sensed.stats["success"] == 1
    assert ok.sum() > 300
    believed, true = [], []
    for (x, y, _h, gx, gy), ret in zip(sensed.starts[ok], sensed.stats["return"][ok], strict=True):
        b = Dijkstra(_believed(grid, [(int(x), int(y))]), 8, False).distances((int(gx), int(gy)))[y, x]
        assert ret == pytest.approx(b, abs=1e-9)
        believed.append(b)
        true.append(Dijkstra(grid, 8, False).distances((int(gx), int(gy)))[y, x])
    ok_full = full.stats["success"] == 1
    for (x, y, _h, gx, gy), ret in zip(full.starts[ok_full], full.stats["return"][ok_full], strict=True):
        assert ret == pytest.approx(Dijkstra(grid, 8, False).distances((int(gx), int(gy)))[y, x], abs=1e-9)
    # hidden walls make the belief shorter on some pairs, never longer
    assert np.all(np.array(believed) <= np.array(true) + 1e-9)
    assert np.sum(np.array(believed) < np.array(true) - 1e-9) > 10


@pytest.mark.slow
def test_sensed_training_is_reproducible_and_learns_another_table() -> None:
    grid = random_field(32, 32, 0.3, seed=2, single_component=True)
    cfg = dataclasses.replace(_shaping_only("sensed"), reward=RewardConfig(w_geodesic=1.0))
    a, b = train([grid], cfg, seed=9), train([grid], cfg, seed=9)
    for x, y in zip(a.table.export(), b.table.export(), strict=True):
        np.testing.assert_array_equal(x, y)
    on_the_map = dataclasses.replace(cfg, learning=dataclasses.replace(cfg.learning, known="full"))
    full = train([grid], on_the_map, seed=9)
    assert not np.array_equal(a.stats["return"], full.stats["return"])


def test_sensed_needs_the_path_potential_and_a_known_mode() -> None:
    with pytest.raises(ArgumentError, match="known must be one of full, sensed"):
        QLearningConfig(known="partly")
    cfg = TrainConfig(learning=QLearningConfig(episodes=5, start_goal="random", known="sensed"))
    with pytest.raises(ArgumentError, match="w_geodesic"):
        train([load_builtin("corridor")], cfg)
