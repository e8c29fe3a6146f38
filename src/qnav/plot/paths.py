"""Several planners' runs side by side (the paper's Figs. 2 and 3 as one figure), and a GIF of one run."""

from __future__ import annotations

import io
import os
from collections.abc import Mapping
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from PIL import Image

from qnav.fileio import atomic_write_bytes
from qnav.planners.result import PlanResult
from qnav.plot.figure import new_figure
from qnav.plot.maps import draw_map
from qnav.world.grid import Cell, Grid


def plot_side_by_side(grid: Grid, results: Mapping[str, PlanResult], start: Cell, goal: Cell) -> Figure:
    """One panel per planner with its path, length, turns and outcome in the title."""
    n = len(results)
    fig = new_figure((3.6 * n, 3.9))
    axes = fig.subplots(1, n, squeeze=False)
    for ax, (name, r) in zip(axes[0], results.items(), strict=True):
        draw_map(ax, grid, start=start, goal=goal, paths={name: r.cells})
        verdict = (
            f"length {r.length:.2f}, {r.turns} turns" if r.success else f"FAILED: {r.reason.split(':')[0]}"
        )
        ax.set_title(f"{name}: {verdict}", fontsize=9)
        legend = ax.get_legend()
        if legend is not None:
            legend.remove()
    fig.tight_layout()
    return fig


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
    (blue) and the goal (green). Written atomically."""
    from qnav.robot.headings import HEADING_DX, HEADING_DY

    base = np.where(grid.free[..., None], 255, 30).astype(np.uint8).repeat(3, axis=2)
    base[goal[1], goal[0]] = (40, 200, 60)
    frames = []
    trail: list[tuple[int, int]] = []
    poses = result.poses or [(c[0], c[1], 0) for c in result.cells]
    for x, y, h in poses:
        trail.append((x, y))
        img = base.copy()
        for tx, ty in trail[:-1]:
            img[ty, tx] = (150, 190, 255)
        img[y, x] = (230, 40, 40)
        big = img.repeat(scale, axis=0).repeat(scale, axis=1)
        # A heading tick from the robot's centre toward the cell it faces.
        cx, cy = x * scale + scale // 2, y * scale + scale // 2
        for t in range(scale // 2):
            px, py = cx + HEADING_DX[h] * t, cy + HEADING_DY[h] * t
            if 0 <= py < big.shape[0] and 0 <= px < big.shape[1]:
                big[py, px] = (0, 0, 0)
        frames.append(Image.fromarray(big))
    buf = io.BytesIO()
    frames[0].save(buf, format="GIF", save_all=True, append_images=frames[1:], duration=frame_ms, loop=0)
    return atomic_write_bytes(path, buf.getvalue(), force=force)
