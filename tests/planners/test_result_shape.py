"""One result shape: a :class:`PlanResult` has the names its ``to_dict()`` (and so the CLI's JSON)
has — ``path``, not ``cells``, and ``length_m`` in metres on a map with a resolution — from every
planner kind that plans on a static map or runs among moving obstacles."""

from __future__ import annotations

import dataclasses
import math

import pytest

from qnav.learn.model import load_model
from qnav.planners.astar import AStar
from qnav.planners.registry import PLANNERS, make_moving_planner, make_planner
from qnav.planners.result import PlanResult
from qnav.world.load import load_map
from qnav.world.obstacle_schedule import ObstacleSpec

ROS = load_map("builtin:ten-by-ten")  # a ROS map: 0.05 m per cell (its yaml)
ASCII = load_map("builtin:empty-room")  # no metric frame


def _ends(grid):
    """The first free cell and the last free cell A* reaches from it."""
    free = [(int(x), int(y)) for x, y in grid.free_cells()]
    astar = AStar(grid)
    return free[0], next(c for c in reversed(free) if astar.plan(free[0], c).success)


def test_python_names_are_the_json_names():
    fields = {f.name for f in dataclasses.fields(PlanResult)}
    assert "path" in fields and "cells" not in fields
    start, goal = _ends(ROS)
    d = make_planner("astar").plan(ROS, start, goal).to_dict()
    assert "path" in d and "cells" not in d and "length_m" in d
    internal = {"moving", "astar_length", "extra_length", "waits", "decisions", "seen", "resolution"}
    assert set(d) - {"length_m"} == fields - internal


STATIC = [(n, k) for n, spec in PLANNERS.items() if spec.static for k in spec.known]
MOVING = [(n, k) for n, spec in PLANNERS.items() if spec.dynamic for k in spec.known]


@pytest.fixture(scope="module")
def general():
    return load_model("builtin:general")


@pytest.mark.parametrize(("name", "known"), STATIC)
def test_length_m_is_the_length_times_the_resolution(name, known, general):
    """Every planner of the registry, with every map knowledge it takes."""
    model = general if PLANNERS[name].needs_model else None
    assert ROS.resolution is not None
    start, goal = _ends(ROS)
    r = make_planner(name, model, known=known).plan(ROS, start, goal)
    assert r.success, r.reason
    assert r.length_m == pytest.approx(r.length * ROS.resolution)
    assert r.to_dict()["length_m"] == r.length_m
    assert r.to_dict()["path"] == [list(c) for c in r.path]
    cells = make_planner(name, model, known=known).plan(ASCII, *_ends(ASCII))
    assert cells.length_m is None and cells.to_dict()["length_m"] is None and math.isfinite(cells.length)


def test_a_failed_plan_has_no_length_in_metres():
    r = PlanResult("astar", False, resolution=0.05)
    assert r.length_m is None and r.to_dict()["length_m"] is None


@pytest.mark.parametrize(("name", "known"), MOVING)
def test_a_run_among_moving_obstacles_gives_length_m_too(name, known, general):
    start, goal = _ends(ROS)
    route = AStar(ROS).plan(start, goal).path
    schedule = ObstacleSpec(count=1).schedule(ROS, start, goal, seed=0, route=route)
    model = general if PLANNERS[name].needs_model else None
    r = make_moving_planner(name, model, known=known).run(schedule)
    d = r.to_dict()
    assert d["path"] == [list(c) for c in r.path] and "cells" not in d
    assert d["length_m"] == pytest.approx(r.length * ROS.resolution)
