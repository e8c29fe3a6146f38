"""Draw a grid with its start, goal and any number of paths (saving a figure:
:func:`qnav.plot.figure.save_figure`)."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, Locator, MaxNLocator

from qnav.plot.figure import finish, legend, new_figure
from qnav.plot.palette import GOAL_COLOUR, START_COLOUR, colour_of
from qnav.world.grid import Cell, Grid

__all__ = ["draw_map", "length_text", "metric_ticks", "plot_map"]

#: A map longer than this many cells is drawn subsampled (every ``k``-th cell): a figure has
#: about a thousand pixels across, and the full image of a huge map would take gigabytes.
MAX_IMAGE_CELLS = 2048



def length_text(length: float, grid: Grid, digits: int = 2) -> str:
    """A length for a title, in the units of the map's axes: metres on a map with a resolution
    (whose axes are metres), else cells."""
    if grid.resolution is None:
        return f"{length:.{digits}f} cells"
    return f"{length * grid.resolution:.{digits}f} m"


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
    integer coordinates with row 0 at the top, as in MovingAI. A map longer than
    :data:`MAX_IMAGE_CELLS` is shown subsampled, on the same coordinates. The axes are labelled
    in cells, or in metres of the map frame when the map has a resolution (:func:`metric_ticks`;
    the data stay cells, so paths are drawn in cells either way)."""
    k = -(-max(grid.shape) // MAX_IMAGE_CELLS)
    free = grid.free[::k, ::k]
    image = np.where(free, np.float32(1.0), np.float32(0.0))
    if grid.unknown is not None:
        image = np.where(grid.unknown[::k, ::k] & ~free, np.float32(0.6), image)
    # The extent keeps cell centres at integers when the image is subsampled (k > 1).
    extent = None if k == 1 else (-0.5, grid.width - 0.5, grid.height - 0.5, -0.5)
    ax.imshow(image, cmap="gray", vmin=0.0, vmax=1.0, interpolation="nearest", origin="upper", extent=extent)
    for label, cells in (paths or {}).items():
        if len(cells) == 0:
            continue
        xy = np.asarray(cells, dtype=float)
        ax.plot(
            xy[:, 0],
            xy[:, 1],
            "-",
            color=colour_of(label),
            linewidth=2 if grid.width <= 100 else 1,
            label=label,
        )
    start = start or grid.start
    goal = goal or grid.goal
    if start is not None:
        ax.plot(*start, "o", color=START_COLOUR, markeredgecolor="black", markersize=8, label="start")
    if goal is not None:
        ax.plot(*goal, "*", color=GOAL_COLOUR, markeredgecolor="black", markersize=12, label="goal")
    if paths or start is not None or goal is not None:
        legend(ax, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, framealpha=0.8)
    ax.set_title(title or f"{grid.name} ({grid.width}x{grid.height}{_size_m(grid)})", fontsize=9)
    if grid.resolution is None:
        ax.set_xlabel("x (column)")
        ax.set_ylabel("y (row)")
    else:
        metric_ticks(ax, grid)


def _size_m(grid: Grid) -> str:
    """``", 30.2x15.35 m"`` for a map with a resolution, else ``""``."""
    if grid.resolution is None:
        return ""
    return f" cells, {grid.width * grid.resolution:g}x{grid.height * grid.resolution:g} m"


def metric_ticks(ax: Axes, grid: Grid, ticks: int = 6) -> None:
    """Label ``ax``'s axes in metres of ``grid``'s map frame, the data staying in cells.

    Ticks go at round metre values of whatever part of the map is in view (a zoomed panel gets
    its own): column ``c``'s centre is ``ox + (c + 0.5) * res`` metres and row ``r``'s is
    ``oy + (height - 1 - r + 0.5) * res`` (rows grow downward, metres upward), as in
    :meth:`Grid.cell_to_world`. A map frame turned against the grid (a non-zero origin yaw)
    has no axis along the image's; its ticks are then metres from the origin along the grid's
    own axes, and the axis labels say so."""
    res = float(grid.resolution or 1.0)
    ox, oy, yaw = grid.origin if grid.origin is not None else (0.0, 0.0, 0.0)
    if yaw:
        ox = oy = 0.0
    top = grid.height - 0.5
    axes = (
        (ax.xaxis, lambda c: ox + (c + 0.5) * res, lambda m: (m - ox) / res - 0.5),
        (ax.yaxis, lambda r: oy + (top - r) * res, lambda m: top - (m - oy) / res),
    )
    for axis, to_m, from_m in axes:
        axis.set_major_locator(_MetreLocator(to_m, from_m, ticks))
        axis.set_major_formatter(FuncFormatter(lambda v, _pos, f=to_m: f"{round(f(v), 9):g}"))
    if yaw:
        ax.set_xlabel(f"m along the grid's columns (map frame turned {yaw:g} rad)")
        ax.set_ylabel("m along the grid's rows, upward")
    else:
        ax.set_xlabel(f"x (m, {res:g} m cells)")
        ax.set_ylabel("y (m)")


class _MetreLocator(Locator):
    """Ticks at round metre values in view, placed in cell coordinates."""

    def __init__(self, to_m: Callable[[float], float], from_m: Callable[[float], float], n: int) -> None:
        self.to_m, self.from_m, self.n = to_m, from_m, n

    def __call__(self) -> list[float]:
        lo, hi = self.axis.get_view_interval()
        return self.tick_values(lo, hi)

    def tick_values(self, vmin: float, vmax: float) -> list[float]:
        a, b = sorted((self.to_m(vmin), self.to_m(vmax)))
        return [self.from_m(m) for m in MaxNLocator(self.n).tick_values(a, b) if a <= m <= b]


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
    fig = new_figure((side, max(2.5, side * aspect)))
    ax = fig.subplots()
    draw_map(ax, grid, start=start, goal=goal, paths=paths, title=title)
    finish(fig)
    return fig
