"""Shared test helpers: hypothesis strategies for grids and settings sized for CI."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

from qnav.learn.model import Model
from qnav.learn.network import NetworkConfig
from qnav.learn.qlearning import QLearningConfig, TrainConfig
from qnav.planners.pipeline import HybridConfig, run_pipeline
from qnav.world.grid import Grid
from qnav.world.load import load_map

settings.register_profile(
    "qnav", max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile("qnav")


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


@pytest.fixture(scope="session")
def paper_model() -> Model:
    """A small model, trained once per test run: random starts and goals on the paper map, two
    short hybrid cycles (the table, the hybrid's network and the ANN-only network). Test modules
    take a deep copy, so none sees another's changes."""
    config = TrainConfig(learning=QLearningConfig(episodes=2000, start_goal="random"))
    hybrid = HybridConfig(max_cycles=2, network=NetworkConfig(epochs=40), ann_samples=2000)
    return run_pipeline(load_map("builtin:paper-20x20"), config, hybrid, seed=0).model
