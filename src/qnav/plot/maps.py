"""Draw a grid with its start, goal and any number of paths."""

from __future__ import annotations

import io
import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only: qnav never needs a screen
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from qnav.fileio import atomic_write_bytes
from qnav.world.grid import Cell, Grid

PATH_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown")


def draw_map(
    ax: Axes,
    grid: Grid,
    *,
    start: Cell | None = None,
    goal: Cell | None = None,
    paths: Mapping[str, Sequence[Cell]] | None = None,
    title: str | None = None,
) -> None:
    """Draw ``grid`` on ``ax``: free cells white, blocked black, unknown grey; cell centres at
    integer coordinates with row 0 at the top, as in MovingAI."""
    image = np.where(grid.free, 1.0, 0.0)
    if grid.unknown is not None:
        image = np.where(grid.unknown & ~grid.free, 0.6, image)
    ax.imshow(image, cmap="gray", vmin=0.0, vmax=1.0, interpolation="nearest", origin="upper")
    for i, (label, cells) in enumerate((paths or {}).items()):
        if len(cells) == 0:
            continue
        xy = np.asarray(cells, dtype=float)
        ax.plot(
            xy[:, 0],
            xy[:, 1],
            "-",
            color=PATH_COLOURS[i % len(PATH_COLOURS)],
            linewidth=2 if grid.width <= 100 else 1,
            label=label,
        )
    start = start or grid.start
    goal = goal or grid.goal
    if start is not None:
        ax.plot(*start, "o", color="limegreen", markeredgecolor="black", markersize=8, label="start")
    if goal is not None:
        ax.plot(*goal, "*", color="gold", markeredgecolor="black", markersize=12, label="goal")
    if paths or start is not None or goal is not None:
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, framealpha=0.8)
    ax.set_title(title or f"{grid.name} ({grid.width}x{grid.height})", fontsize=9)
    ax.set_xlabel("x (column)")
    ax.set_ylabel("y (row)")


def plot_map(
    grid: Grid,
    *,
    start: Cell | None = None,
    goal: Cell | None = None,
    paths: Mapping[str, Sequence[Cell]] | None = None,
    title: str | None = None,
) -> Figure:
    """A new figure of ``grid`` with ``paths``; see :func:`draw_map`."""
    side = 6.0 if max(grid.shape) > 64 else 5.0
    aspect = grid.height / grid.width
    fig, ax = plt.subplots(figsize=(side, max(2.5, side * aspect)))
    draw_map(ax, grid, start=start, goal=goal, paths=paths, title=title)
    fig.tight_layout()
    return fig


def save_figure(fig: Figure, path: str | os.PathLike[str], *, force: bool = False, dpi: int = 120) -> Path:
    """Save ``fig`` as PNG (atomically; refuses to overwrite unless ``force``) and close it."""
    buf = io.BytesIO()
    try:
        fig.savefig(buf, format="png", dpi=dpi)
    finally:
        plt.close(fig)
    return atomic_write_bytes(path, buf.getvalue(), force=force)
