"""A picture of what an exported bag holds, drawn from the bag itself.

:func:`plot_bag` decodes the bag with the mcap libraries' ROS 2 decoder (``mcap_ros2``, not
qnav's own reader) and draws, in metres in the map frame: ``/map`` (free white, blocked black,
unknown grey), ``/plan`` (a line), ``/robot/pose`` (the trajectory, an arrow every few poses)
and, when the bag has ``/obstacles``, every cell an obstacle covered during the run (faint) and
the obstacles and the robot at one step (solid). It is what a 3D panel in Foxglove shows from
above, drawn with matplotlib: not a Foxglove screenshot. Needs the ``ros`` extra.
"""

from __future__ import annotations

import math
import os
from collections import defaultdict
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from qnav.errors import ArgumentError
from qnav.plot.figure import finish, legend, new_figure

__all__ = ["plot_bag"]


def _decode(path: str | os.PathLike[str]) -> dict[str, list[Any]]:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    out: dict[str, list[Any]] = defaultdict(list)
    with open(path, "rb") as fh:
        for item in make_reader(fh, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            out[item.channel.topic].append(item.decoded_message)
    return out


def _yaw(q: Any) -> float:
    return 2 * math.atan2(q.z, q.w)


def plot_bag(path: str | os.PathLike[str], *, step: int | None = None, title: str | None = None) -> Figure:
    """A figure of the bag at ``path`` (see the module docstring); ``step`` is the pose whose
    obstacles are drawn solid (default: the middle one). The map's origin yaw must be 0."""
    topics = _decode(path)
    if "/map" not in topics or "/robot/pose" not in topics:
        raise ArgumentError(f"{path}: not a qnav run bag (it lacks /map or /robot/pose)")
    grid = topics["/map"][-1]
    info = grid.info
    if abs(_yaw(info.origin.orientation)) > 1e-9:
        raise ArgumentError(f"{path}: plot_bag draws maps whose origin yaw is 0")
    res, ox, oy = info.resolution, info.origin.position.x, info.origin.position.y
    values = np.asarray(grid.data, dtype=np.int8).reshape(info.height, info.width)
    shade = np.where(values < 0, 0.75, np.where(values >= 50, 0.0, 1.0))
    extent = (ox, ox + info.width * res, oy, oy + info.height * res)

    fig = new_figure((7.0, max(3.0, 7.0 * info.height / info.width)))
    ax = fig.subplots()
    ax.imshow(shade, cmap="gray", vmin=0, vmax=1, origin="lower", extent=extent, interpolation="nearest")
    poses = [p.pose for p in topics["/robot/pose"]]
    xs = np.array([p.position.x for p in poses])
    ys = np.array([p.position.y for p in poses])
    at = len(poses) // 2 if step is None else min(max(step, 0), len(poses) - 1)
    arrays = topics.get("/obstacles")
    if arrays:
        seen = [(m, p) for a in arrays for m in a.markers[1:] for p in m.points]
        if seen:
            ax.scatter(*_world(seen), s=9, marker="s", color="tab:orange", alpha=0.15, lw=0,
                       label="obstacle cells over the run")  # fmt: skip
        now = [(m, p) for m in arrays[at].markers[1:] for p in m.points]
        if now:
            ax.scatter(
                *_world(now), s=16, marker="s", color="tab:red", lw=0, label=f"/obstacles at step {at}"
            )
    if "/plan" in topics:
        plan = topics["/plan"][-1].poses
        ax.plot([p.pose.position.x for p in plan], [p.pose.position.y for p in plan], color="tab:blue",
                lw=2.5, alpha=0.6, label=f"/plan ({len(plan)} poses)")  # fmt: skip
    ax.plot(xs, ys, color="tab:green", lw=0.8, ls="--", label=f"/robot/pose ({len(poses)} stamps)")
    every = max(1, len(poses) // 25)
    yaws = np.array([_yaw(p.orientation) for p in poses])
    ax.quiver(xs[::every], ys[::every], np.cos(yaws[::every]), np.sin(yaws[::every]), color="tab:green",
              angles="xy", scale=60, width=0.0025, headwidth=4)  # fmt: skip
    ax.plot([xs[at]], [ys[at]], "o", color="tab:green", ms=6)
    known = np.argwhere(values >= 0)  # the view: the known part of the map, with a margin
    if known.size:
        (r0, c0), (r1, c1) = known.min(axis=0), known.max(axis=0)
        pad = 0.05 * max(r1 - r0, c1 - c0) * res + res
        ax.set_xlim(ox + c0 * res - pad, ox + (c1 + 1) * res + pad)
        ax.set_ylim(oy + r0 * res - pad, oy + (r1 + 1) * res + pad)
    ax.set_xlabel("x (m, frame map)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    ax.set_title(title or f"decoded from {os.path.basename(path)}")
    legend(ax, loc="lower right", fontsize=8)
    return finish(fig)


def _world(items: list[tuple[Any, Any]]) -> tuple[np.ndarray, np.ndarray]:
    """Marker points (in the marker's pose frame) in the map frame."""
    xs, ys = [], []
    for m, p in items:
        yaw = _yaw(m.pose.orientation)
        c, s = math.cos(yaw), math.sin(yaw)
        xs.append(m.pose.position.x + c * p.x - s * p.y)
        ys.append(m.pose.position.y + s * p.x + c * p.y)
    return np.asarray(xs), np.asarray(ys)
