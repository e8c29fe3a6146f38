"""Pictures of a suite run: success and length ratio with intervals, a path gallery, and
learning curves across seeds."""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from qnav.plot.curves import moving_average
from qnav.plot.figure import finish, legend, new_figure
from qnav.plot.map_drawing import PATH_COLOURS, draw_map
from qnav.world.grid import Grid


def plot_summary(summary: dict[str, Any]) -> Figure:
    """Two bar panels per regime: success rate and mean length ratio to A*, per map and planner,
    with their 95% intervals over seeds (Student's t below 20 seeds, a BCa
    bootstrap from 20)."""
    entries = [e for e in summary["entries"] if e["planner"] != "astar"]
    regimes = sorted({e["regime"] for e in entries}) or ["-"]
    maps = list(dict.fromkeys(e["map"] for e in entries))
    planners = list(dict.fromkeys(e["planner"] for e in entries))
    fig = new_figure((max(8, 1.4 * len(maps) * 2), 3.2 * len(regimes)))
    axes = fig.subplots(len(regimes), 2, squeeze=False)
    width = 0.8 / max(1, len(planners))
    for row, regime in enumerate(regimes):
        for col, (key, ci_key, label) in enumerate(
            (
                ("success_rate", "success_ci", "success rate"),
                ("length_ratio_mean", "length_ratio_ci", "length / A*"),
            )
        ):
            ax = axes[row, col]
            for j, planner in enumerate(planners):
                xs, ys, lo, hi = [], [], [], []
                for i, m in enumerate(maps):
                    e = next(
                        (e for e in entries if (e["regime"], e["map"], e["planner"]) == (regime, m, planner)),
                        None,
                    )
                    if e is None or e[key] is None:
                        continue
                    xs.append(i + (j - (len(planners) - 1) / 2) * width)
                    ys.append(e[key])
                    a, b = e[ci_key]
                    lo.append(max(0.0, e[key] - a) if np.isfinite(a) else 0.0)
                    hi.append(max(0.0, b - e[key]) if np.isfinite(b) else 0.0)
                ax.bar(
                    xs,
                    ys,
                    width,
                    yerr=[lo, hi],
                    capsize=2,
                    label=planner,
                    color=PATH_COLOURS[j % len(PATH_COLOURS)],
                )
            ax.set_xticks(range(len(maps)))
            ax.set_xticklabels(maps, rotation=30, ha="right", fontsize=7)
            ax.set_ylabel(label)
            ax.set_title(f"{regime}: {label}", fontsize=9)
            if key == "length_ratio_mean":
                ax.axhline(1.0, color="black", linewidth=0.6)
    legend(axes[0, 0], fontsize=7)
    finish(fig)
    return fig


def plot_gallery(items: Sequence[tuple[str, Grid, dict[str, Any]]]) -> Figure:
    """One panel per (title, map, gallery record): every planner's path on the job's first pair."""
    n = max(1, len(items))
    cols = min(4, n)
    rows = (n + cols - 1) // cols
    fig = new_figure((3.6 * cols, 3.6 * rows))
    axes = fig.subplots(rows, cols, squeeze=False)
    for ax in axes.ravel()[n:]:
        ax.axis("off")
    for ax, (title, grid, rec) in zip(axes.ravel(), items, strict=False):
        paths = {k: [tuple(c) for c in v] for k, v in rec["paths"].items()}
        draw_map(ax, grid, start=tuple(rec["start"]), goal=tuple(rec["goal"]), paths=paths, title=title)
        legend = ax.get_legend()
        if legend is not None and ax is not axes.ravel()[0]:
            legend.remove()
    finish(fig)
    return fig


def plot_seed_curves(records: Sequence[dict[str, Any]], window: int = 50) -> Figure:
    """Success rate over training episodes, mean and min-max band across seeds, per map and regime."""
    groups: dict[str, list[np.ndarray]] = defaultdict(list)
    for rec in records:
        curves = rec.get("curves") or {}
        if rec.get("status") == "done" and curves.get("success"):
            groups[f"{rec['map']} / {rec['regime']}"].append(
                moving_average(np.asarray(curves["success"]), window)
            )
    fig = new_figure((7, 4))
    ax = fig.subplots()
    for i, (label, runs) in enumerate(sorted(groups.items())):
        n = min(len(r) for r in runs)
        stack = np.stack([r[:n] for r in runs])
        x = np.arange(1, n + 1)
        colour = PATH_COLOURS[i % len(PATH_COLOURS)]
        ax.plot(x, stack.mean(axis=0), color=colour, label=f"{label} ({len(runs)} seeds)")
        ax.fill_between(x, stack.min(axis=0), stack.max(axis=0), color=colour, alpha=0.2)
    ax.set_xlabel("training episode")
    ax.set_ylabel(f"success rate ({window}-episode mean)")
    ax.set_ylim(-0.02, 1.02)
    if groups:
        legend(ax, fontsize=7)
    finish(fig)
    return fig
