"""The figure of planners on a sensed map (:mod:`qnav.plot.sensed`) and ``qnav plan --compare``:
a valid PNG within bounds, no pyplot figure left open, and each panel's shading is what that
planner saw."""

from __future__ import annotations

import sys

import numpy as np
import pytest
from PIL import Image

from qnav.cli.main import main
from qnav.learn.model import load_model
from qnav.planners.registry import make_planner
from qnav.plot.figure import save_figure
from qnav.plot.sensed import length_text, plot_sensed_paths, seen_cells
from qnav.world.generators.registry import generate
from qnav.world.load import load_map

MAZE = load_map("builtin:small-maze")


@pytest.mark.slow
def test_the_figure_shades_what_each_planner_saw(tmp_path) -> None:  # type: ignore[no-untyped-def]
    grid = generate("maze", 48, 48, seed=12)
    start, goal = (3, 38), (38, 22)
    model = load_model("builtin:general")
    runs = {
        n: make_planner(n, model, known="sensed").plan(grid, start, goal)
        for n in ("dstar-lite", "global-local")
    }
    seen = {n: seen_cells(grid, r.path) for n, r in runs.items()}
    for name, r in runs.items():  # the shading is the planner's own sensed share
        assert seen[name][grid.free].mean() == pytest.approx(r.seen)
    assert (seen["dstar-lite"] != seen["global-local"]).any()  # they went different ways
    fig = plot_sensed_paths(grid, runs, start, goal)
    tints = [ax.images[-1].get_array() for ax in fig.axes[:2]]
    shaded = [np.asarray(t)[..., 3] > 0 for t in tints]
    for mask, name in zip(shaded, runs, strict=True):
        assert (mask == seen[name]).all()
    path = save_figure(fig, tmp_path / "sensed.png")
    with Image.open(path) as im:
        im.verify()
    with Image.open(path) as im:
        assert im.format == "PNG" and max(im.size) <= 4096
    pyplot = sys.modules.get("matplotlib.pyplot")
    assert pyplot is None or not pyplot.get_fignums()
    assert "cells" in fig._suptitle.get_text()


def test_lengths_are_in_metres_on_a_map_with_a_resolution() -> None:
    assert length_text(10.0, load_map("builtin:ten-by-ten")).endswith(" m")
    assert length_text(10.0, MAZE) == "10.0 cells"


def test_plan_compare_draws_both_planners(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    png = tmp_path / "both.png"
    args = ["plan", "--map", "builtin:small-maze", "--start", "1,1", "--goal", "19,17", "--known", "sensed"]
    assert main([*args, "--planner", "dstar-lite", "--compare", "astar-replan", "--plot", str(png)]) == 0
    with Image.open(png) as im:
        assert im.format == "PNG" and im.size[0] > im.size[1]  # two panels side by side
    err = capsys.readouterr().err.splitlines()
    assert err[-1] == f"qnav plan: wrote {png}"
    assert err[-2].startswith("qnav plan: compared: astar-replan on small-maze: (1, 1) -> (19, 17): ")
    assert main([*args, "--planner", "dstar-lite", "--compare", "dstar-lite", "--plot", str(png)]) == 2
    assert main([*args, "--planner", "dstar-lite", "--compare", "astar-replan"]) == 2
    err = capsys.readouterr().err
    assert "--compare" in err
