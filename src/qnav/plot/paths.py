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
from qnav.plot.map_drawing import draw_map, length_text
from qnav.plot.palette import GOAL_COLOUR, START_COLOUR, colour_of, rgb255
from qnav.world.grid import Cell, Grid


def plot_side_by_side(grid: Grid, results: Mapping[str, PlanResult], start: Cell, goal: Cell) -> Figure:
    """One panel per planner with its path, length, turns and outcome in the title."""
    n = len(results)
    fig = new_figure((3.6 * n, 3.9))
    axes = fig.subplots(1, n, squeeze=False)
    for ax, (name, r) in zip(axes[0], results.items(), strict=True):
        draw_map(ax, grid, start=start, goal=goal, paths={name: r.path})
        verdict = (
            f"length {length_text(r.length, grid)}, {r.turns} turns"
            if r.success
            else f"FAILED: {r.reason.split(':')[0]}"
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
#: Frame colours by palette index: free, wall, goal, trail, robot, heading tick (and text),
#: start. Goal and start are every map picture's (:mod:`qnav.plot.palette`); the robot is its
#: planner's colour and the trail a light shade of it (:func:`gif_palette`).
FREE, WALL, GOAL, TRAIL, ROBOT, TICK, START = range(7)
#: Pixels of the title strip above a frame and of the legend strip below it.
TITLE_PX, LEGEND_PX = 16, 16
#: The narrowest frame: room for the title and legend (a small map's frame is widened).
MIN_FRAME_WIDTH = 280


def gif_palette(planner: str) -> list[tuple[int, int, int]]:
    """The GIF's colours, by the indices above, for a run of ``planner``."""
    robot = rgb255(colour_of(planner))
    trail = tuple(round(255 - 0.45 * (255 - c)) for c in robot)
    return [
        (255, 255, 255),
        (30, 30, 30),
        rgb255(GOAL_COLOUR),
        trail,  # type: ignore[list-item]
        robot,
        (0, 0, 0),
        rgb255(START_COLOUR),
    ]
#: Cells of margin round the run's region when a map is cropped.
CROP_MARGIN = 3


def frame_window(
    shape: tuple[int, int], cells: list[tuple[int, int]], scale: int, limit: int = MAX_FRAME_PIXELS
) -> tuple[slice, slice, int, int]:
    """Where a GIF of a run over ``cells`` looks on a map of ``shape`` (H, W): rows and columns
    of the window (the whole map if it fits ``limit`` pixels at ``scale``, else the cells'
    bounding box with a margin), the stride ``k`` (cells per pixel, 1 unless the window is
    still longer than ``limit``) and the pixels per shown cell."""
    h, w = shape
    if max(h, w) * scale <= limit:
        return slice(0, h), slice(0, w), 1, scale
    xs = [c[0] for c in cells]
    ys = [c[1] for c in cells]
    x0, x1 = max(0, min(xs) - CROP_MARGIN), min(w, max(xs) + CROP_MARGIN + 1)
    y0, y1 = max(0, min(ys) - CROP_MARGIN), min(h, max(ys) + CROP_MARGIN + 1)
    side = max(x1 - x0, y1 - y0)
    k = -(-side // limit)
    return slice(y0, y1), slice(x0, x1), k, max(1, min(scale, limit // -(-side // k)))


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
    title: str | None = None,
    start: Cell | None = None,
) -> Path:
    """An animated GIF of ``result``'s poses: the robot (its planner's colour, with a heading
    tick), its trail (a light shade of that colour), the start and the goal (the colours of every
    map picture), ``scale`` pixels a cell, under a title (``title``, default ``PLANNER on MAP``,
    with the step) and over a legend. Its size is bounded whatever the map:
    a frame's long side stays near :data:`MAX_FRAME_PIXELS` (:func:`frame_window`: the scale
    lowered, the map cropped to the run, then subsampled) and the frames within
    :data:`MAX_GIF_FRAMES` and :data:`MAX_GIF_PIXELS` (:func:`frame_poses`). Written atomically."""
    from qnav.robot.headings import HEADING_DX, HEADING_DY

    if isinstance(scale, bool) or not isinstance(scale, int) or not 1 <= scale <= 256:
        raise ArgumentError(f"scale {scale!r} must be an integer in 1..256")
    poses = result.poses or [(c[0], c[1], 0) for c in result.path]
    if not poses:
        raise ArgumentError("animate_run: the run has no poses to draw")
    cells = [(int(p[0]), int(p[1])) for p in poses] + [goal]
    rows, cols, k, s = frame_window(grid.shape, cells, scale, MAX_FRAME_PIXELS - TITLE_PX - LEGEND_PX)
    y0, x0 = rows.start, cols.start
    base = np.where(grid.free[rows, cols][::k, ::k], FREE, WALL).astype(np.uint8)
    hh, ww = base.shape

    def at(x: int, y: int) -> tuple[int, int] | None:
        """The shown cell (column, row) of map cell (x, y), or None outside the window."""
        cx, cy = (x - x0) // k, (y - y0) // k
        return (cx, cy) if 0 <= cx < ww and 0 <= cy < hh and x >= x0 and y >= y0 else None

    first = start if start is not None else (int(poses[0][0]), int(poses[0][1]))
    for cell, mark in ((first, START), (goal, GOAL)):
        shown_at = at(*cell)
        if shown_at is not None:
            base[shown_at[1], shown_at[0]] = mark
    palette = [v for colour in gif_palette(result.planner) for v in colour]
    head = title or f"{result.planner} on {grid.name}"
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
        img[trail & (base == FREE)] = TRAIL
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
        frame = _framed(big, f"{head}  step {i}/{len(poses) - 1}")
        frame.putpalette(palette)
        frames.append(frame)
    buf = io.BytesIO()
    frames[0].save(buf, format="GIF", save_all=True, append_images=frames[1:], duration=frame_ms, loop=0)
    return atomic_write_bytes(path, buf.getvalue(), force=force)


def _framed(cells: np.ndarray, title: str) -> Image.Image:
    """The frame ``cells`` (palette indices) under a title strip and over a legend strip."""
    from PIL import ImageDraw

    h, w = cells.shape
    width = max(w, MIN_FRAME_WIDTH)
    out = np.full((TITLE_PX + h + LEGEND_PX, width), FREE, dtype=np.uint8)
    out[TITLE_PX : TITLE_PX + h, (width - w) // 2 : (width - w) // 2 + w] = cells
    frame = Image.frombytes("P", (width, out.shape[0]), np.ascontiguousarray(out).tobytes())
    draw = ImageDraw.Draw(frame)
    draw.text((3, 2), title, fill=TICK)
    x, y = 3, TITLE_PX + h + 3
    for mark, label in ((START, "start"), (GOAL, "goal"), (ROBOT, "robot"), (TRAIL, "trail")):
        draw.rectangle((x, y, x + 9, y + 9), fill=mark, outline=TICK)
        draw.text((x + 13, y), label, fill=TICK)
        x += 13 + int(draw.textlength(label)) + 12
    return frame
