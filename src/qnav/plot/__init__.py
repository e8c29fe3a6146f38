"""Pictures: maps, paths, learning curves, suite and scaling figures, GIFs of runs.

Drawn through matplotlib's object API on an Agg canvas (:mod:`qnav.plot.figure`): qnav never
sets the user's backend and leaves no figure open in pyplot.
"""

from __future__ import annotations

from qnav.plot.figure import new_figure, save_figure
from qnav.plot.map_drawing import draw_map, plot_map

__all__ = ["draw_map", "new_figure", "plot_map", "save_figure"]
