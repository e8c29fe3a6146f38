"""Several planners' runs side by side (the paper's Figs. 2 and 3 as one figure), and a GIF of one run."""

from __future__ import annotations

import io
import os
from collections.abc import Mapping
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from PIL import Image

from qnav.errors import ArgumentError
from qnav.fileio.writing import atomic_write_bytes
from qnav.planners.result import PlanResult
from qnav.plot.figure import finish, new_figure
from qnav.plot.map_drawing import draw_map
from qnav.world.grid import Cell, Grid


def plot_side_by_side(grid: Grid, results: Mapping[str, PlanResult], start: Cell, goal: Cell) -> Figure:
    """One panel per planner with its path, length, turns and outcome in the title."""
    n = len(results)
    fig = new_figure((3.6 * n, 3.9))
    axes = fig.subplots(1, n, squeeze=False)
    for ax, (name, r) in zip(axes[0], results.items(), strict=True):
        draw_map(ax, grid, start=start, goal=goal, paths={name: r.path})
        verdict = (
            f"length {r.length:.2f}, {r.turns} turns" if r.success else f"FAILED: {r.reason.split(':')[0]}"
        )
        ax.set_title(f"{name}: {verdict}", fontsize=9)
        legend = ax.get_legend()
        if legend is not None:
            legend.remove()
    finish(fig)
    return fig


#: A GIF frame's long side is kept near this many pixels (the scale lowered, the map cropped to
#: the run's region, then subsampled if still longer).
MAX_FRAME_PIXELS = 1024
#: At most this many frames (evenly spaced poses, the last always shown), and at most this many
#: pixels over all frames (one byte each: frames are palette images), so memory stays bounded.
MAX_GIF_FRAMES = 600
MAX_GIF_PIXELS = 256 * 1024 * 1024
#: Frame colours, by palette index: free, wall, goal, trail, robot, heading tick.
PALETTE = ((255, 255, 255), (30, 30, 30), (40, 200, 60), (150, 190, 255), (230, 40, 40), (0, 0, 0))
FREE, WALL, GOAL, TRAIL, ROBOT, TICK = range(len(PALETTE))
#: Cells of margin round the run's region when a map is cropped.
CROP_MARGIN = 3


def frame_window(
    shape: tuple[int, int], cells: list[tuple[int, int]], scale: int
) -> tuple[slice, slice, int, int]:
    """Where a GIF of a run over ``cells`` looks on a map of ``shape`` (H, W): rows and columns
    of the window (the whole map if it fits :data:`MAX_FRAME_PIXELS` at ``scale``, else the
    cells' bounding box with a margin), the stride ``k`` (cells per pixel, 1 unless the window
    is still longer than the cap) and the pixels per shown cell."""
    h, w = shape
    if max(h, w) * scale <= MAX_FRAME_PIXELS:
        return slice(0, h), slice(0, w), 1, scale
    xs = [c[0] for c in cells]
    ys = [c[1] for c in cells]
    x0, x1 = max(0, min(xs) - CROP_MARGIN), min(w, max(xs) + CROP_MARGIN + 1)
    y0, y1 = max(0, min(ys) - CROP_MARGIN), min(h, max(ys) + CROP_MARGIN + 1)
    side = max(x1 - x0, y1 - y0)
    k = -(-side // MAX_FRAME_PIXELS)
    return slice(y0, y1), slice(x0, x1), k, max(1, min(scale, MAX_FRAME_PIXELS // -(-side // k)))


def frame_poses(n: int, pixels: int) -> list[int]:
    """Which of ``n`` poses get a frame: all, unless that exceeds :data:`MAX_GIF_FRAMES` or
    :data:`MAX_GIF_PIXELS` at ``pixels`` a frame; then evenly spaced ones, first and last kept."""
    most = max(2, min(MAX_GIF_FRAMES, MAX_GIF_PIXELS // max(1, pixels)))
    if n <= most:
        return list(range(n))
    return sorted({round(i * (n - 1) / (most - 1)) for i in range(most)})


def animate_run(
    grid: Grid,
    result: PlanResult,
    goal: Cell,
    path: str | os.PathLike[str],
    *,
    scale: int = 16,
    frame_ms: int = 120,
    force: bool = False,
) -> Path:
    """An animated GIF of ``result``'s poses: the robot (red, with a heading tick), its trail
    (blue) and the goal (green), ``scale`` pixels a cell. Its size is bounded whatever the map:
    a frame's long side stays near :data:`MAX_FRAME_PIXELS` (:func:`frame_window`: the scale
    lowered, the map cropped to the run, then subsampled) and the frames within
    :data:`MAX_GIF_FRAMES` and :data:`MAX_GIF_PIXELS` (:func:`frame_poses`). Written atomically."""
    from qnav.robot.headings import HEADING_DX, HEADING_DY

    if isinstance(scale, bool) or not isinstance(scale, int) or not 1 <= scale <= 256:
        raise ArgumentError(f"scale {scale!r} must be an integer in 1..256")
    poses = result.poses or [(c[0], c[1], 0) for c in result.path]
    if not poses:
        raise ArgumentError("animate_run: the run has no poses to draw")
    rows, cols, k, s = frame_window(grid.shape, [(int(p[0]), int(p[1])) for p in poses] + [goal], scale)
    y0, x0 = rows.start, cols.start
    base = np.where(grid.free[rows, cols][::k, ::k], FREE, WALL).astype(np.uint8)
    hh, ww = base.shape

    def at(x: int, y: int) -> tuple[int, int] | None:
        """The shown cell (column, row) of map cell (x, y), or None outside the window."""
        cx, cy = (x - x0) // k, (y - y0) // k
        return (cx, cy) if 0 <= cx < ww and 0 <= cy < hh and x >= x0 and y >= y0 else None

    g = at(*goal)
    if g is not None:
        base[g[1], g[0]] = GOAL
    palette = [v for colour in PALETTE for v in colour]
    frames = []
    trail = np.zeros_like(base, dtype=bool)
    shown = set(frame_poses(len(poses), hh * s * ww * s))
    for i, (x, y, h) in enumerate(poses):
        here = at(x, y)
        if i not in shown:
            if here is not None:
                trail[here[1], here[0]] = True
            continue
        img = base.copy()
        img[trail] = TRAIL
        if here is not None:
            img[here[1], here[0]] = ROBOT
        big = img.repeat(s, axis=0).repeat(s, axis=1)
        if here is not None:  # a heading tick from the robot's centre toward the cell it faces
            cx, cy = here[0] * s + s // 2, here[1] * s + s // 2
            for t in range(s // 2):
                px, py = cx + HEADING_DX[h] * t, cy + HEADING_DY[h] * t
                if 0 <= py < big.shape[0] and 0 <= px < big.shape[1]:
                    big[py, px] = TICK
            trail[here[1], here[0]] = True
        frame = Image.frombytes("P", (big.shape[1], big.shape[0]), np.ascontiguousarray(big).tobytes())
        frame.putpalette(palette)
        frames.append(frame)
    buf = io.BytesIO()
    frames[0].save(buf, format="GIF", save_all=True, append_images=frames[1:], duration=frame_ms, loop=0)
    return atomic_write_bytes(path, buf.getvalue(), force=force)
