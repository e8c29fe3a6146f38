"""The planner registry: every planner once, with what it needs and where it runs; the A* robots
among moving obstacles are planners beside the others."""

from __future__ import annotations

import pytest

from qnav.errors import ArgumentError
from qnav.planners.registry import (
    ALL_DYNAMIC,
    PLANNERS,
    SEARCH_PLANNERS,
    SEARCH_ROBOTS,
    make_moving_planner,
    make_planner,
    planner_names,
    planner_spec,
    unsupported,
)
from qnav.planners.replanning import AStarRobot
from qnav.planners.sensed import AStarReplanPlanner, DStarLitePlanner, WindowSensing
from qnav.world.load import load_map
from qnav.world.obstacle_schedule import Obstacle, ObstacleSchedule


def test_the_astar_robots_are_dynamic_planners_without_a_model():
    assert planner_names(dynamic=True) == (
        "hybrid", "qlearning", "ann", "global-local", "global-rule", "rule", "astar-replan", "astar-once"
    )  # fmt: skip
    assert planner_names(dynamic=True) == ALL_DYNAMIC
    assert SEARCH_ROBOTS == ("astar-replan", "astar-once")
    for name in SEARCH_ROBOTS:
        spec = planner_spec(name)
        assert spec.dynamic and not spec.needs_model
        robot = make_moving_planner(name, corner_cutting=True, steps_per_side=2)
        assert robot.name == name and robot.corner_cutting and robot.steps_per_side == 2
    assert isinstance(make_moving_planner("astar-once"), AStarRobot)
    with pytest.raises(ArgumentError, match="only among moving obstacles"):
        make_planner("astar-once")
    # astar-replan also drives a still map, on what it senses: the freespace-assumption A* robot
    assert "astar-replan" in planner_names(static=True) and "astar-once" not in planner_names(static=True)
    assert isinstance(make_planner("astar-replan", known="sensed"), AStarReplanPlanner)
    assert SEARCH_PLANNERS == ("astar", "dijkstra")
    # The rule planner needs no model but is no search: it drives.
    assert planner_names(static=True, needs_model=False) == (
        "global-rule",
        "rule",
        "astar",
        "dijkstra",
        "dstar-lite",
        "astar-replan",
    )


def test_what_a_planner_may_know_comes_from_its_spec():
    sensed = [s.name for s in PLANNERS.values() if "sensed" in s.known]
    assert sensed == [
        "hybrid",
        "qlearning",
        "ann",
        "global-local",
        "global-rule",
        "rule",
        "dstar-lite",
        "astar-replan",
    ]
    rule = make_planner("global-rule", known="sensed", sense_radius=3)
    assert (rule.known, rule.sense_radius) == ("sensed", 3)
    assert all("full" in s.known for s in PLANNERS.values())
    dstar = make_planner("dstar-lite", known="sensed", sense_radius=3, corner_cutting=True)
    assert isinstance(dstar, DStarLitePlanner)
    assert (dstar.known, dstar.sense_radius, dstar.corner_cutting) == ("sensed", 3, True)
    # astar is the yardstick: it plans on the true map whatever it is told
    assert planner_spec("astar").yardstick and make_planner("astar", known="sensed").name == "astar"
    with pytest.raises(ArgumentError, match=r"planner dijkstra cannot run with --known sensed.*dstar-lite"):
        make_planner("dijkstra", known="sensed")
    with pytest.raises(ArgumentError, match="full, sensed"):
        make_planner("dstar-lite", known="partly")
    # the reactive planners see only the paper's 5x5 window
    assert isinstance(make_planner("rule", known="sensed"), WindowSensing)
    with pytest.raises(ArgumentError, match="--sense-radius 3: planner rule senses only the paper's 5x5"):
        make_planner("rule", known="sensed", sense_radius=3)


def test_what_runs_among_moving_obstacles_and_what_it_may_know():
    assert unsupported("astar-replan", "sensed", moving=True) == ""
    assert unsupported("hybrid", "sensed", moving=True) == ""
    assert "astar-once cannot run with --known sensed" in unsupported("astar-once", "sensed", moving=True)
    can = "hybrid, qlearning, ann, global-local, global-rule, rule, astar-replan"
    assert f"planners that can among moving obstacles: {can}" in unsupported(
        "astar-once", "sensed", moving=True
    )
    assert unsupported("dstar-lite", moving=True).startswith("planner dstar-lite cannot run among moving")
    assert "every robot among moving obstacles senses only" in unsupported(
        "astar-replan", "sensed", 4, moving=True
    )


def test_moving_planners_need_what_their_spec_says():
    with pytest.raises(ArgumentError, match="cannot run among moving obstacles"):
        make_moving_planner("astar")
    with pytest.raises(ArgumentError, match="needs a trained model"):
        make_moving_planner("hybrid")
    with pytest.raises(ArgumentError, match="is not one of"):
        make_moving_planner("nope")


def test_a_registered_robot_runs_a_schedule():
    room = load_map("builtin:empty-room")
    wall = Obstacle("blink", (8, 7), size=(1, 3), on=1000, off=1)
    schedule = ObstacleSchedule(room, (2, 8), (13, 8), (wall,), period=1)
    once = make_moving_planner("astar-once").run(schedule, 0)
    replan = make_moving_planner("astar-replan").run(schedule, 0)
    assert once.moving and once.reason.startswith("collision") and once.collisions == 1
    assert replan.success and replan.replans == 1 and replan.to_dict()["extra_length"] > 0
