"""Robot-ready exports: CSV, JSON and nav_msgs/Path YAML that load back to the same cells."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from qnav.cli.main import main
from qnav.errors import ArgumentError
from qnav.planners.astar import astar
from qnav.planners.export import export_path, export_rows, load_exported, path_poses
from qnav.planners.result import PlanResult
from qnav.world import load_map
from qnav.world.grid import Grid

TB3 = load_map("builtin:turtlebot3-world")


def _tb3_plan() -> PlanResult:
    start = TB3.world_to_cell((-2.0, -0.5))
    goal = TB3.world_to_cell((1.5, 0.5))
    result = astar(TB3, start, goal)
    assert result.success
    return result


@pytest.mark.parametrize("suffix", [".csv", ".json", ".yaml"])
def test_ros_paths_are_metres_that_map_back_to_the_same_cells(tmp_path, suffix):
    result = _tb3_plan()
    out = export_path(result, TB3, tmp_path / f"path{suffix}")
    frame, positions = load_exported(out)
    assert frame == "map" and len(positions) == len(result.path)
    assert [TB3.world_to_cell(p) for p in positions] == result.path
    # Metres, not cells: consecutive poses are one cell (0.05 m) or a diagonal apart.
    steps = np.hypot(*np.diff(np.asarray(positions), axis=0).T)
    assert np.all(np.isclose(steps, 0.05) | np.isclose(steps, 0.05 * math.sqrt(2)))


def test_nav_path_yaml_has_the_message_shape_and_unit_quaternions(tmp_path):
    result = _tb3_plan()
    data = yaml.safe_load(export_path(result, TB3, tmp_path / "p.yaml").read_text())
    assert data["header"]["frame_id"] == "map"
    first = data["poses"][0]["pose"]
    q = first["orientation"]
    assert math.isclose(q["x"] ** 2 + q["y"] ** 2 + q["z"] ** 2 + q["w"] ** 2, 1.0)
    # The yaw points from the first cell to the second, in the map frame (y up).
    (x0, y0), (x1, y1) = (TB3.cell_to_world(c) for c in result.path[:2])
    yaw = 2 * math.atan2(q["z"], q["w"])
    assert math.isclose(math.remainder(yaw - math.atan2(y1 - y0, x1 - x0), 2 * math.pi), 0.0, abs_tol=1e-9)


def test_a_turned_origin_is_honoured():
    grid = Grid(np.ones((6, 8), bool), name="turned", resolution=0.5, origin=(1.0, -2.0, math.pi / 2))
    result = astar(grid, (0, 5), (7, 5))  # along the bottom row: east in cells
    frame, rows = export_rows(result, grid)
    assert frame == "map"
    assert [grid.world_to_cell((r["x"], r["y"])) for r in rows] == result.path
    assert all(math.isclose(r["yaw"], math.pi / 2) for r in rows)  # east in the grid is north in the world


def test_maps_without_a_frame_export_cells_and_headings(tmp_path):
    grid = load_map("builtin:room-32-32-4")
    result = astar(grid, (22, 3), (2, 2))
    frame, positions = load_exported(export_path(result, grid, tmp_path / "p.json"))
    assert frame == "cells" and [tuple(map(int, p)) for p in positions] == result.path


def test_learned_poses_are_exported_as_driven_turns_included():
    result = PlanResult(
        "hybrid", True, path=[(0, 0), (1, 0)], length=1.0, poses=[(0, 0, 2), (0, 0, 0), (1, 0, 0)]
    )
    assert path_poses(result) == [(0, 0, 2), (0, 0, 0), (1, 0, 0)]
    grid = Grid(np.ones((1, 2), bool), resolution=1.0, origin=(0.0, 0.0, 0.0))
    _, rows = export_rows(result, grid)
    assert [round(r["yaw"], 9) for r in rows] == [round(math.pi / 2, 9), 0.0, 0.0]


def test_bad_exports(tmp_path):
    result = _tb3_plan()
    with pytest.raises(ArgumentError, match=r"\.csv, \.json, \.yaml or \.mcap"):
        export_path(result, TB3, tmp_path / "p.txt")
    failed = PlanResult("astar", False, reason="not connected: no path")
    with pytest.raises(ArgumentError, match="no path to export"):
        export_path(failed, TB3, tmp_path / "p.csv")


def test_cli_export_refuses_to_overwrite_and_accepts_force(tmp_path, capsys):
    out = tmp_path / "p.csv"
    args = ["plan", "--map", "builtin:room-32-32-4", "--start", "22,3", "--goal", "2,2", "--export", str(out)]
    assert main(args) == 0 and out.read_text().startswith("x,y,heading_deg")
    out.write_text("keep me")
    capsys.readouterr()
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--force" in err[0] and out.read_text() == "keep me"
    assert main([*args, "--force"]) == 0 and out.read_text().startswith("x,y,heading_deg")
    assert main([*args[:-1], str(tmp_path / "p.pdf")]) == 2
