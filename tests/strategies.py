"""Hypothesis strategies shared by the test packages: random grids and free cells on them.

A plain module, not ``conftest.py``, so test modules import it like any other
(``from ..strategies import grids``); the hypothesis profile is set in ``tests/conftest.py``.
"""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from qnav.world.grid import Grid


@st.composite
def grids(draw: st.DrawFn, max_side: int = 24, min_side: int = 1) -> Grid:
    """Random occupancy grids of random shape and obstacle density."""
    h = draw(st.integers(min_side, max_side))
    w = draw(st.integers(min_side, max_side))
    density = draw(st.sampled_from([0.0, 0.1, 0.25, 0.4]))
    seed = draw(st.integers(0, 2**32 - 1))
    free = np.random.default_rng(seed).random((h, w)) >= density
    return Grid(free, name="hyp")


@st.composite
def grids_with_pair(draw: st.DrawFn, max_side: int = 24) -> tuple[Grid, tuple[int, int], tuple[int, int]]:
    """A grid with at least one free cell and two free cells of it (maybe equal)."""
    grid = draw(grids(max_side=max_side))
    cells = grid.free_cells()
    if len(cells) == 0:
        free = grid.free.copy()
        free[0, 0] = True
        grid = Grid(free, name="hyp")
        cells = grid.free_cells()
    i = draw(st.integers(0, len(cells) - 1))
    j = draw(st.integers(0, len(cells) - 1))
    return grid, (int(cells[i][0]), int(cells[i][1])), (int(cells[j][0]), int(cells[j][1]))
