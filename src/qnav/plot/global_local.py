"""A global-local run drawn: the A* route, the path the policy drove, its waypoints and replans.

On a large map the details vanish at full scale, so a second panel zooms in on the first replan
(or, without replans, on the start).
"""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from qnav.planners.global_local import GlobalLocalResult
from qnav.plot.maps import draw_map, plt
from qnav.world.grid import Cell, Grid


def _draw_run(ax: Axes, grid: Grid, result: GlobalLocalResult, start: Cell, goal: Cell) -> None:
    thin = grid.width > 100 or grid.height > 100
    draw_map(ax, grid, start=start, goal=goal, paths={"driven": result.cells})
    if result.route:
        route = np.asarray(result.route, dtype=float)
        ax.plot(route[:, 0], route[:, 1], "--", color="0.55", linewidth=0.8, label="first A* route", zorder=1)
    if result.waypoints:
        wp = np.asarray(result.waypoints, dtype=float)
        ax.plot(wp[:, 0], wp[:, 1], "o", color="tab:orange", markersize=2.5 if thin else 4, label="waypoints")
    if result.replan_cells:
        rp = np.asarray(result.replan_cells, dtype=float)
        ax.plot(
            rp[:, 0],
            rp[:, 1],
            "x",
            color="tab:red",
            markersize=6 if thin else 8,
            markeredgewidth=1.5,
            label=f"replans ({result.replans})",
        )
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, framealpha=0.8)


def plot_global_local(
    grid: Grid,
    result: GlobalLocalResult,
    start: Cell,
    goal: Cell,
    *,
    title: str | None = None,
    zoom: int | None = None,
) -> Figure:
    """The run on the whole map, and, when ``zoom`` (a half-width in cells; default 24 on maps
    wider or taller than 100 cells) is set, a panel of the ``2 * zoom`` cells around the first
    replan (the start if there was none)."""
    if zoom is None and max(grid.shape) > 100:
        zoom = 24
    panels = 2 if zoom else 1
    fig, axes = plt.subplots(1, panels, figsize=(6.4 * panels, 5.4), squeeze=False)
    verdict = (
        f"length {result.length:.1f}, {result.steps} steps"
        if result.success
        else f"FAILED ({result.reason.split(':')[0]})"
    )
    head = title or f"global-local on {grid.name}"
    summary = f"{verdict}, {len(result.waypoints)} waypoints, {result.replans} replans"
    _draw_run(axes[0, 0], grid, result, start, goal)
    axes[0, 0].set_title(f"{head}\n{summary}", fontsize=9)
    if zoom:
        ax = axes[0, 1]
        _draw_run(ax, grid, result, start, goal)
        cx, cy = result.replan_cells[0] if result.replan_cells else start
        ax.set_xlim(cx - zoom - 0.5, cx + zoom + 0.5)
        ax.set_ylim(cy + zoom + 0.5, cy - zoom - 0.5)  # row 0 at the top
        where = "the first replan" if result.replan_cells else "the start"
        ax.set_title(f"around {where} {(cx, cy)}", fontsize=9)
        ax.get_legend().remove()
    fig.tight_layout()
    return fig
