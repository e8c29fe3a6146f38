"""A run as a ROS 2 bag in MCAP, for Foxglove, RViz (through ``ros2 bag play``) and ``ros2 bag``.

Topics (schemas as ROS 2 defines them, :mod:`qnav.world.rosmsg`; CDR messages; frame ``map``):

* ``/map`` (``nav_msgs/msg/OccupancyGrid``), once: the static map, row 0 at the bottom, 0 free,
  100 blocked, -1 unknown (:func:`qnav.world.occupancy.grid_values`), its resolution and origin.
* ``/plan`` (``nav_msgs/msg/Path``), once: one pose per path cell, the cell centres in metres in
  the map frame (what ``qnav plan --json`` gives as ``path_world``), each facing the next cell.
* ``/robot/pose`` (``geometry_msgs/msg/PoseStamped``): one per step, the robot's every pose
  (a learned planner's turns in place included; a search planner's path one cell a step).
* ``/obstacles`` (``visualization_msgs/msg/MarkerArray``), runs among moving obstacles only: one
  per step, a ``DELETEALL`` marker then one ``CUBE_LIST`` of the cells the obstacles cover.

**Time.** Stamps (and log times) start at :data:`START_NS` (1 s: ROS tools read a stamp of 0 as
"the latest") and rise by ``step_seconds`` a step (:data:`STEP_SECONDS`, 0.1 s, whatever the
action: a move, a turn or a wait; so 0.5 m/s straight ahead on a 0.05 m grid). ``/map`` and
``/plan`` are stamped at the start. Every stamp is fixed by the run, so the same run gives the
same bytes.

A map without a resolution (not a ROS map) is written at 1 m a cell with its lower-left corner
at (0, 0): :func:`metric_grid` says so, and ``qnav plan`` prints it.

The obstacles of step ``i`` are the layout after the obstacles' ``i``-th step, replayed from the
schedule with the robot's cells (:class:`~qnav.world.obstacle_schedule.ObstacleWorld` never moves onto
the robot, so the same poses give the same layouts the run met); a run that ends in a collision
keeps, at its last step, the layout it drove into. Needs the ``ros`` extra.
"""

from __future__ import annotations

import io
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from qnav.errors import ArgumentError
from qnav.fileio.writing import atomic_write_bytes
from qnav.planners.poses import path_poses, travel_poses
from qnav.planners.result import PlanResult
from qnav.world.grid import Grid
from qnav.world.obstacle_schedule import ObstacleSchedule
from qnav.world.occupancy import occupancy_grid_message, ros_time
from qnav.world.rosmsg import MARKER, msgdef

__all__ = ["FRAME", "START_NS", "STEP_SECONDS", "TOPICS", "export_mcap", "metric_grid"]

FRAME = "map"
START_NS = 1_000_000_000
STEP_SECONDS = 0.1
#: The topics and their types.
TOPICS = {
    "/map": "nav_msgs/msg/OccupancyGrid",
    "/plan": "nav_msgs/msg/Path",
    "/robot/pose": "geometry_msgs/msg/PoseStamped",
    "/obstacles": "visualization_msgs/msg/MarkerArray",
}
#: The obstacles' colour (RGBA, 0..1): an opaque orange.
_OBSTACLE_RGBA = {"r": 1.0, "g": 0.45, "b": 0.0, "a": 0.9}


def metric_grid(grid: Grid) -> tuple[Grid, bool]:
    """``(grid, False)`` for a map with a resolution; else ``(copy at 1 m a cell with origin
    (0, 0, 0), True)``."""
    if grid.resolution is not None:
        return grid, False
    return grid.with_free(grid.free, resolution=1.0, origin=(0.0, 0.0, 0.0), unknown=grid.unknown), True


def _header(ns: int) -> dict[str, Any]:
    return {"stamp": ros_time(ns), "frame_id": FRAME}


def _pose(x: float, y: float, yaw: float, z: float = 0.0) -> dict[str, Any]:
    return {
        "position": {"x": float(x), "y": float(y), "z": float(z)},
        "orientation": {"x": 0.0, "y": 0.0, "z": math.sin(yaw / 2), "w": math.cos(yaw / 2)},
    }


def _stamped(grid: Grid, pose: tuple[int, int, int], ns: int) -> dict[str, Any]:
    x, y, h = pose
    wx, wy = grid.cell_to_world((x, y))
    return {"header": _header(ns), "pose": _pose(wx, wy, grid.heading_yaw(h))}


def _marker(ns: int, marker_id: int, action: int, kind: int = 0, **fields: Any) -> dict[str, Any]:
    """A ``visualization_msgs/msg/Marker`` with every field (defaults for the unused ones)."""
    out = {
        "header": _header(ns),
        "ns": "obstacles",
        "id": marker_id,
        "type": kind,
        "action": action,
        "pose": _pose(0.0, 0.0, 0.0),
        "scale": {"x": 0.0, "y": 0.0, "z": 0.0},
        "color": {"r": 0.0, "g": 0.0, "b": 0.0, "a": 0.0},
        "lifetime": {"sec": 0, "nanosec": 0},
        "frame_locked": False,
        "points": [],
        "colors": [],
        "texture_resource": "",
        "texture": {"header": _header(ns), "format": "", "data": b""},
        "uv_coordinates": [],
        "text": "",
        "mesh_resource": "",
        "mesh_file": {"filename": "", "data": b""},
        "mesh_use_embedded_materials": False,
    }
    out.update(fields)
    return out


def _obstacle_markers(grid: Grid, occupied: np.ndarray, ns: int) -> dict[str, Any]:
    """DELETEALL, then the covered cells as one CUBE_LIST in the grid's own frame (the marker's
    pose is the map origin, so the cubes turn with a turned map)."""
    markers = [_marker(ns, 0, MARKER["DELETEALL"])]
    ys, xs = np.nonzero(occupied)
    if xs.size:
        res = float(grid.resolution or 1.0)
        ox, oy, yaw = grid.origin or (0.0, 0.0, 0.0)
        points = [
            {"x": (x + 0.5) * res, "y": (grid.height - 1 - y + 0.5) * res, "z": res / 2}
            for x, y in zip(xs.tolist(), ys.tolist(), strict=True)
        ]
        markers.append(
            _marker(
                ns,
                1,
                MARKER["ADD"],
                MARKER["CUBE_LIST"],
                pose=_pose(ox, oy, yaw),
                scale={"x": res, "y": res, "z": res},
                color=dict(_OBSTACLE_RGBA),
                points=points,
            )
        )
    return {"markers": markers}


def obstacle_layouts(schedule: ObstacleSchedule, result: PlanResult) -> list[np.ndarray]:
    """The cells the obstacles cover at each pose of ``result`` (``bool (H, W)`` per pose),
    replayed from ``schedule`` with the robot's cells (see the module docstring)."""
    poses = result.poses
    if not poses or tuple(poses[0][:2]) != schedule.start:
        raise ArgumentError("export: the run's first pose is not the schedule's start; was it run on it?")
    world = schedule.world()
    layouts = [world.occupied.copy()]
    crashed = result.reason.startswith("collision")
    for i, (x, y, _h) in enumerate(poses[1:], start=1):
        if crashed and i == len(poses) - 1:
            layouts.append(layouts[-1])
            break
        world.step((int(x), int(y)))
        layouts.append(world.occupied.copy())
    return layouts


def export_mcap(
    result: PlanResult,
    grid: Grid,
    path: str | os.PathLike[str],
    *,
    start_heading: int = 0,
    schedule: ObstacleSchedule | None = None,
    step_seconds: float = STEP_SECONDS,
    force: bool = False,
) -> Path:
    """Write ``result`` on ``grid`` (and, for a run among moving obstacles, its ``schedule``)
    as an MCAP bag at ``path`` (atomically; an existing file only with ``force``). See the module
    docstring for the topics and stamps. Returns the path."""
    from mcap_ros2.writer import Writer

    if not result.path:
        raise ArgumentError(f"--export: the plan failed ({result.reason}); there is no path to export")
    if not (math.isfinite(step_seconds) and step_seconds > 0):
        raise ArgumentError(f"export: step_seconds {step_seconds} must be a positive number")
    if schedule is not None and schedule.map_digest != grid.digest():
        raise ArgumentError("export: the obstacle schedule is on another map than the run's")
    mgrid, _ = metric_grid(grid)
    step_ns = round(step_seconds * 1e9)
    poses = path_poses(result, start_heading)
    buf = io.BytesIO()
    writer = Writer(buf)
    used = [t for t in TOPICS if t != "/obstacles" or schedule is not None]
    schemas = {t: writer.register_msgdef(TOPICS[t], msgdef(TOPICS[t])) for t in used}
    writer.write_message(
        "/map", schemas["/map"], occupancy_grid_message(mgrid, START_NS, FRAME), log_time=START_NS
    )
    plan = [_stamped(mgrid, p, START_NS) for p in travel_poses(result.path, start_heading)]
    writer.write_message(
        "/plan", schemas["/plan"], {"header": _header(START_NS), "poses": plan}, log_time=START_NS
    )
    layouts = obstacle_layouts(schedule, result) if schedule is not None else None
    for i, pose in enumerate(poses):
        ns = START_NS + i * step_ns
        writer.write_message("/robot/pose", schemas["/robot/pose"], _stamped(mgrid, pose, ns), log_time=ns)
        if layouts is not None:
            markers = _obstacle_markers(mgrid, layouts[min(i, len(layouts) - 1)], ns)
            writer.write_message("/obstacles", schemas["/obstacles"], markers, log_time=ns)
    writer.finish()
    return atomic_write_bytes(path, buf.getvalue(), force=force)
