"""Bags on the command line: ``--map bag.mcap`` with ``--map-topic`` and ``--unknown-free``
flowing to the reader like the other loader flags, and broken bags refused in one line."""

from __future__ import annotations

import numpy as np

from ..bags import grid_message, write_bag


def _two_topics(tmp_path):
    walls = np.zeros((5, 9), np.int8)
    walls[1:, 4] = 100  # ROS rows from the bottom: a wall open only at the top row
    unknown = walls.copy()
    unknown[0, 4] = -1  # ... and in the other grid the gap at the bottom is unknown
    unknown[4, 4] = -1
    return write_bag(
        tmp_path / "b.mcap", [("/map", grid_message(walls), 1), ("/costmap", grid_message(unknown), 2)]
    )


def test_map_topic_and_unknown_free_reach_the_bag_reader(tmp_path, qnav):
    bag = _two_topics(tmp_path)
    plan = ["plan", "--map", bag, "--start", "0,4", "--goal", "8,4"]
    assert qnav(*plan).code == 0  # /map, the first grid topic: through the gap at the top
    assert qnav(*plan, "--map-topic", "/costmap").code == 1  # no gap: not connected
    freed = qnav(*plan, "--map-topic", "/costmap", "--unknown-free")
    assert freed.code == 0 and "(8.000000 in cells)" in freed.out  # straight through the freed gap
    shown = qnav("show", bag, "--map-topic", "/costmap", "--out", tmp_path / "s.png")
    assert shown.code == 0, shown.err


def test_bag_faults_are_one_line(tmp_path, refused):
    bag = _two_topics(tmp_path)
    refused(
        ["plan", "--map", bag, "--map-topic", "/nope", "--start", "0,4", "--goal", "8,4"],
        "no topic /nope",
        str(bag),
    )
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(bag.read_bytes()[:200])
    refused(["plan", "--map", cut, "--start", "0,4", "--goal", "8,4"], "truncated", str(cut))
    fake = tmp_path / "fake.mcap"
    fake.write_text("type octile\n")
    refused(["show", fake, "--out", tmp_path / "f.png"], "not an MCAP file")
    refused(
        ["show", "builtin:depot", "--map-topic", "/map", "--out", tmp_path / "d.png"], "--map-topic", "mcap"
    )
