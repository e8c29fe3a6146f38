"""The generalise suite's picture: per map kind, each planner's success and median length ratio
to A*, with their 95% intervals (computed by :mod:`qnav.report.generalise`)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.figure import Figure

from qnav.plot.figure import finish, legend, new_figure
from qnav.plot.palette import colour_of

#: ``(value, low, high)`` of one figure.
Band = tuple[float, float, float]


def plot_kinds(
    success: Mapping[str, Mapping[str, Band]],
    ratio: Mapping[str, Mapping[str, Band]],
    targets: Sequence[tuple[str, float, float]] = (),
) -> Figure:
    """Two bar panels, success and median length ratio, one group of bars per map kind
    (``success[kind][planner]``), error bars the intervals; ``targets`` ``(planner, success,
    ratio)`` draw each planner's target as a dashed line in its colour."""
    kinds = list(success)
    planners = list(dict.fromkeys(p for k in kinds for p in success[k]))
    colours = {p: colour_of(p) for p in planners}
    fig = new_figure((max(7.0, 1.3 * len(kinds) * 2), 3.4))
    axes = fig.subplots(1, 2)
    width = 0.8 / max(1, len(planners))
    for ax, data, label, scale in (
        (axes[0], success, "success (%)", 100.0),
        (axes[1], ratio, "median length / A*", 1.0),
    ):
        for j, p in enumerate(planners):
            xs = [i + (j - (len(planners) - 1) / 2) * width for i, k in enumerate(kinds) if p in data[k]]
            bands = [data[k][p] for k in kinds if p in data[k]]
            ys = np.array([b[0] for b in bands]) * scale
            err = np.array([[b[0] - b[1], b[2] - b[0]] for b in bands]).T * scale
            ax.bar(xs, ys, width, yerr=np.nan_to_num(err), color=colours[p], label=p, capsize=2)
        for p, s, r in targets:
            if p in colours:
                ax.axhline(s * 100 if scale > 1 else r, color=colours[p], ls="--", lw=0.8)
        ax.set_xticks(range(len(kinds)), kinds, rotation=20)
        ax.set_ylabel(label)
    axes[0].set_ylim(0, 105)
    axes[1].set_ylim(0.9, None)
    axes[1].axhline(1.0, color="0.5", lw=0.6)
    legend(axes[0], fontsize=7, loc="lower left")
    fig.suptitle(
        "one policy (builtin:general) on maps it never saw, by map kind; dashed: targets", fontsize=9
    )
    return finish(fig)
