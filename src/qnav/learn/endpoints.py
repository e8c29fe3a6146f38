"""Where training episodes start and end: a fixed start and goal per map (given, or the map's own
``S`` and ``G``, the paper's setting), or a random joined pair drawn every episode."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from qnav.errors import ArgumentError
from qnav.robot.headings import N_HEADINGS
from qnav.world.grid import Cell, Grid


def episode_endpoints(
    grids: Sequence[Grid], start_goal: str, start: Cell | None, goal: Cell | None, heading: int | None
) -> tuple[np.ndarray, np.ndarray]:
    """``(fixed_start, fixed_goal)`` as the training loop reads them (``EpisodeMaps``): int64
    ``(n_maps, 3)`` x, y and heading (-1: a random one) and ``(n_maps, 2)``, for the mode
    ``start_goal`` (``QLearningConfig.start_goal``: ``fixed``, ``random`` or ``auto``); rows of
    -1 draw a random joined start and goal every episode.

    Raises:
        ArgumentError: a start or goal given with ``random``; a fixed mode with no start or goal
            (given, or the map's own ``S``/``G``), one on a blocked cell, or both the same.
    """
    fs = np.full((len(grids), 3), -1, dtype=np.int64)
    fg = np.full((len(grids), 2), -1, dtype=np.int64)
    mode = start_goal
    if mode == "auto":
        given = start is not None or goal is not None
        mode = (
            "fixed" if given or all(g.start is not None and g.goal is not None for g in grids) else "random"
        )
    if mode == "random":
        if start is not None or goal is not None:
            raise ArgumentError("a start or goal was given, but start_goal is 'random'; set it to 'fixed'")
        return fs, fg
    for m, g in enumerate(grids):
        s = start if start is not None else g.start
        t = goal if goal is not None else g.goal
        if s is None or t is None:
            raise ArgumentError(
                f"map {g.name}: fixed start_goal needs a start and goal (give them, or S/G in the map)"
            )
        s, t = g.require_free(s, "start"), g.require_free(t, "goal")
        if s == t:
            raise ArgumentError(f"map {g.name}: start and goal are the same cell {s}")
        fs[m] = (s[0], s[1], -1 if heading is None else int(heading) % N_HEADINGS)
        fg[m] = t
    return fs, fg
