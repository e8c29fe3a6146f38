"""``--yaw`` rounding: the nearest of the 8 headings in the map frame, for every yaw and frame."""

from __future__ import annotations

import contextlib
import io
import json
import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from qnav.cli.main import main
from qnav.world.grid import Grid

STEP = math.pi / 4
yaws = st.floats(-50.0, 50.0, allow_nan=False)
frames = st.floats(-7.0, 7.0, allow_nan=False)


def _grid(origin_yaw: float) -> Grid:
    return Grid(np.ones((3, 3), dtype=bool), resolution=0.05, origin=(0.0, 0.0, origin_yaw))


def _gap(a: float, b: float) -> float:
    """The angle between two yaws, in [0, pi]."""
    return abs(math.remainder(a - b, 2 * math.pi))


@given(yaws, frames)
def test_the_rounded_heading_is_the_nearest_one(yaw, origin_yaw):
    grid = _grid(origin_yaw)
    h = grid.nearest_heading(yaw)
    assert 0 <= h < 8
    gaps = [_gap(yaw, grid.heading_yaw(k)) for k in range(8)]
    assert gaps[h] <= STEP / 2 + 1e-9
    assert gaps[h] <= min(gaps) + 1e-9


@given(st.integers(0, 7), frames, st.floats(-0.99, 0.99), st.integers(-5, 5))
def test_every_heading_comes_back_from_any_yaw_near_it(h, origin_yaw, off, turns):
    grid = _grid(origin_yaw)
    yaw = grid.heading_yaw(h) + off * STEP / 2 + turns * 2 * math.pi
    assert grid.nearest_heading(yaw) == h
    assert -math.pi <= grid.heading_yaw(h) <= math.pi


@given(st.integers(0, 7), st.floats(-0.99, 0.99))
def test_the_cli_starts_with_the_rounded_heading(h, off):
    """On a map without a frame the yaw counts from +x (east) as drawn, heading 2 north."""
    yaw = h * STEP + off * STEP / 2
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main(["plan", "--map", "builtin:empty-room", "--start", "3,3", "--goal", "3,3",
                     f"--yaw={yaw!r}", "--json"])  # fmt: skip
    out = json.loads(buf.getvalue())
    assert code == 0 and out["heading"] == h and out["yaw"] == yaw
    assert out["heading_yaw"] == math.remainder(h * STEP, 2 * math.pi)


def test_a_tie_takes_the_counter_clockwise_heading():
    grid = _grid(0.0)
    assert grid.nearest_heading(STEP / 2) == 1
    assert grid.nearest_heading(-STEP / 2) == 0
    assert grid.nearest_heading(math.pi) == 4 == grid.nearest_heading(-math.pi)
