"""The Grid type: shape, queries, poses, metric frame."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from qnav.errors import InvalidPose, MapFormatError
from qnav.world.grid import Grid


def test_shape_and_queries() -> None:
    grid = Grid(np.array([[True, False, True], [True, True, True]]), name="g")
    assert (grid.height, grid.width, grid.shape) == (2, 3, (2, 3))
    assert grid.is_free((0, 0)) and not grid.is_free((1, 0))
    assert not grid.is_free((-1, 0)) and not grid.is_free((3, 0)) and not grid.is_free((0, 2))
    assert grid.free_cells().tolist() == [[0, 0], [2, 0], [0, 1], [1, 1], [2, 1]]
    assert not grid.free.flags.writeable


def test_require_free_names_the_fault() -> None:
    grid = Grid(np.array([[True, False]]), name="g")
    with pytest.raises(InvalidPose, match=r"start \(5,0\) is outside the map g"):
        grid.require_free((5, 0), "start")
    with pytest.raises(InvalidPose, match=r"goal \(1,0\) is on a blocked cell"):
        grid.require_free((1, 0), "goal")


def test_digest_depends_on_cells_and_shape() -> None:
    a = Grid(np.ones((2, 3), bool))
    assert a.digest() == Grid(np.ones((2, 3), bool)).digest()
    assert a.digest() != Grid(np.ones((3, 2), bool)).digest()


def test_bad_arrays() -> None:
    with pytest.raises(MapFormatError, match="2-D"):
        Grid(np.ones(4, bool))
    with pytest.raises(MapFormatError, match="positive"):
        Grid(np.ones((0, 3), bool))
    with pytest.raises(MapFormatError, match="resolution"):
        Grid(np.ones((2, 2), bool), resolution=-1.0)


def test_lower_left_origin() -> None:
    grid = Grid(np.ones((384, 384), bool), resolution=0.05, origin=(-10.0, -10.0, 0.0))
    assert grid.cell_to_world((0, 383)) == pytest.approx((-9.975, -9.975))
    assert grid.cell_to_world((0, 0)) == pytest.approx((-9.975, 9.175))
    assert grid.world_to_cell((-10.0 + 1e-9, -10.0 + 1e-9)) == (0, 383)
    assert grid.world_to_cell((-10.01, 0.0))[0] == -1  # outside, reported as such


@given(
    st.integers(0, 99),
    st.integers(0, 49),
    st.floats(0.01, 2.0),
    st.floats(-50, 50),
    st.floats(-50, 50),
    st.floats(-math.pi, math.pi),
)
def test_cell_world_round_trip(x: int, y: int, res: float, ox: float, oy: float, yaw: float) -> None:
    grid = Grid(np.ones((50, 100), bool), resolution=res, origin=(ox, oy, yaw))
    assert grid.world_to_cell(grid.cell_to_world((x, y))) == (x, y)


def test_no_frame_is_an_error() -> None:
    with pytest.raises(MapFormatError, match="no metric frame"):
        Grid(np.ones((2, 2), bool), name="plain").cell_to_world((0, 0))
