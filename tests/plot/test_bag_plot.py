"""The picture of a bag is drawn from the decoded bag: a run's bag draws, other bags are refused."""

from __future__ import annotations

import numpy as np
import pytest

from qnav.errors import ArgumentError
from qnav.planners.astar import astar
from qnav.planners.mcap_export import export_mcap
from qnav.plot.bag import plot_bag
from qnav.plot.figure import save_figure
from qnav.world import load_map
from qnav.world.bag import write_mcap
from qnav.world.grid import Grid


def test_a_run_bag_draws_its_topics(tmp_path):
    grid = load_map("builtin:ten-by-ten")
    cells = [tuple(int(v) for v in c) for c in grid.free_cells()]
    start, goal = cells[0], cells[-1]
    bag = export_mcap(astar(grid, start, goal), grid, tmp_path / "r.mcap")
    fig = plot_bag(bag)
    ax = fig.axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any(t.startswith("/plan (") for t in labels) and any(t.startswith("/robot/pose (") for t in labels)
    assert save_figure(fig, tmp_path / "r.png").read_bytes()[:4] == b"\x89PNG"


def test_a_map_only_bag_is_not_a_run(tmp_path):
    bag = write_mcap(Grid(np.ones((2, 2), bool)), tmp_path / "m.mcap")
    with pytest.raises(ArgumentError, match="not a qnav run bag"):
        plot_bag(bag)
