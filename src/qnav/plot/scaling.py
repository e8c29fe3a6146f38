"""The figure of ``qnav bench scaling``: each measured quantity against the map side, log-log,
with its least-squares line and fitted exponent."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import NullLocator

from qnav.bench.scaling import PLANNERS, Fit, ScalingResult, fit_loglog
from qnav.plot.figure import finish, legend, new_figure, save_figure
from qnav.plot.palette import colour_of


def _label(fit: Fit | None) -> str:
    if fit is None or not np.isfinite(fit.slope):
        return "fit: -"
    return f"fit: side^{fit.slope:.2f} (R² {fit.r2:.2f})"


def _series(
    ax: Axes,
    sides: Sequence[int],
    values: Sequence[float],
    fit: Fit | None,
    colour: str,
    name: str,
    hollow: Sequence[bool] | None = None,
) -> None:
    """Points (hollow where ``hollow``) and their fitted line, both in the legend."""
    x = np.asarray(sides, dtype=float)
    y = np.asarray(values, dtype=float)
    open_ = np.zeros(len(x), dtype=bool) if hollow is None else np.asarray(hollow, dtype=bool)
    ax.plot(x[~open_], y[~open_], "o", color=colour, label=name)
    if open_.any():
        ax.plot(x[open_], y[open_], "o", color=colour, markerfacecolor="none", label=f"{name} (capped)")
    if fit is not None and np.isfinite(fit.slope):
        xs = np.geomspace(x.min(), x.max(), 50)
        ax.plot(xs, fit.predict(xs), "-", color=colour, alpha=0.7, label=f"{name} {_label(fit)}")


def _panel(ax: Axes, title: str, ylabel: str, sides: Sequence[int]) -> None:
    ax.set_xscale("log", base=2)
    ax.set_xticks(list(sides), [str(s) for s in sides])
    ax.xaxis.set_minor_locator(NullLocator())
    ax.set_yscale("log")
    ax.set_title(title, fontsize=10)
    ax.set_xlabel("map side (cells)")
    ax.set_ylabel(ylabel)
    ax.grid(True, which="both", alpha=0.3)
    legend(ax, fontsize=7, framealpha=0.8)


def plot_scaling(result: ScalingResult) -> Figure:
    """Four log-log panels: training steps/s, episodes to converge, plan time per planner and
    peak memory, each against the map side."""
    sizes = result.sizes
    sides = [s.side for s in sizes]
    fig = new_figure((11, 8.5))
    axes = fig.subplots(2, 2)
    (a_rate, a_eps), (a_plan, a_mem) = axes

    _series(
        a_rate,
        sides,
        [s.steps_per_second for s in sizes],
        result.fit("steps_per_second"),
        colour_of("steps/s"),
        "steps/s",
    )
    _panel(a_rate, "training rate (compiled loop, random start/goal)", "steps per second", sides)

    episodes = [float(s.episodes) for s in sizes]
    capped = [s.capped for s in sizes]
    _series(a_eps, sides, episodes, result.fit("episodes"), colour_of("episodes"), "episodes", capped)
    if any(capped) and not all(capped):
        # The fit over converged points only, for comparison: capped points are lower bounds.
        ok = [i for i, c in enumerate(capped) if not c]
        conv = fit_loglog("episodes", "side", [sides[i] for i in ok], [episodes[i] for i in ok])
        if np.isfinite(conv.slope):
            xs = np.geomspace(min(sides), max(sides), 50)
            a_eps.plot(xs, conv.predict(xs), "--", color="grey", label=f"converged only {_label(conv)}")
    _panel(
        a_eps,
        f"episodes to converge (fixed start/goal, cap {result.episode_cap:,})",
        "episodes",
        sides,
    )

    for name in PLANNERS:
        values = [p.seconds_per_plan if (p := s.plan(name)) is not None else np.nan for s in sizes]
        _series(
            a_plan,
            sides,
            np.asarray(values) * 1000,
            _scaled(result.fit(f"plan_seconds_{name}"), 1000),
            colour_of(name),
            name,
        )
    _panel(a_plan, f"plan time ({result.pairs} random pairs)", "ms per plan", sides)

    memory = [s.peak_mb for s in sizes]
    _series(a_mem, sides, memory, result.fit("peak_mb"), colour_of("peak MiB"), "peak MiB")
    _panel(a_mem, "peak traced memory of the training-rate run", "MiB", sides)

    fig.suptitle(
        f"qnav scaling: random fields, density 0.2, seed {result.seed} "
        f"({result.seconds:.0f} s for the whole run)",
        fontsize=11,
    )
    finish(fig)
    return fig


def _scaled(fit: Fit | None, factor: float) -> Fit | None:
    """``fit`` of ``factor`` times the quantity (the same slope and R-squared)."""
    if fit is None:
        return None
    return Fit(fit.quantity, fit.against, fit.slope, fit.intercept + np.log(factor), fit.r2, fit.points)


def save_scaling(result: ScalingResult, path: str | os.PathLike[str], *, force: bool = False) -> Path:
    """:func:`plot_scaling` saved as PNG at ``path``."""
    return save_figure(plot_scaling(result), path, force=force)
