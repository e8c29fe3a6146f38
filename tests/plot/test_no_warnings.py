"""Drawing never puts a library warning on the terminal: not for a map name the font cannot
show or that looks like mathtext, not for a picture with nothing to put in a legend."""

from __future__ import annotations

import contextlib
import io
import shutil
import warnings

import numpy as np
import pytest

from qnav.cli.main import main
from qnav.plot.curves import plot_curves
from qnav.plot.figure import png_bytes
from qnav.plot.map_drawing import plot_map
from qnav.plot.suite import plot_gallery, plot_seed_curves, plot_summary
from qnav.plot.text import MISSING_GLYPH, with_glyphs
from qnav.world.builtin import data_path
from qnav.world.grid import Grid
from qnav.world.load import load_map

# A name DejaVu Sans has no glyphs for, and names matplotlib would read as mathtext (the second
# one is not valid mathtext: drawing it used to raise).
NAMES = ["地图", "cost$x$y", "bad$\\frac$"]


def _run(*argv: object) -> tuple[int, list[warnings.WarningMessage]]:
    """Run qnav in-process with every warning recorded (none filtered away)."""
    with warnings.catch_warnings(record=True) as caught, contextlib.redirect_stdout(io.StringIO()):
        warnings.simplefilter("always")
        code = main([str(a) for a in argv])
    return code, caught


def _messages(caught: list[warnings.WarningMessage]) -> list[str]:
    return [f"{w.category.__name__} at {w.filename}:{w.lineno}: {w.message}" for w in caught]


@pytest.fixture
def odd_maps(tmp_path):  # type: ignore[no-untyped-def]
    """The paper's 20x20 map copied under each of :data:`NAMES`."""
    source = data_path("ascii/paper-20x20.txt")
    out = []
    for name in NAMES:
        target = tmp_path / f"{name}.txt"
        shutil.copyfile(source, target)
        out.append(target)
    return out


@pytest.mark.parametrize("index", range(len(NAMES)), ids=NAMES)
def test_show_and_plan_plot_of_an_odd_name_warn_of_nothing(tmp_path, odd_maps, index):
    path = odd_maps[index]
    code, caught = _run("show", path, "--out", tmp_path / "s.png")
    assert code == 0 and _messages(caught) == []
    code, caught = _run("plan", "--map", path, "--plot", tmp_path / "p.png")
    assert code == 0 and _messages(caught) == []
    assert (tmp_path / "p.png").stat().st_size > 1000


def test_ros_pictures_in_metres_warn_of_nothing(tmp_path):
    code, caught = _run(
        "plan", "--map", "builtin:turtlebot3-world", "--start", "179,134", "--goal", "221,233",
        "--plot", tmp_path / "p.png",
    )  # fmt: skip
    assert code == 0 and _messages(caught) == []
    code, caught = _run("show", "builtin:depot", "--out", tmp_path / "d.png")
    assert code == 0 and _messages(caught) == []


def test_a_failed_plan_plot_warns_of_nothing(tmp_path):
    free = np.ones((5, 5), dtype=bool)
    free[:, 2] = False
    grid = Grid(free, name="walled")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        png_bytes(plot_map(grid, paths={"astar": []}))  # no path, no start, no goal: no legend
        png_bytes(plot_map(grid, start=(0, 0), goal=(4, 4), paths={"astar": []}))
    assert _messages(caught) == []


def test_suite_and_curve_figures_with_little_in_them_warn_of_nothing():
    stats = {k: np.zeros(40) for k in ("steps", "return", "success", "max_dq", "new_states")}
    grid = load_map("builtin:empty-room")
    record = {"paths": {"astar": [[1, 1], [2, 2]]}, "start": [1, 1], "goal": [2, 2]}
    entry = {
        "regime": "self", "map": "地图 $x$", "planner": "hybrid", "success_rate": 0.5,
        "success_ci": [0.2, 0.8], "length_ratio_mean": None, "length_ratio_ci": [np.nan, np.nan],
    }  # fmt: skip
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for fig in (
            plot_curves(stats, title="地图"),
            plot_summary({"entries": []}),
            plot_summary({"entries": [entry]}),
            plot_seed_curves([]),
            plot_gallery([("地图 $\\frac$", grid, record)]),
        ):
            png_bytes(fig)
    assert _messages(caught) == []


def test_user_text_is_shown_plain():
    grid = Grid(np.ones((4, 4), dtype=bool), name="bad$\\frac$ 地")
    fig = plot_map(grid)
    png_bytes(fig)
    title = fig.axes[0].title
    assert title.get_text() == f"bad$\\frac$ {MISSING_GLYPH} (4x4)"
    assert title.get_parse_math() is False
    assert with_glyphs("ΔQ R² é 😀\n") == "ΔQ R² é 😀\n"  # what DejaVu Sans has is kept


def test_tick_labels_from_names_are_plain_and_number_ticks_are_plain_numbers():
    entry = {
        "regime": "self", "map": "地 $x$", "planner": "hybrid", "success_rate": 0.5,
        "success_ci": [0.2, 0.8], "length_ratio_mean": 1.2, "length_ratio_ci": [1.1, 1.3],
    }  # fmt: skip
    fig = plot_summary({"entries": [entry]})
    png_bytes(fig)
    (label,) = fig.axes[0].get_xticklabels()
    assert label.get_text() == f"{MISSING_GLYPH} \\$x\\$"  # mathtext's escape: drawn as "$x$"
    stats = {k: np.linspace(1, 40, 40) for k in ("steps", "return", "success", "max_dq", "new_states")}
    curves = plot_curves(stats)
    png_bytes(curves)
    # the |dQ| log axis reads as plain numbers at the decades, not "1.175x10^1"
    labels = [t.get_text() for t in curves.axes[3].get_yticklabels() if t.get_text()]
    assert labels and all("10^" not in t and "$" not in t for t in labels), labels
    assert {"1", "10", "100"} <= set(labels), labels
