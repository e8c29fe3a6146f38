"""Learning curves of a training run: steps, return, success, largest Q change, states seen."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

from qnav.plot.figure import finish, new_figure


def moving_average(values: np.ndarray, window: int) -> np.ndarray:
    """Trailing mean over ``window`` episodes (shorter at the start), same length as ``values``."""
    values = np.asarray(values, dtype=float)
    if values.size == 0:
        return values
    c = np.cumsum(np.insert(values, 0, 0.0))
    idx = np.arange(1, values.size + 1)
    lo = np.maximum(0, idx - window)
    return (c[idx] - c[lo]) / (idx - lo)


def rolling_max(values: np.ndarray, window: int) -> np.ndarray:
    """Trailing maximum over ``window`` episodes (shorter at the start), same length as
    ``values``: ``out[i] = max(values[max(0, i - window + 1) : i + 1])``.

    Linear time whatever the window (van Herk / Gil-Werman: per block of ``window`` values, a
    running maximum from the block's start and one from its end; a window spans at most two
    blocks), so a run of a million episodes costs milliseconds."""
    values = np.asarray(values, dtype=float)
    n = values.size
    if n == 0 or window <= 1:
        return values.copy()
    blocks = -(-n // window)
    padded = np.full(blocks * window, -np.inf)
    padded[:n] = values
    rows = padded.reshape(blocks, window)
    from_start = np.maximum.accumulate(rows, axis=1).ravel()
    from_end = np.maximum.accumulate(rows[:, ::-1], axis=1)[:, ::-1].ravel()
    idx = np.arange(n)
    first = idx - window + 1
    out = from_start[:n].copy()
    far = first >= 0  # a full window: the end of its first block and the start of its second
    out[far] = np.maximum(from_end[first[far]], from_start[idx[far]])
    # a window cut by the start of the run lies in block 0: the running maximum is exact
    return out


def dq_window(episodes: int) -> int:
    """The rolling-maximum window of the |dQ| panel: 1% of the episodes, at least 10."""
    return max(10, episodes // 100)


def plot_curves(
    stats: Mapping[str, np.ndarray], title: str = "training", window: int | None = None
) -> Figure:
    """Four panels over episodes: steps, return, success rate, and max |delta Q| with states.

    The |dQ| panel draws one line, the rolling maximum over :func:`dq_window` episodes, on a log
    scale: one value per episode over thousands of episodes reads as a solid band, and an
    episode that changed nothing (0) has no place on a log scale. A window in which nothing
    changed is a gap in the line, and the scale is linear if nothing ever changed."""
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
    dq_win = dq_window(n)
    rolled = rolling_max(np.asarray(stats["max_dq"], dtype=float), dq_win)
    changed = rolled > 0
    if changed.any():
        ax.set_yscale("log")
        # Plain numbers at the decades ("0.01", "10"), no labels between them: matplotlib's
        # default labels a log axis spanning less than a decade with "1.175x10^1" minor ticks.
        ax.yaxis.set_major_locator(LogLocator(base=10))
        ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _pos: f"{v:g}"))
        ax.yaxis.set_minor_formatter(NullFormatter())
        low, high = float(np.nanmin(rolled[changed])), float(np.nanmax(rolled[changed]))
        if high / low < 10:  # less than a decade: widen to the decades around, so ticks show
            ax.set_ylim(10 ** np.floor(np.log10(low)), 10 ** np.ceil(np.log10(high) + 1e-12))
    ax.plot(episodes, np.where(changed, rolled, np.nan), color="tab:red", linewidth=1.5)
    ax.set_ylabel(f"max |ΔQ| ({dq_win}-episode max)", color="tab:red")
    twin = ax.twinx()
    twin.plot(episodes, np.cumsum(stats["new_states"]), color="tab:green")
    twin.set_ylabel("states seen", color="tab:green")
    ax.set_zorder(twin.get_zorder() + 1)  # the |dQ| curve over the states curve, not under it
    ax.patch.set_visible(False)
    for a in axes[1]:
        a.set_xlabel("episode")
    fig.suptitle(title, fontsize=10)
    finish(fig)
    return fig
