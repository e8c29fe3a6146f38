"""Map pictures label their axes in metres when the map has a resolution; the data stay cells."""

from __future__ import annotations

import numpy as np
import pytest

from qnav.plot.map_drawing import plot_map
from qnav.world.grid import Grid
from qnav.world.load import load_map


def _ticks(axis) -> list[tuple[float, float]]:  # type: ignore[no-untyped-def]
    """(position in cells, label as a number) of each labelled tick."""
    return [(t.get_loc(), float(t.label1.get_text())) for t in axis.get_major_ticks() if t.label1.get_text()]


@pytest.mark.parametrize("name", ["turtlebot3-world", "depot", "ten-by-ten"])
def test_ros_map_ticks_are_metres_at_the_cells_they_label(name):
    grid = load_map(f"builtin:{name}")
    res = grid.resolution
    ox, oy, _ = grid.origin
    cells = [tuple(c) for c in grid.free_cells()[:3]]
    fig = plot_map(grid, start=cells[0], paths={"p": cells})
    ax = fig.axes[0]
    fig.canvas.draw()
    xs, ys = _ticks(ax.xaxis), _ticks(ax.yaxis)
    assert len(xs) >= 3 and len(ys) >= 3
    for pos, metres in xs:
        assert metres == pytest.approx(ox + (pos + 0.5) * res, abs=1e-9)
    for pos, metres in ys:  # rows grow downward, metres upward
        assert metres == pytest.approx(oy + (grid.height - 1 - pos + 0.5) * res, abs=1e-9)
    assert "m" in ax.get_xlabel() and "m" in ax.get_ylabel()
    # the data are still cells: the image spans the grid's columns and rows, the path its cells
    assert ax.get_images()[0].get_extent() == [-0.5, grid.width - 0.5, grid.height - 0.5, -0.5]
    assert np.array_equal(ax.get_lines()[0].get_xdata(), grid.free_cells()[:3, 0])


def test_a_turned_frame_labels_metres_along_the_grid():
    grid = Grid(np.ones((40, 60), dtype=bool), name="t", resolution=0.1, origin=(5.0, 5.0, 0.3))
    ax = plot_map(grid).axes[0]
    for pos, metres in _ticks(ax.xaxis):
        assert metres == pytest.approx((pos + 0.5) * 0.1, abs=1e-9)
    assert "turned 0.3 rad" in ax.get_xlabel()


def test_a_map_without_a_resolution_keeps_cell_axes():
    ax = plot_map(load_map("builtin:arena")).axes[0]
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("x (column)", "y (row)")


def test_a_zoomed_panel_gets_metre_ticks_of_its_own():
    grid = load_map("builtin:turtlebot3-world")
    fig = plot_map(grid)
    ax = fig.axes[0]
    ax.set_xlim(170.5, 190.5)  # one metre of columns
    ax.set_ylim(150.5, 130.5)
    fig.canvas.draw()
    xs = [(p, m) for p, m in _ticks(ax.xaxis) if 170.5 <= p <= 190.5]
    ys = [(p, m) for p, m in _ticks(ax.yaxis) if 130.5 <= p <= 150.5]
    assert len(xs) >= 3 and len(ys) >= 3
    for pos, metres in xs:
        assert metres == pytest.approx(-10 + (pos + 0.5) * 0.05, abs=1e-9)
    for pos, metres in ys:
        assert metres == pytest.approx(-10 + (383 - pos + 0.5) * 0.05, abs=1e-9)
