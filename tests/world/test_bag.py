"""A ROS 2 bag as a map: bags written by the mcap libraries (tests/bags.py), not by qnav, read
back cell for cell; the shipped ROS maps as map_server would publish them give the same grid and
the same plan as their YAML; every broken bag is one line."""

from __future__ import annotations

import math
import struct
import tracemalloc
from pathlib import Path

import numpy as np
import pytest
from mcap.writer import CompressionType
from PIL import Image

from qnav.errors import MapFormatError
from qnav.planners.astar import astar
from qnav.world import load_map
from qnav.world.bag import read_mcap, write_mcap
from qnav.world.builtin import data_path
from qnav.world.grid import Grid
from qnav.world.load import sniff_kind
from qnav.world.ros import read_ros

from ..bags import grid_message, ros_values, write_bag


def _published(yaml_name: str, free_thresh: float, occupied_thresh: float = 0.65) -> np.ndarray:
    """The OccupancyGrid values nav2's map_server publishes for a shipped trinary map (negate 0),
    computed from the image with Pillow: occ = (255 - v) / 255; > occupied 100, < free 0, else -1."""
    pgm = data_path(f"ros/{yaml_name}.pgm")
    v = np.asarray(Image.open(pgm).convert("L"), dtype=np.float64)
    occ = (255.0 - v) / 255.0
    values = np.full(v.shape, -1, dtype=np.int8)
    values[occ > occupied_thresh] = 100
    values[(occ < free_thresh) & ~(occ > occupied_thresh)] = 0
    return values[::-1]  # the image's top row is the grid's last


@pytest.mark.parametrize(("name", "free_thresh"), [("map", 0.196), ("depot", 0.25), ("TenByTen", 0.196)])
def test_a_shipped_map_as_map_server_publishes_it_reads_as_its_yaml(tmp_path: Path, name: str, free_thresh):
    ros = read_ros(data_path(f"ros/{name}.yaml"))
    message = grid_message(_published(name, free_thresh), resolution=ros.resolution, origin=ros.origin)
    bag = read_mcap(write_bag(tmp_path / f"{name}.mcap", [("/map", message, 10)]))
    assert np.array_equal(bag.free, ros.free) and np.array_equal(bag.unknown, ros.unknown)
    assert bag.resolution == ros.resolution and bag.origin == ros.origin
    assert bag.name == name and bag.source == str(tmp_path / f"{name}.mcap")


def test_a_bag_of_a_ros_map_gives_the_same_plan_as_its_yaml(tmp_path: Path):
    ros = read_ros(data_path("ros/map.yaml"))
    message = grid_message(_published("map", 0.196), resolution=ros.resolution, origin=ros.origin)
    bag = load_map(write_bag(tmp_path / "tb3.mcap", [("/map", message, 10)]))
    start, goal = (ros.world_to_cell((-2.0, -0.5)), ros.world_to_cell((1.5, 0.5)))
    assert (bag.world_to_cell((-2.0, -0.5)), bag.world_to_cell((1.5, 0.5))) == (start, goal)
    a, b = astar(ros, start, goal), astar(bag, start, goal)
    assert a.success and a.path == b.path and a.length == b.length
    assert [ros.cell_to_world(c) for c in a.path] == [bag.cell_to_world(c) for c in b.path]


def test_every_int8_value_is_read_as_map_saver_trinary(tmp_path: Path):
    values = np.arange(-128, 128, dtype=np.int16).astype(np.int8).reshape(1, 256)
    grid = read_mcap(write_bag(tmp_path / "v.mcap", [("/map", grid_message(values), 1)]))
    v = values[0].astype(int)
    assert grid.free[0].tolist() == [0 <= x <= 25 for x in v]
    occupied = ~grid.free[0] & ~grid.unknown[0]
    assert occupied.tolist() == [65 <= x <= 100 for x in v]
    freed = read_mcap(tmp_path / "v.mcap", unknown_free=True)
    assert freed.free[0].tolist() == [not (65 <= x <= 100) for x in v]
    assert np.array_equal(freed.unknown, grid.unknown)


def test_rows_are_flipped_and_the_origin_yaw_is_honoured(tmp_path: Path):
    values = np.zeros((3, 4), np.int8)
    values[0, 0] = 100  # ROS row 0 is the bottom: qnav's last row
    message = grid_message(values, resolution=0.5, origin=(1.0, -2.0, math.pi / 2))
    grid = read_mcap(write_bag(tmp_path / "t.mcap", [("/map", message, 1)]))
    assert not grid.free[2, 0] and grid.free_count == 11
    assert math.isclose(grid.origin[2], math.pi / 2) and grid.origin[:2] == (1.0, -2.0)
    # The lower-left cell's centre: 0.25 m along the turned x axis (world +y), 0.25 m along -x.
    assert np.allclose(grid.cell_to_world((0, 2)), (1.0 - 0.25, -2.0 + 0.25))


def test_the_last_message_of_the_first_grid_topic_and_another_by_name(tmp_path: Path):
    first, later, other = (np.full((2, 2), v, np.int8) for v in (0, 100, -1))
    messages = [
        ("/map", grid_message(later), 30),
        ("/map", grid_message(first), 20),
        ("/costmap", grid_message(other), 40),
    ]
    bag = write_bag(tmp_path / "m.mcap", messages, points=[("/odom", 1)])
    assert read_mcap(bag).free_count == 0  # log time 30 is the last on /map, though not last in the file
    chosen = read_mcap(bag, topic="/costmap")
    assert chosen.unknown.all()
    assert sniff_kind(bag) == "mcap"
    renamed = tmp_path / "noext"
    renamed.write_bytes(bag.read_bytes())
    assert sniff_kind(renamed) == "mcap" and load_map(renamed).free_count == 0


@pytest.mark.parametrize("compression", [CompressionType.NONE, CompressionType.LZ4, CompressionType.ZSTD])
def test_every_chunk_compression_reads(tmp_path: Path, compression):
    values = ros_values(np.eye(5, dtype=bool))
    bag = write_bag(tmp_path / "c.mcap", [("/map", grid_message(values), 1)], compression=compression)
    assert np.array_equal(read_mcap(bag).free, np.eye(5, dtype=bool))


def test_qnavs_own_map_writer_round_trips(tmp_path: Path):
    grid = read_ros(data_path("ros/map.yaml"))
    back = read_mcap(write_mcap(grid, tmp_path / "w.mcap"))
    assert np.array_equal(back.free, grid.free) and np.array_equal(back.unknown, grid.unknown)
    assert back.resolution == 0.05 and back.origin == (-10.0, -10.0, 0.0)
    with pytest.raises(MapFormatError, match="exists"):
        write_mcap(grid, tmp_path / "w.mcap")
    plain = Grid(np.array([[True, False]]))
    assert read_mcap(write_mcap(plain, tmp_path / "p.mcap")).resolution == 1.0


# -- broken bags ----------------------------------------------------------------------------


def _one_line(path: Path, *words: str, **options) -> str:
    with pytest.raises(MapFormatError) as info:
        read_mcap(path, **options)
    text = str(info.value)
    assert "\n" not in text and str(path) in text
    for word in words:
        assert word in text, text
    return text


def _good(tmp_path: Path, name: str = "g.mcap", **kw) -> Path:
    return write_bag(tmp_path / name, [("/map", grid_message(ros_values(np.ones((6, 7), bool))), 1)], **kw)


def test_a_truncated_bag_is_refused_at_every_cut(tmp_path: Path):
    data = _good(tmp_path).read_bytes()
    cut = tmp_path / "cut.mcap"
    for end in (9, 40, len(data) // 2, len(data) - 30, len(data) - 1):
        cut.write_bytes(data[:end])
        _one_line(cut)
    cut.write_bytes(data[: len(data) // 2])
    assert "truncated" in _one_line(cut)


def test_files_that_are_not_mcap(tmp_path: Path):
    text = tmp_path / "t.mcap"
    text.write_text("image: map.pgm\n")
    _one_line(text, "not an MCAP file")
    empty = tmp_path / "e.mcap"
    empty.write_bytes(b"")
    _one_line(empty)
    with pytest.raises(MapFormatError, match="no such file"):
        read_mcap(tmp_path / "missing.mcap")


def test_a_bag_without_an_occupancy_grid_names_its_topics(tmp_path: Path):
    bag = write_bag(tmp_path / "p.mcap", [], points=[("/odom", 1)])
    _one_line(bag, "no nav_msgs/msg/OccupancyGrid topic", "/odom (geometry_msgs/msg/Point)")
    _one_line(_good(tmp_path), "no topic /nope", "/map", topic="/nope")


def test_another_schema_on_the_named_topic(tmp_path: Path):
    bag = write_bag(
        tmp_path / "p.mcap", [("/map", grid_message(np.zeros((2, 2), np.int8)), 1)], points=[("/odom", 1)]
    )
    _one_line(bag, "/odom carries geometry_msgs/msg/Point, not nav_msgs/msg/OccupancyGrid", topic="/odom")


def test_a_declared_size_far_beyond_the_data_allocates_nothing(tmp_path: Path):
    message = grid_message(np.zeros((2, 2), np.int8), width=65535, height=65535)
    bag = write_bag(tmp_path / "big.mcap", [("/map", message, 1)])
    tracemalloc.start()
    try:
        _one_line(bag, "declares 65535x65535", "holds 4 values")
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 16 << 20  # a 4 GB grid never allocated


@pytest.mark.parametrize("resolution", [0.0, -0.05, float("nan"), float("inf")])
def test_a_resolution_that_is_not_positive(tmp_path: Path, resolution: float):
    bag = write_bag(
        tmp_path / "r.mcap", [("/map", grid_message(np.zeros((2, 2), np.int8), resolution=resolution), 1)]
    )
    _one_line(bag, "resolution")


def test_a_tilted_or_empty_origin_orientation(tmp_path: Path):
    tilted = grid_message(np.zeros((2, 2), np.int8), quaternion=(0.3, 0.0, 0.0, 0.95))
    _one_line(write_bag(tmp_path / "t.mcap", [("/map", tilted, 1)]), "tilted")
    empty = grid_message(np.zeros((2, 2), np.int8), quaternion=(0.0, 0.0, 0.0, 0.0))
    _one_line(write_bag(tmp_path / "e.mcap", [("/map", empty, 1)]), "not a rotation")


def _chunk_size_field(data: bytes) -> int:
    """The offset of the first Chunk record's ``uncompressed_size`` (after the magic, walking
    ``opcode u8, length u64`` records to opcode 0x06)."""
    at = 8
    while data[at] != 0x06:
        at += 9 + struct.unpack_from("<Q", data, at + 1)[0]
    return at + 9 + 16  # past opcode, length and the two message times


def test_a_chunk_declaring_a_huge_size_is_refused_before_decompressing(tmp_path: Path):
    for compression in (CompressionType.NONE, CompressionType.ZSTD):
        data = bytearray(_good(tmp_path, f"{compression.name}.mcap", compression=compression).read_bytes())
        at = _chunk_size_field(bytes(data))
        for declared, words in (((1 << 62), "more than qnav unpacks"), (1 << 20, "declares")):
            struct.pack_into("<Q", data, at, declared)
            bad = tmp_path / "bad.mcap"
            bad.write_bytes(bytes(data))
            _one_line(bad, words)


def test_a_flipped_byte_in_a_chunk_fails_its_crc(tmp_path: Path):
    data = bytearray(_good(tmp_path, compression=CompressionType.NONE).read_bytes())
    at = _chunk_size_field(bytes(data)) + 60  # inside the chunk's records
    data[at] ^= 0xFF
    bad = tmp_path / "flip.mcap"
    bad.write_bytes(bytes(data))
    _one_line(bad)


def test_an_empty_topic_name_is_refused(tmp_path: Path):
    _one_line(_good(tmp_path), "topic is empty", topic=" ")
