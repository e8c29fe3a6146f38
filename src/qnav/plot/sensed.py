"""Planners on a map they learned as they drove (``known="sensed"``), side by side: each panel
the map, the cells that planner's window had shown by the end shaded in its colour, its path,
the start and the goal; the title gives the map and each length (metres on a map with a
resolution, else cells). The paths are what the robots drove; the shading is why they differ:
each went where what it had seen sent it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure

from qnav.planners.result import PlanResult
from qnav.plot.figure import finish, new_figure
from qnav.plot.map_drawing import draw_map
from qnav.plot.palette import colour_of
from qnav.robot.knowledge import UNSEEN, Knowledge
from qnav.robot.sensing import WINDOW_RADIUS
from qnav.world.grid import Cell, Grid

#: How strongly the sensed cells are tinted with the planner's colour.
SEEN_ALPHA = 0.35


def seen_cells(grid: Grid, cells: Sequence[Cell], radius: int = WINDOW_RADIUS) -> np.ndarray:
    """bool ``(H, W)``: the cells a window of ``radius`` showed at some cell of ``cells`` (a
    path, start first): what a robot sensing there had seen by the end."""
    knowledge = Knowledge.unseen(grid.shape, radius)
    for cell in dict.fromkeys(map(tuple, cells)):
        knowledge.sense(grid.free, cell)  # type: ignore[arg-type]
    return knowledge.known != UNSEEN


def length_text(length: float, grid: Grid) -> str:
    """A path length in metres on a map with a resolution, else in cells."""
    if grid.resolution is None:
        return f"{length:.1f} cells"
    return f"{length * grid.resolution:.2f} m"


def plot_sensed_paths(
    grid: Grid,
    results: Mapping[str, PlanResult],
    start: Cell,
    goal: Cell,
    *,
    radius: int = WINDOW_RADIUS,
) -> Figure:
    """One panel per planner (``results``: name -> its run): the map, the cells its window of
    ``radius`` had shown shaded in the planner's colour (one colour per planner, its path the
    same), start and goal; the figure's title names the map and each planner's length."""
    n = len(results)
    fig = new_figure((4.6 * n + 1.2, 4.6))
    axes = fig.subplots(1, n, squeeze=False)[0]
    lengths = []
    for i, (ax, (name, r)) in enumerate(zip(axes, results.items(), strict=True)):
        colour = colour_of(name)  # the planner's colour in every figure
        draw_map(ax, grid, start=start, goal=goal, paths={})
        seen = seen_cells(grid, r.path, radius)
        tint = np.zeros((*grid.shape, 4), dtype=np.float32)
        tint[seen] = to_rgba(colour, SEEN_ALPHA)
        ax.imshow(tint, interpolation="nearest", origin="upper", zorder=1)
        if r.path:
            xy = np.asarray(r.path, dtype=float)
            ax.plot(xy[:, 0], xy[:, 1], "-", color=colour, linewidth=2 if grid.width <= 100 else 1, zorder=2)
        verdict = length_text(r.length, grid) if r.success else f"FAILED ({r.reason.split(':')[0]})"
        lengths.append(f"{name} {verdict}")
        share = 100 * float(seen[grid.free].mean()) if grid.free.any() else 0.0
        ax.set_title(f"{name}: {verdict}\nsaw {share:.0f}% of the free cells (shaded)", fontsize=9)
        legend = ax.get_legend()
        if legend is not None and i < n - 1:
            legend.remove()
    fig.suptitle(f"{grid.name}, map sensed: " + "; ".join(lengths), fontsize=10)
    finish(fig)
    return fig
