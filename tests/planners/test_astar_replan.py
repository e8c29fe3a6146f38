"""``astar-replan`` on what it senses: on a still map the freespace-assumption A* robot (the
sensed robot loop of :mod:`qnav.planners.sensed` with routes from A* from scratch), among moving
obstacles the A* robot starting with no map; and the reactive planners' ``seen`` share."""

from __future__ import annotations

import pytest

from qnav.evaluate.compare import random_pairs
from qnav.planners.astar import AStar
from qnav.planners.registry import make_moving_planner, make_planner
from qnav.robot.knowledge import seen_along
from qnav.robot.motion import validate_path
from qnav.world.load import load_map
from qnav.world.obstacle_schedule import Obstacle, ObstacleSchedule


def test_on_a_still_maze_it_reaches_every_goal_judged_by_the_true_optimum() -> None:
    grid = load_map("builtin:maze-32-32-2")
    replan = make_planner("astar-replan", known="sensed")
    dstar = make_planner("dstar-lite", known="sensed")
    longer = 0
    for start, goal, heading in random_pairs(grid, 6, 5):
        result = replan.plan(grid, start, goal, heading)
        assert result.planner == "astar-replan" and result.success and result.collisions == 0
        assert validate_path(grid, result.path) is None
        assert result.astar_length == AStar(grid).plan(start, goal).length
        assert result.length >= result.astar_length - 1e-9 and 0.0 < result.seen < 1.0
        assert result.seen == pytest.approx(seen_along(grid.free, result.path))
        # D* Lite drives the same kind of route (a shortest one on what it knows): both arrive
        assert dstar.plan(grid, start, goal, heading).success
        longer += result.length > result.astar_length + 1e-9
    assert longer > 0  # a maze learned through a 5x5 window costs detours


def test_on_a_known_map_it_drives_the_optimum_without_a_replan() -> None:
    grid = load_map("builtin:room-32-32-4")
    planner = make_planner("astar-replan")
    for start, goal, heading in random_pairs(grid, 4, 1):
        result = planner.plan(grid, start, goal, heading)
        assert result.length == pytest.approx(result.astar_length) and result.replans == 0
        assert result.seen == 1.0


def test_among_moving_obstacles_with_no_map_it_learns_the_wall_and_goes_round() -> None:
    grid = load_map("builtin:u-trap")
    start, goal = grid.start, grid.goal
    assert start is not None and goal is not None
    far = Obstacle("blink", (1, 1), on=1, off=1000)  # out of the way: the trap is the test
    schedule = ObstacleSchedule(grid, start, goal, (far,), period=4)
    full = make_moving_planner("astar-replan").run(schedule, 0)
    sensed = make_moving_planner("astar-replan", known="sensed").run(schedule, 0)
    assert full.success and sensed.success and full.seen is None
    assert full.replans == 0 and sensed.replans > 0
    assert sensed.length > full.length and 0.0 < sensed.seen < 1.0
    assert sensed.to_dict()["seen"] == sensed.seen


def test_the_reactive_planners_report_what_their_window_saw() -> None:
    grid = load_map("builtin:four-rooms")
    plain, sensed = make_planner("rule"), make_planner("rule", known="sensed")
    start, goal = (2, 2), (18, 14)
    a, b = plain.plan(grid, start, goal, 0), sensed.plan(grid, start, goal, 0)
    assert a.path == b.path and a.seen is None  # what it knows changes nothing it does
    assert b.seen == pytest.approx(seen_along(grid.free, b.path)) and 0.0 < b.seen < 1.0
    assert b.astar_length == AStar(grid, corner_cutting=False).plan(start, goal).length
