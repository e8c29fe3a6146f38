"""Pictures scale to the map: a GIF of a run on a big map stays near 1024 pixels a side with a
bounded number of frames (the map cropped to the run, then subsampled), small maps keep their
size and every frame, and a huge map's figure is drawn subsampled on the same coordinates."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from qnav.errors import ArgumentError
from qnav.planners.registry import make_planner
from qnav.planners.result import PlanResult
from qnav.plot.map_drawing import MAX_IMAGE_CELLS, plot_map
from qnav.plot.paths import (
    LEGEND_PX,
    MAX_FRAME_PIXELS,
    MAX_GIF_FRAMES,
    MIN_FRAME_WIDTH,
    TITLE_PX,
    animate_run,
    frame_poses,
    frame_window,
)
from qnav.world.grid import Grid
from qnav.world.load import load_map


def _run(grid: Grid, start, goal) -> PlanResult:  # type: ignore[no-untyped-def]
    r = make_planner("astar").plan(grid, start, goal, 0)
    assert r.success
    r.poses = [(x, y, 0) for x, y in r.path]
    return r


def _gif(path):  # type: ignore[no-untyped-def]
    with Image.open(path) as im:
        return im.size, im.n_frames, np.asarray(im.convert("RGB"))


@pytest.mark.parametrize(
    "width, height, start, goal",
    [
        (512, 512, (5, 5), (500, 500)),  # a run across the map: subsampled scale
        (1000, 1000, (10, 10), (60, 40)),  # a short run on a big map: cropped to its region
        (3000, 200, (1, 1), (2990, 190)),  # longer than the cap at one pixel a cell: subsampled
    ],
)
def test_a_gif_on_a_big_map_is_bounded(tmp_path, width, height, start, goal):
    grid = Grid(np.ones((height, width), dtype=bool), name="big")
    r = _run(grid, start, goal)
    (w, h), frames, last = _gif(animate_run(grid, r, goal, tmp_path / "run.gif"))
    assert max(w, h) <= MAX_FRAME_PIXELS and min(w, h) >= 1
    assert frames <= MAX_GIF_FRAMES and frames == len(frame_poses(len(r.poses), w * h))
    assert (np.abs(last.astype(int) - (230, 40, 40)).sum(axis=2) < 30).any()  # the robot at its goal


def test_a_short_run_on_a_big_map_is_cropped_and_drawn_large(tmp_path):
    grid = Grid(np.ones((1000, 1000), dtype=bool), name="big")
    rows, cols, k, s = frame_window(grid.shape, [(10, 10), (60, 40)], 16)
    assert (rows.start, rows.stop, cols.start, cols.stop, k) == (7, 44, 7, 64, 1) and s == 16


def test_small_maps_keep_their_size_and_every_frame(tmp_path):
    room = load_map("builtin:empty-room")
    r = _run(room, (2, 2), (13, 13))
    (w, h), frames, _ = _gif(animate_run(room, r, (13, 13), tmp_path / "run.gif"))
    # the map at 16 px a cell, under its title strip and over its legend, widened for them
    assert (w, h) == (max(16 * 16, MIN_FRAME_WIDTH), TITLE_PX + 16 * 16 + LEGEND_PX)
    assert frames == len(r.poses)


def test_frame_poses_keeps_first_and_last_and_bounds_the_count():
    assert frame_poses(10, 100) == list(range(10))
    many = frame_poses(100_000, 100)
    assert len(many) <= MAX_GIF_FRAMES and many[0] == 0 and many[-1] == 99_999
    assert len(frame_poses(100_000, 1024 * 1024)) <= 256


@pytest.mark.parametrize("scale", [0, -1, 1.5, 10_000, True])
def test_animate_run_refuses_a_bad_scale(tmp_path, scale):
    room = load_map("builtin:empty-room")
    with pytest.raises(ArgumentError, match="scale"):
        animate_run(room, _run(room, (2, 2), (13, 13)), (13, 13), tmp_path / "x.gif", scale=scale)


def test_a_huge_maps_figure_is_drawn_subsampled_on_its_own_coordinates():
    side = 3 * MAX_IMAGE_CELLS
    grid = Grid(np.ones((side, side), dtype=bool), name="huge")
    fig = plot_map(grid, start=(0, 0), goal=(side - 1, side - 1))
    image = fig.axes[0].get_images()[0]
    assert max(image.get_array().shape) <= MAX_IMAGE_CELLS
    assert image.get_extent() == [-0.5, side - 0.5, side - 0.5, -0.5]
