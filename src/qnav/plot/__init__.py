"""Pictures: maps, paths and (later) learning curves. Uses matplotlib's Agg backend."""

from __future__ import annotations

from qnav.plot.maps import draw_map, plot_map, save_figure

__all__ = ["draw_map", "plot_map", "save_figure"]
