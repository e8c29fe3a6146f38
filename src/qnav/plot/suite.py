"""Pictures of a suite run: success and length ratio with intervals, a path gallery, and
learning curves across seeds."""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from qnav.bench.stats import INTERVAL_MIN
from qnav.plot.curves import moving_average
from qnav.plot.figure import empty_note, finish, legend, new_figure
from qnav.plot.map_drawing import draw_map
from qnav.plot.palette import colour_of
from qnav.world.grid import Grid

#: Widest a summary panel gets, in inches: more maps make thinner bars, not a wider picture.
SUMMARY_MAX_WIDTH = 16.0


def plot_summary(summary: dict[str, Any]) -> Figure:
    """Two bar panels per regime, one above the other: success rate and mean length ratio to A*,
    per map and planner, with their 95% intervals over seeds (none below
    :data:`~qnav.bench.stats.INTERVAL_MIN` seeds, and the panel says so; Student's t below 20
    seeds, a BCa bootstrap from 20), each inside its quantity's range."""
    entries = [e for e in summary["entries"] if e["planner"] != "astar"]
    regimes = sorted({e["regime"] for e in entries}) or ["-"]
    maps = list(dict.fromkeys(e["map"] for e in entries))
    planners = list(dict.fromkeys(e["planner"] for e in entries))
    width_in = min(SUMMARY_MAX_WIDTH, max(8.0, 0.35 * len(maps) * max(2, len(planners))))
    fig = new_figure((width_in, 2.8 * 2 * len(regimes)))
    axes = fig.subplots(2 * len(regimes), 1, squeeze=False)
    width = 0.8 / max(1, len(planners))
    few = min((e.get("length_ratio_ci_n", e.get("seeds", 0)) for e in entries), default=0) < INTERVAL_MIN
    for row, regime in enumerate(regimes):
        for col, (key, ci_key, label) in enumerate(
            (
                ("success_rate", "success_ci", "success rate"),
                ("length_ratio_mean", "length_ratio_ci", "length / A*"),
            )
        ):
            ax = axes[2 * row + col, 0]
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
                    color=colour_of(planner),
                )
            ax.set_xticks(range(len(maps)))
            ax.set_xticklabels(maps, rotation=30, ha="right", fontsize=7 if len(maps) < 20 else 6)
            ax.set_ylabel(label)
            note = f" (no intervals: under {INTERVAL_MIN} seeds)" if few else " (95% intervals over seeds)"
            ax.set_title(f"{regime}: {label}{note}", fontsize=9)
            if key == "length_ratio_mean":
                ax.axhline(1.0, color="black", linewidth=0.6)
                ax.set_ylim(bottom=0.0)
            else:
                ax.set_ylim(0.0, 1.05)
    legend(axes[0, 0], fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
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
    for label, runs in sorted(groups.items()):
        n = min(len(r) for r in runs)
        stack = np.stack([r[:n] for r in runs])
        x = np.arange(1, n + 1)
        colour = colour_of(label)
        ax.plot(x, stack.mean(axis=0), color=colour, label=f"{label} ({len(runs)} seeds)")
        ax.fill_between(x, stack.min(axis=0), stack.max(axis=0), color=colour, alpha=0.2)
    ax.set_xlabel("training episode")
    ax.set_ylabel(f"success rate ({window}-episode mean)")
    ax.set_ylim(-0.02, 1.02)
    if groups:
        legend(ax, fontsize=7)
    else:  # no job recorded curves (the planners needed no training): a note, not empty axes
        empty_note(ax, "no learning curves: no finished job trained a model")
    finish(fig)
    return fig
