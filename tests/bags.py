"""Bags written by the mcap libraries alone (``mcap_ros2.writer``), not by qnav: the test data
of qnav's MCAP reader. The definitions are written here as rosbag2 stores them (comments and
all), independently of :mod:`qnav.world.rosmsg`."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from mcap.writer import CompressionType
from mcap_ros2.writer import Writer

SEP = "=" * 80
OCCUPANCY_GRID_DEF = f"""# This represents a 2-D grid map
std_msgs/Header header

# MetaData for the map
MapMetaData info

# The map data, in row-major order, starting with (0,0).
# Cell (1, 0) will be listed second, representing the next cell in the x direction.
int8[] data
{SEP}
MSG: std_msgs/msg/Header
builtin_interfaces/Time stamp
string frame_id
{SEP}
MSG: builtin_interfaces/msg/Time
int32 sec
uint32 nanosec
{SEP}
MSG: nav_msgs/msg/MapMetaData
builtin_interfaces/Time map_load_time
float32 resolution
uint32 width
uint32 height
geometry_msgs/Pose origin
{SEP}
MSG: geometry_msgs/msg/Pose
Point position
Quaternion orientation
{SEP}
MSG: geometry_msgs/msg/Point
float64 x
float64 y
float64 z
{SEP}
MSG: geometry_msgs/msg/Quaternion
float64 x 0
float64 y 0
float64 z 0
float64 w 1
"""
POINT_DEF = "float64 x\nfloat64 y\nfloat64 z\n"


def grid_message(
    values: np.ndarray,
    *,
    resolution: float = 0.05,
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0),
    quaternion: Sequence[float] | None = None,
    width: int | None = None,
    height: int | None = None,
    frame: str = "map",
) -> dict[str, Any]:
    """An OccupancyGrid of ``values`` (``(rows, cols)``, row 0 at the BOTTOM, as ROS orders them);
    ``width``/``height`` override the declared size, ``quaternion`` the origin's yaw."""
    rows, cols = values.shape
    x, y, yaw = origin
    qx, qy, qz, qw = (
        quaternion if quaternion is not None else (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))
    )
    return {
        "header": {"stamp": {"sec": 5, "nanosec": 0}, "frame_id": frame},
        "info": {
            "map_load_time": {"sec": 5, "nanosec": 0},
            "resolution": resolution,
            "width": cols if width is None else width,
            "height": rows if height is None else height,
            "origin": {
                "position": {"x": x, "y": y, "z": 0.0},
                "orientation": {"x": qx, "y": qy, "z": qz, "w": qw},
            },
        },
        "data": values.astype(np.int8).reshape(-1).tolist(),
    }


def write_bag(
    path: Path,
    messages: Sequence[tuple[str, dict[str, Any], int]],
    *,
    points: Sequence[tuple[str, int]] = (),
    compression: CompressionType = CompressionType.ZSTD,
    crcs: bool = True,
) -> Path:
    """A bag of OccupancyGrid ``messages`` ``(topic, message, log_time)`` in that file order,
    plus ``geometry_msgs/msg/Point`` messages ``(topic, log_time)``; ``crcs`` false leaves the
    CRCs out (0), so that a changed byte reaches the records."""
    with path.open("wb") as fh:
        writer = Writer(fh, compression=compression, enable_crcs=crcs)
        grid = writer.register_msgdef("nav_msgs/msg/OccupancyGrid", OCCUPANCY_GRID_DEF)
        point = writer.register_msgdef("geometry_msgs/msg/Point", POINT_DEF)
        for topic, log_time in points:
            writer.write_message(topic, point, {"x": 1.0, "y": 2.0, "z": 3.0}, log_time=log_time)
        for topic, message, log_time in messages:
            writer.write_message(topic, grid, message, log_time=log_time)
        writer.finish()
    return path


def ros_values(free: np.ndarray, unknown: np.ndarray | None = None) -> np.ndarray:
    """qnav-ordered masks (row 0 at the top) as ROS values (row 0 at the bottom): 0, 100, -1."""
    values = np.where(free, 0, 100).astype(np.int8)
    if unknown is not None:
        values[unknown] = -1
    return values[::-1]
