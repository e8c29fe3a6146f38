"""Robot-ready paths: a plan written as CSV, JSON, a ``nav_msgs/Path``-shaped YAML, or a whole
run as a ROS 2 bag in MCAP (:mod:`qnav.planners.mcap_export`).

For a map with a metric frame (ROS maps) every pose is in metres and radians in the map frame:
the cell centre through :meth:`~qnav.world.Grid.cell_to_world` (resolution, lower-left origin and
origin yaw honoured) and the heading as a yaw, counter-clockwise from the map's x axis. For other
maps the poses are in cells (``x`` column, ``y`` row) with the heading in degrees. Learned
planners export every pose they drove through, turns in place included; a search planner's path
gets the heading of travel at each cell.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from pathlib import Path
from typing import TYPE_CHECKING

import yaml

from qnav.errors import ArgumentError
from qnav.fileio.writing import atomic_write_bytes
from qnav.planners.poses import path_poses, travel_poses
from qnav.planners.result import PlanResult
from qnav.world.grid import Grid

if TYPE_CHECKING:
    from qnav.world.obstacle_schedule import ObstacleSchedule

__all__ = ["FORMATS", "NAMES", "export_path", "export_rows", "load_exported", "path_poses", "travel_poses"]

FORMATS = {".csv": "csv", ".json": "json", ".yaml": "yaml", ".yml": "yaml", ".mcap": "mcap"}
#: What ``--export`` takes, for its messages.
NAMES = ".csv, .json, .yaml or .mcap"


def export_rows(result: PlanResult, grid: Grid, start_heading: int = 0) -> tuple[str, list[dict[str, float]]]:
    """``(frame, rows)``: frame ``"map"`` (metres, radians) for maps with a metric frame, else
    ``"cells"``; one row per pose."""
    rows = []
    metric = grid.resolution is not None
    origin_yaw = grid.origin[2] if grid.origin is not None else 0.0
    for x, y, h in path_poses(result, start_heading):
        if metric:
            wx, wy = grid.cell_to_world((x, y))
            yaw = math.remainder(math.radians(45.0 * h) + origin_yaw, 2 * math.pi)
            rows.append({"x": wx, "y": wy, "yaw": yaw})
        else:
            rows.append({"x": x, "y": y, "heading_deg": 45 * h})
    return ("map" if metric else "cells"), rows


def export_path(
    result: PlanResult,
    grid: Grid,
    path: str | os.PathLike[str],
    *,
    start_heading: int = 0,
    force: bool = False,
    schedule: ObstacleSchedule | None = None,
) -> Path:
    """Write ``result``'s poses to ``path``; the format follows its suffix (.csv, .json, .yaml,
    .mcap). ``schedule``: the moving obstacles of the run, which only an MCAP bag records."""
    p = Path(path)
    fmt = FORMATS.get(p.suffix.lower())
    if fmt is None:
        raise ArgumentError(f"--export: {p}: give a name ending in {NAMES}")
    if not result.success and not result.path:
        raise ArgumentError(f"--export: the plan failed ({result.reason}); there is no path to export")
    if fmt == "mcap":
        from qnav.planners.mcap_export import export_mcap

        return export_mcap(result, grid, p, start_heading=start_heading, schedule=schedule, force=force)
    frame, rows = export_rows(result, grid, start_heading)
    if fmt == "csv":
        buf = io.StringIO()
        writer = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
        data = buf.getvalue()
    elif fmt == "json":
        data = (
            json.dumps(
                {
                    "frame": frame,
                    "map": grid.name,
                    "planner": result.planner,
                    "success": result.success,
                    "poses": rows,
                },
                indent=2,
            )
            + "\n"
        )
    else:
        data = yaml.safe_dump(_nav_path(frame, rows), sort_keys=False)
    return atomic_write_bytes(p, data.encode(), force=force)


def _nav_path(frame: str, rows: list[dict[str, float]]) -> dict[str, object]:
    """A ``nav_msgs/Path`` as plain data: a header and stamped poses with quaternions."""
    poses = []
    for r in rows:
        yaw = r["yaw"] if "yaw" in r else math.radians(r["heading_deg"])
        poses.append(
            {
                "header": {"frame_id": frame},
                "pose": {
                    "position": {"x": float(r["x"]), "y": float(r["y"]), "z": 0.0},
                    "orientation": {"x": 0.0, "y": 0.0, "z": math.sin(yaw / 2), "w": math.cos(yaw / 2)},
                },
            }
        )
    return {"header": {"frame_id": frame}, "poses": poses}


def load_exported(path: str | os.PathLike[str]) -> tuple[str, list[tuple[float, float]]]:
    """``(frame, positions)`` of a file written by :func:`export_path` (for checks and tests)."""
    p = Path(path)
    fmt = FORMATS.get(p.suffix.lower())
    text = p.read_text()
    if fmt == "csv":
        rows = list(csv.DictReader(io.StringIO(text)))
        frame = "map" if "yaw" in rows[0] else "cells"
        return frame, [(float(r["x"]), float(r["y"])) for r in rows]
    if fmt == "json":
        data = json.loads(text)
        return data["frame"], [(float(r["x"]), float(r["y"])) for r in data["poses"]]
    data = yaml.safe_load(text)
    return data["header"]["frame_id"], [
        (float(q["pose"]["position"]["x"]), float(q["pose"]["position"]["y"])) for q in data["poses"]
    ]
