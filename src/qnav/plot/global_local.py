"""A global-local run drawn: the A* route, the path the robot drove, its waypoints, replans and
recoveries (where the route follower took over from the policy).

On a large map the details vanish at full scale, so a second panel zooms in on the first replan
(or, without replans, on the start).
"""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from qnav.planners.global_local import GlobalLocalResult
from qnav.plot.figure import finish, legend, new_figure
from qnav.plot.map_drawing import draw_map, length_text
from qnav.world.grid import Cell, Grid


def _draw_run(ax: Axes, grid: Grid, result: GlobalLocalResult, start: Cell, goal: Cell) -> None:
    thin = grid.width > 100 or grid.height > 100
    draw_map(ax, grid, start=start, goal=goal, paths={f"{result.planner} (driven)": result.path})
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
    if result.recovery_cells:
        rc = np.asarray(result.recovery_cells, dtype=float)
        ax.plot(
            rc[:, 0],
            rc[:, 1],
            "s",
            color="tab:purple",
            markerfacecolor="none",
            markersize=6 if thin else 9,
            markeredgewidth=1.5,
            label=f"recoveries ({result.recoveries})",
        )
    legend(ax, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, framealpha=0.8)


def zoom_window(centre: int, zoom: int, size: int) -> tuple[int, int]:
    """The first and last cell on one axis of a ``2 * zoom + 1``-cell window around ``centre``,
    slid to lie inside a map ``size`` cells long (the whole axis if it is shorter)."""
    first = min(max(centre - zoom, 0), max(size - 1 - 2 * zoom, 0))
    return first, min(first + 2 * zoom, size - 1)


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
    wider or taller than 100 cells) is set, a panel of the ``2 * zoom + 1`` cells around the
    first replan (the start if there was none), slid to stay inside the map."""
    if zoom is None and max(grid.shape) > 100:
        zoom = 24
    panels = 2 if zoom else 1
    fig = new_figure((6.4 * panels, 5.4))
    axes = fig.subplots(1, panels, squeeze=False)
    verdict = (
        f"length {length_text(result.length, grid, 1)}, {result.steps} steps"
        if result.success
        else f"FAILED ({result.reason.split(':')[0]})"
    )
    head = title or f"global-local on {grid.name}"
    summary = f"{verdict}, {len(result.waypoints)} waypoints, {result.replans} replans" + (
        f", {result.recoveries} recoveries" if result.recoveries else ""
    )
    if result.policy_share is not None:  # who drove: the policy, or the non-learned parts
        summary += f"; policy {100 * result.policy_share:.0f}% of steps"
    _draw_run(axes[0, 0], grid, result, start, goal)
    axes[0, 0].set_title(f"{head}\n{summary}", fontsize=9)
    if zoom:
        ax = axes[0, 1]
        _draw_run(ax, grid, result, start, goal)
        cx, cy = result.replan_cells[0] if result.replan_cells else start
        (x0, x1), (y0, y1) = zoom_window(cx, zoom, grid.width), zoom_window(cy, zoom, grid.height)
        ax.set_xlim(x0 - 0.5, x1 + 0.5)
        ax.set_ylim(y1 + 0.5, y0 - 0.5)  # row 0 at the top
        where = "the first replan" if result.replan_cells else "the start"
        ax.set_title(f"around {where} {(cx, cy)}", fontsize=9)
        ax.get_legend().remove()
    finish(fig)
    return fig
