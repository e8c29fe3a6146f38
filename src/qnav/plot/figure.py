"""New figures and PNG files through matplotlib's object API, never pyplot's global state.

A :class:`~matplotlib.figure.Figure` made here has its own Agg canvas: it draws and saves
headless whatever backend the user chose (qnav never calls ``matplotlib.use``), and no figure
manager holds on to it, so nothing needs closing and nothing leaks.
"""

from __future__ import annotations

import io
import os
import sys
from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from qnav.fileio import atomic_write_bytes


def new_figure(figsize: tuple[float, float]) -> Figure:
    """A figure ``figsize`` inches (width, height) on its own Agg canvas, unknown to pyplot."""
    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    return fig


def png_bytes(fig: Figure, dpi: int = 120) -> bytes:
    """``fig`` rendered as a PNG file's bytes at ``dpi`` dots per inch."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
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
