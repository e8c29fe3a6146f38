"""The robot floor: what it imports, the map views, and the compiled step against the move rule."""

from __future__ import annotations

import ast
import math
from pathlib import Path

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import qnav.robot
from qnav.robot import Action, Heading, Pose, step
from qnav.robot.kinematics import STEP_LENGTH, ahead_free, step_geometry
from qnav.robot.map_arrays import MapSet, MapView
from qnav.robot.motion import can_advance, move_masks
from qnav.robot.moving_map_arrays import LiveMaps
from qnav.robot.sensing import goal_direction, goal_distance, window_masks
from qnav.world.generators.random_field import random_field

from ..strategies import grids

ROBOT = Path(qnav.robot.__file__).parent
# What the robot floor may import: the floors below it and the numeric libraries.
ALLOWED_QNAV = ("qnav.errors", "qnav.fileio", "qnav.world", "qnav.robot")
FORBIDDEN = ("gymnasium", "matplotlib")


def _imports(path: Path) -> list[str]:
    names = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.append(node.module)
    return names


def test_the_robot_floor_imports_nothing_above_it() -> None:
    modules = sorted(ROBOT.glob("*.py"))
    assert {p.stem for p in modules} >= {
        "actions",
        "headings",
        "motion",
        "sensing",
        "map_arrays",
        "moving_map_arrays",
        "kinematics",
    }
    for path in modules:
        for name in _imports(path):
            if name.startswith("qnav"):
                assert name.startswith(ALLOWED_QNAV), f"{path.name} imports {name}"
            assert not name.startswith(FORBIDDEN), f"{path.name} imports {name}"


def test_a_map_view_addresses_each_map_of_a_set() -> None:
    grids_ = [random_field(7, 5, 0.2, seed=1), random_field(4, 9, 0.2, seed=2)]
    maps = MapSet.build(grids_)
    for m, g in enumerate(grids_):
        view = maps.view(m)
        assert isinstance(view, MapView)
        assert (view.width, view.height) == (g.width, g.height)
        for x, y in g.free_cells().tolist():
            for h in range(8):
                assert ahead_free(view, x, y, h) == can_advance(g.free, x, y, h, False)


def test_live_maps_view_is_the_live_arrays() -> None:
    g = random_field(8, 8, 0.2, seed=3)
    live = LiveMaps(MapSet.build([g]))
    view = live.view
    assert view.moves is live.moves and view.windows is live.windows
    assert (view.base, view.width, view.height) == (0, g.width, g.height)


@settings(max_examples=60, deadline=None)
@given(grids(max_side=12, min_side=2), st.data())
def test_step_geometry_follows_the_move_rule(grid, data) -> None:
    cells = grid.free_cells().tolist()
    assume(len(cells) > 0)
    view = MapView(
        move_masks(grid.free, False).ravel(), window_masks(grid.free).ravel(), 0, grid.width, grid.height
    )
    x, y = data.draw(st.sampled_from(cells))
    gx, gy = data.draw(st.sampled_from(cells))
    heading = data.draw(st.integers(0, 7))
    action = data.draw(st.sampled_from(list(Action)))
    direction, distance = goal_direction(x, y, gx, gy), goal_distance(x, y, gx, gy)
    x2, y2, h2, moved, hit, d2, r2 = step_geometry(
        view, x, y, heading, int(action), gx, gy, direction, distance
    )
    want = step(grid, Pose(x, y, Heading(heading)), action)
    assert (x2, y2, h2) == (want.pose.x, want.pose.y, int(want.pose.heading))
    assert bool(hit) == want.collided
    assert moved == want.distance
    assert moved in (0.0, STEP_LENGTH[heading])
    assert d2 == goal_direction(x2, y2, gx, gy) and r2 == goal_distance(x2, y2, gx, gy)
    assert math.isclose(r2, math.hypot(gx - x2, gy - y2))


def test_step_length_is_one_or_the_diagonal() -> None:
    assert np.allclose(STEP_LENGTH, [1, math.sqrt(2)] * 4)
