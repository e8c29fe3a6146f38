"""One palette for every figure and the GIF: a planner keeps its colour from one picture to the
next, and every map picture marks the start and goal alike.

:data:`PLANNER_COLOURS` names a colour per registered planner (a test checks the registry and
this table agree); any other label (a map, a regime) gets one of
:data:`OTHER_COLOURS` chosen by a hash of its name, so it too is the same in every figure.
"""

from __future__ import annotations

import zlib

from matplotlib.colors import to_rgb

#: Every planner's colour (matplotlib's tab10, spread so the usual line-ups differ most; one
#: from tab20b where tab10 ran out).
PLANNER_COLOURS: dict[str, str] = {
    "hybrid": "#1f77b4",  # blue
    "qlearning": "#ff7f0e",  # orange
    "ann": "#2ca02c",  # green
    "astar": "#d62728",  # red
    "global-local": "#9467bd",  # purple
    "global-rule": "#5254a3",  # indigo (tab20b): global-local's route, the rule driving
    "rule": "#8c564b",  # brown
    "dijkstra": "#e377c2",  # pink
    "dstar-lite": "#17becf",  # cyan
    "astar-replan": "#bcbd22",  # olive
    "astar-once": "#7f7f7f",  # grey
}
#: Colours for labels that are not planners, picked by :func:`colour_of`'s hash.
OTHER_COLOURS = ("#393b79", "#637939", "#8c6d31", "#843c39", "#7b4173", "#3182bd", "#e6550d", "#31a354")

#: The start and goal marks of every map picture, the GIF's included.
START_COLOUR = "limegreen"
GOAL_COLOUR = "gold"


def colour_of(label: str) -> str:
    """The colour of ``label``: its planner's (also for ``"NAME (a note)"``, e.g. the path
    ``global-local (driven)``), else a fixed pick from :data:`OTHER_COLOURS`."""
    planner = label.split(" (", 1)[0]
    if planner in PLANNER_COLOURS:
        return PLANNER_COLOURS[planner]
    return OTHER_COLOURS[zlib.crc32(label.encode()) % len(OTHER_COLOURS)]


def rgb255(colour: str) -> tuple[int, int, int]:
    """``colour`` as 0-255 RGB (for the GIF's palette)."""
    r, g, b = to_rgb(colour)
    return (round(255 * r), round(255 * g), round(255 * b))
