"""New figures and PNG files through matplotlib's object API, never pyplot's global state.

A :class:`~matplotlib.figure.Figure` made here has its own Agg canvas: it draws and saves
headless whatever backend the user chose (qnav never calls ``matplotlib.use``), and no figure
manager holds on to it, so nothing needs closing and nothing leaks.

Text that comes from the user (map and file names in titles, legends and tick labels) is made
plain before a figure is laid out or saved (:func:`finish`, :func:`png_bytes`; see
:mod:`qnav.plot.text`), and :func:`legend` draws a legend only when there is something in it:
neither puts a matplotlib warning on the terminal.
"""

from __future__ import annotations

import io
import os
import sys
from pathlib import Path

from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from qnav.fileio.writing import atomic_write_bytes
from qnav.plot.text import plain_texts


def new_figure(figsize: tuple[float, float]) -> Figure:
    """A figure ``figsize`` inches (width, height) on its own Agg canvas, unknown to pyplot."""
    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    return fig


def finish(fig: Figure) -> Figure:
    """Plain texts (:func:`plain_texts`), then a tight layout; returns ``fig``."""
    plain_texts(fig)
    fig.tight_layout()
    return fig


def legend(ax: Axes, **kwargs: object) -> None:
    """``ax.legend(**kwargs)`` if ``ax`` has a labelled artist; matplotlib warns on the terminal
    when asked for a legend with none."""
    handles, _ = ax.get_legend_handles_labels()
    if handles:
        ax.legend(**kwargs)


def empty_note(ax: Axes, message: str) -> None:
    """Replace an empty panel's axes by ``message`` in its middle (no bare axes to puzzle over)."""
    ax.set_axis_off()
    ax.text(0.5, 0.5, message, ha="center", va="center", fontsize=9, color="0.35", transform=ax.transAxes)


#: No side of a saved picture is longer than this many pixels (what a screen can show).
MAX_SIDE_PX = 4096


def fitting_dpi(fig: Figure, dpi: float) -> float:
    """``dpi``, lowered so that neither side of ``fig`` passes :data:`MAX_SIDE_PX` pixels."""
    width, height = fig.get_size_inches()
    return min(float(dpi), MAX_SIDE_PX / max(width, height, 1e-9))


def png_bytes(fig: Figure, dpi: int = 120) -> bytes:
    """``fig`` rendered as a PNG file's bytes at ``dpi`` dots per inch (its texts made plain),
    lowered where needed so no side passes :data:`MAX_SIDE_PX` (:func:`fitting_dpi`)."""
    plain_texts(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=fitting_dpi(fig, dpi))
    return buf.getvalue()


def _release(fig: Figure) -> None:
    """Close ``fig`` in pyplot's manager if a caller made it with pyplot (ours never are)."""
    pyplot = sys.modules.get("matplotlib.pyplot")
    if pyplot is not None and getattr(fig.canvas, "manager", None) is not None:
        pyplot.close(fig)


def save_figure(fig: Figure, path: str | os.PathLike[str], *, force: bool = False, dpi: int = 120) -> Path:
    """Save ``fig`` as PNG (atomically; refuses to overwrite unless ``force``). A figure made
    with pyplot is closed there afterwards, so saving never leaves one open."""
    try:
        data = png_bytes(fig, dpi=dpi)
    finally:
        _release(fig)
    return atomic_write_bytes(path, data, force=force)
