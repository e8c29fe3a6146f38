"""``qnav plan`` in world units: metres on maps with a resolution, ``--yaw`` for the start."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from qnav.world.grid import Grid
from qnav.world.load import load_map
from qnav.world.ros import write_ros

from .cli_helpers import check_refusal

# Two cells of the TurtleBot3 world's one large free region (5.82 m apart by A*).
TB3 = ("--map", "builtin:turtlebot3-world", "--start", "179,134", "--goal", "221,233")


def _json(run) -> dict:  # type: ignore[no-untyped-def]
    assert run.code == 0, run.err
    return json.loads(run.out)


def _turned_map(tmp_path) -> Grid:  # type: ignore[no-untyped-def]
    """A ROS map whose frame is turned 0.5 rad and shifted, with 0.1 m cells (written, reloaded)."""
    free = np.ones((12, 20), dtype=bool)
    free[0, :] = free[-1, :] = free[:, 0] = free[:, -1] = False
    free[3:9, 9] = False
    write_ros(Grid(free, name="turned", resolution=0.1, origin=(1.0, -2.0, 0.5)), tmp_path / "turned.yaml")
    return load_map(str(tmp_path / "turned.yaml"))


@pytest.mark.parametrize("planner", ["astar", "dijkstra"])
def test_a_ros_plan_gives_metres_beside_the_cells(qnav, planner):
    out = _json(qnav("plan", *TB3, "--planner", planner, "--json"))
    grid = load_map("builtin:turtlebot3-world")
    assert out["success"] is True and grid.resolution == 0.05
    assert out["length_m"] == out["length"] * grid.resolution
    assert out["length_m"] == pytest.approx(5.819848, abs=1e-6)
    assert len(out["path_world"]) == len(out["path"]) == 100
    for point, cell in zip(out["path_world"], out["path"], strict=True):
        assert tuple(point) == grid.cell_to_world(tuple(cell))
    # the lower-left cell's corner is the origin (-10, -10): cell (179, 134) is at
    # x = -10 + 179.5 * 0.05, y = -10 + (384 - 1 - 134 + 0.5) * 0.05
    assert out["path_world"][0] == pytest.approx([-1.025, 2.475])


def test_path_world_follows_a_turned_frame(qnav, tmp_path):
    grid = _turned_map(tmp_path)
    out = _json(qnav("plan", "--map", tmp_path / "turned.yaml", "--start", "2,6", "--goal", "17,6", "--json"))
    assert out["success"] and out["length_m"] == out["length"] * 0.1
    world = [grid.cell_to_world(tuple(c)) for c in out["path"]]
    assert [tuple(p) for p in out["path_world"]] == world
    # one step along +column moves 0.1 m along the frame's turned x axis
    (x0, y0), (x1, y1) = out["path_world"][0], out["path_world"][1]
    if out["path"][1][1] == out["path"][0][1]:
        assert (x1 - x0, y1 - y0) == pytest.approx((0.1 * math.cos(0.5), 0.1 * math.sin(0.5)))


def test_a_map_without_a_resolution_has_null_world_keys(qnav):
    out = _json(qnav("plan", "--map", "builtin:paper-20x20", "--json"))
    assert out["success"] is True
    assert out["length_m"] is None and out["path_world"] is None
    assert out["yaw"] is None and out["heading"] == 0 and out["heading_yaw"] == 0.0


def test_a_failed_ros_plan_has_no_length_in_metres(qnav):
    args = ("--map", "builtin:turtlebot3-world", "--start", "185,132", "--goal", "179,134", "--json")
    out = json.loads(qnav("plan", *args).out)
    assert out["success"] is False and out["length"] is None
    assert out["length_m"] is None and out["path_world"] == []


def test_the_text_line_gives_metres_and_cells(qnav):
    run = qnav("plan", *TB3)
    assert run.code == 0, run.err
    assert ": length 5.819848 m (116.396970 in cells), 100 cells," in run.out
    plain = qnav("plan", "--map", "builtin:paper-20x20")
    assert ": length 26.384776, 22 cells" in plain.out and " m " not in plain.out


def test_yaw_is_rounded_and_said_so(qnav):
    run = qnav("plan", *TB3, "--yaw", "0.7")
    assert run.code == 0, run.err
    assert "(179, 134) -> (221, 233), yaw 0.70 rad -> heading northeast (0.785 rad): length" in run.out
    out = _json(qnav("plan", *TB3, "--yaw", "-2.5", "--json"))
    assert (out["yaw"], out["heading"]) == (-2.5, 5)
    assert out["heading_yaw"] == pytest.approx(-3 * math.pi / 4)


def test_yaw_is_in_the_map_frame_of_a_turned_map(qnav, tmp_path):
    _turned_map(tmp_path)
    base = ("plan", "--map", tmp_path / "turned.yaml", "--start", "2,6", "--goal", "17,6", "--json")
    # the frame is turned 0.5 rad: a yaw of 0.5 is along +column (east on the grid)
    assert _json(qnav(*base, "--yaw", "0.5"))["heading"] == 0
    out = _json(qnav(*base, "--yaw", str(0.5 + math.pi / 2)))
    assert out["heading"] == 2 and out["heading_yaw"] == pytest.approx(0.5 + math.pi / 2)


def test_yaw_sets_the_exported_start_pose(qnav, tmp_path):
    """A one-cell plan keeps the start heading: the export shows the rounded yaw."""
    target = tmp_path / "p.json"
    run = qnav(
        "plan", "--map", "builtin:turtlebot3-world", "--start", "179,134", "--goal", "179,134",
        "--yaw", "3.0", "--export", target,
    )  # fmt: skip
    assert run.code == 0, run.err
    (pose,) = json.loads(target.read_text())["poses"]
    assert pose["yaw"] == pytest.approx(math.pi)


def test_yaw_and_heading_together_are_refused(qnav):
    check_refusal(qnav("plan", *TB3, "--yaw", "0.5", "--heading", "n"), "--heading", "--yaw")


@pytest.mark.parametrize("value", ["nan", "inf", "-inf", "1e400", "east", ""])
def test_a_yaw_that_is_not_a_finite_number_is_refused(qnav, value):
    check_refusal(qnav("plan", *TB3, f"--yaw={value}"), "--yaw")
