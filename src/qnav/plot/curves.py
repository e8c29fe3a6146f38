"""Learning curves of a training run: steps, return, success, largest Q change, states seen."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from matplotlib.figure import Figure

from qnav.plot.figure import new_figure


def moving_average(values: np.ndarray, window: int) -> np.ndarray:
    """Trailing mean over ``window`` episodes (shorter at the start), same length as ``values``."""
    values = np.asarray(values, dtype=float)
    if values.size == 0:
        return values
    c = np.cumsum(np.insert(values, 0, 0.0))
    idx = np.arange(1, values.size + 1)
    lo = np.maximum(0, idx - window)
    return (c[idx] - c[lo]) / (idx - lo)


def plot_curves(
    stats: Mapping[str, np.ndarray], title: str = "training", window: int | None = None
) -> Figure:
    """Four panels over episodes: steps, return, success rate, and max |delta Q| with states."""
    n = len(stats["steps"])
    window = window or max(1, min(50, n // 20 or 1))
    episodes = np.arange(1, n + 1)
    fig = new_figure((9, 6))
    axes = fig.subplots(2, 2, sharex=True)
    panels = [
        (axes[0, 0], "steps", "steps per episode"),
        (axes[0, 1], "return", "return"),
        (axes[1, 0], "success", f"success rate ({window}-episode mean)"),
    ]
    for ax, key, label in panels:
        values = stats[key]
        if key != "success":
            ax.plot(episodes, values, color="0.75", linewidth=0.6)
        ax.plot(episodes, moving_average(values, window), color="tab:blue")
        ax.set_ylabel(label)
    ax = axes[1, 1]
    ax.semilogy(episodes, np.maximum(stats["max_dq"], 1e-12), color="tab:red", linewidth=0.7)
    ax.set_ylabel("max |ΔQ| per episode", color="tab:red")
    twin = ax.twinx()
    twin.plot(episodes, np.cumsum(stats["new_states"]), color="tab:green")
    twin.set_ylabel("states seen", color="tab:green")
    for a in axes[1]:
        a.set_xlabel("episode")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig
