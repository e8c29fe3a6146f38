"""Runs exported as ROS 2 bags, decoded back with the mcap libraries' own ROS 2 decoder (not
qnav's reader): every grid cell, the resolution, origin and frames, the plan equal to
``--json``'s ``path_world``, the quaternions, the poses of a learned run turns included, stamps
rising 0.1 s a step, and the moving obstacles of a run among them."""

from __future__ import annotations

import itertools
import json
import math
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from qnav.cli.main import main
from qnav.errors import ArgumentError
from qnav.evaluate.moving import run_dynamic
from qnav.learn.model import load_model
from qnav.planners.astar import AStar
from qnav.planners.mcap_export import START_NS, export_mcap
from qnav.world import load_map
from qnav.world.bag import read_mcap
from qnav.world.obstacle_schedule import ObstacleSchedule

STEP_NS = 100_000_000


def decode(path: Path) -> dict[str, list[Any]]:
    """Per topic, ``(schema, channel, message, decoded)`` in log-time order."""
    out: dict[str, list[Any]] = defaultdict(list)
    with path.open("rb") as fh:
        for item in make_reader(fh, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            out[item.channel.topic].append(item)
    return dict(out)


def _yaw(q: Any) -> float:
    assert math.isclose(q.x**2 + q.y**2 + q.z**2 + q.w**2, 1.0) and q.x == q.y == 0.0
    return 2 * math.atan2(q.z, q.w)


def _same_angle(a: float, b: float) -> bool:
    return math.isclose(math.remainder(a - b, 2 * math.pi), 0.0, abs_tol=1e-9)


def _plan(capsys, *argv: str) -> dict[str, Any]:
    capsys.readouterr()
    assert main(["plan", *argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_a_plan_on_a_ros_map_decodes_into_the_three_topics(tmp_path: Path, capsys):
    bag = tmp_path / "tb3.mcap"
    where = ["--map", "builtin:turtlebot3-world", "--world", "--start=-2,-0.5", "--goal", "1.5,0.5"]
    out = _plan(capsys, *where, "--export", str(bag))
    topics = decode(bag)
    assert set(topics) == {"/map", "/plan", "/robot/pose"}
    for items in topics.values():
        assert all(i.schema.encoding == "ros2msg" and i.channel.message_encoding == "cdr" for i in items)
    grid = load_map("builtin:turtlebot3-world")

    (m,) = topics["/map"]
    g = m.decoded_message
    assert m.schema.name == "nav_msgs/msg/OccupancyGrid" and g.header.frame_id == "map"
    assert (g.info.width, g.info.height) == (384, 384)
    assert g.info.resolution == np.float32(0.05)
    assert (g.info.origin.position.x, g.info.origin.position.y) == (-10.0, -10.0) and _yaw(
        g.info.origin.orientation
    ) == 0
    cells = np.asarray(g.data, dtype=np.int8).reshape(384, 384)[::-1]  # row 0 of the message is the bottom
    expected = np.where(grid.free, 0, 100)
    expected[grid.unknown] = -1
    assert np.array_equal(cells, expected)

    (p,) = topics["/plan"]
    assert p.schema.name == "nav_msgs/msg/Path" and p.decoded_message.header.frame_id == "map"
    poses = p.decoded_message.poses
    assert [[q.pose.position.x, q.pose.position.y] for q in poses] == out["path_world"]
    assert all(q.header.frame_id == "map" for q in poses)
    for a, b in itertools.pairwise(poses):  # each faces the next cell
        dx, dy = b.pose.position.x - a.pose.position.x, b.pose.position.y - a.pose.position.y
        assert _same_angle(_yaw(a.pose.orientation), math.atan2(dy, dx))

    robot = topics["/robot/pose"]
    assert robot[0].schema.name == "geometry_msgs/msg/PoseStamped" and len(robot) == len(out["path"])
    stamps = [
        r.decoded_message.header.stamp.sec * 10**9 + r.decoded_message.header.stamp.nanosec for r in robot
    ]
    assert (
        stamps == [START_NS + i * STEP_NS for i in range(len(robot))] == [r.message.log_time for r in robot]
    )
    assert [r.decoded_message.pose.position.x for r in robot] == [q.pose.position.x for q in poses]


def test_the_bag_reads_back_as_the_same_map_and_plans_the_same(tmp_path: Path, capsys):
    bag = tmp_path / "depot.mcap"
    where = ["--start", "40,40", "--goal", "500,250"]
    yaml_out = _plan(capsys, "--map", "builtin:depot", *where, "--export", str(bag))
    grid, back = load_map("builtin:depot"), read_mcap(bag)
    assert np.array_equal(back.free, grid.free) and (back.resolution, back.origin) == (0.05, grid.origin)
    bag_out = _plan(capsys, "--map", str(bag), *where)
    assert bag_out["path_world"] == yaml_out["path_world"] and bag_out["length"] == yaml_out["length"]


def test_a_learned_run_exports_every_pose_turns_included(tmp_path: Path, capsys):
    bag = tmp_path / "hybrid.mcap"
    out = _plan(
        capsys, "--map", "builtin:room-32-32-4", "--planner", "hybrid", "--model", "builtin:general",
        "--start", "22,3", "--goal", "2,2", "--heading", "w", "--export", str(bag),
    )  # fmt: skip
    grid = load_map("builtin:room-32-32-4")
    robot = [r.decoded_message for r in decode(bag)["/robot/pose"]]
    assert len(robot) == len(out["poses"]) == out["steps"] + 1 and out["turns"] > 0
    for r, (x, y, h) in zip(robot, out["poses"], strict=True):
        assert (r.pose.position.x, r.pose.position.y) == (x + 0.5, grid.height - 1 - y + 0.5)  # 1 m cells
        assert _same_angle(_yaw(r.pose.orientation), h * math.pi / 4)
    assert len({(r.pose.position.x, r.pose.position.y) for r in robot}) < len(robot)  # turned in place


def test_a_map_without_resolution_is_written_at_one_metre_and_says_so(tmp_path: Path, capsys):
    bag = tmp_path / "arena.mcap"
    capsys.readouterr()
    argv = ["plan", "--map", "builtin:arena", "--start", "3,3", "--goal", "40,40", "--export", str(bag)]
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert "no resolution" in err and "1 m a cell" in err
    g = decode(bag)["/map"][0].decoded_message
    assert g.info.resolution == 1.0 and g.info.origin.position.x == 0.0
    bag.write_bytes(b"keep me")
    assert main(argv) == 2 and bag.read_bytes() == b"keep me"
    assert "--force" in capsys.readouterr().err
    assert main([*argv, "--force"]) == 0 and read_mcap(bag).resolution == 1.0


def test_a_run_among_moving_obstacles_records_them_per_step(tmp_path: Path):
    grid = load_map("builtin:room-32-32-4")
    start, goal = (22, 3), (2, 2)
    route = AStar(grid).plan(start, goal).path
    schedule = ObstacleSchedule.generate(grid, start, goal, seed=3, count=6, period=2, route=route)
    model = load_model("builtin:general")
    for planner in ("astar-replan", "hybrid"):
        result = run_dynamic(planner, schedule, 0, model=model)
        bag = export_mcap(result, grid, tmp_path / f"{planner}.mcap", schedule=schedule)
        topics = decode(bag)
        assert set(topics) == {"/map", "/plan", "/robot/pose", "/obstacles"}
        arrays = topics["/obstacles"]
        assert arrays[0].schema.name == "visualization_msgs/msg/MarkerArray"
        assert len(arrays) == len(topics["/robot/pose"]) == len(result.poses)
        assert [a.message.log_time for a in arrays] == [r.message.log_time for r in topics["/robot/pose"]]
        layouts = []
        for a, (x, y, _h) in zip(arrays, result.poses, strict=True):
            markers = a.decoded_message.markers
            assert markers[0].action == 3 and all(m.header.frame_id == "map" for m in markers)
            covered = set()
            for m in markers[1:]:
                assert m.type == 6 and m.action == 0 and m.scale.x == 1.0 and m.color.a > 0
                covered |= {(int(p.x - 0.5), int(grid.height - 1 - (p.y - 0.5))) for p in m.points}
            assert all(grid.is_free(c) for c in covered) and (x, y) not in covered
            layouts.append(frozenset(covered))
        world = schedule.world()
        assert layouts[0] == {(int(c[1]), int(c[0])) for c in np.argwhere(world.occupied)}
        assert len(set(layouts)) > 1  # they moved


def test_exports_refuse_what_they_cannot_write(tmp_path: Path):
    grid = load_map("builtin:room-32-32-4")
    failed = AStar(grid).plan((22, 3), (22, 3))
    failed.path = []
    with pytest.raises(ArgumentError, match="no path to export"):
        export_mcap(failed, grid, tmp_path / "f.mcap")
    other = ObstacleSchedule.generate(
        load_map("builtin:arena"), (3, 3), (40, 40), seed=0, placement="uniform"
    )
    ok = AStar(grid).plan((22, 3), (2, 2))
    with pytest.raises(ArgumentError, match="another map"):
        export_mcap(ok, grid, tmp_path / "o.mcap", schedule=other)
    assert not list(tmp_path.iterdir())
