"""Figures a screen can show and a reader can follow (issue 21): no side over 4,096 px, one
colour per planner in every figure and the GIF, lengths in the axes' units, intervals only from
enough seeds and inside the metric's range, and a note where a panel would be empty."""

from __future__ import annotations

import io

import numpy as np
import pytest
from matplotlib.colors import to_hex
from matplotlib.container import BarContainer
from PIL import Image

from qnav.bench.stats import format_summary
from qnav.planners.astar import AStar
from qnav.planners.registry import PLANNERS
from qnav.plot.figure import MAX_SIDE_PX, new_figure, png_bytes
from qnav.plot.generalise import plot_kinds
from qnav.plot.palette import GOAL_COLOUR, PLANNER_COLOURS, START_COLOUR, colour_of, rgb255
from qnav.plot.paths import GOAL, ROBOT, START, animate_run, plot_side_by_side
from qnav.plot.suite import plot_seed_curves, plot_summary
from qnav.world.load import load_map


def _png_size(fig) -> tuple[int, int]:
    return Image.open(io.BytesIO(png_bytes(fig))).size


def _bars(ax):
    return [c for c in ax.containers if isinstance(c, BarContainer)]


def _entry(regime: str, m: str, planner: str, seeds: int = 2, ratio=(1.1, -4.0, 9.0)) -> dict:
    return {
        "regime": regime, "map": m, "planner": planner, "seeds": seeds, "plans": 10, "success_rate": 0.9,
        "success_ci": [float("nan"), float("nan")] if seeds < 3 else [0.8, 1.0],
        "length_ratio_mean": ratio[0], "length_ratio_ci": list(ratio[1:]), "length_ratio_ci_n": seeds,
        "length_ratio_median": ratio[0], "turns_mean": 2.0, "steps_mean": 12.0, "collisions": 0,
        "seconds_per_plan": 0.001, "training_episodes": 100, "training_states": 50,
    }  # fmt: skip


def test_every_planner_has_its_own_colour():
    assert set(PLANNERS) <= set(PLANNER_COLOURS)
    assert len(set(PLANNER_COLOURS.values())) == len(PLANNER_COLOURS)
    assert colour_of("some map / self") == colour_of("some map / self")  # others: stable too
    assert colour_of("global-rule (driven)") == PLANNER_COLOURS["global-rule"]  # a planner's own path


def test_the_generalise_summary_of_28_maps_fits_a_screen():
    entries = [_entry("self", f"map-{i:02d}", p) for i in range(28) for p in ("hybrid", "rule", "astar")]
    w, h = _png_size(plot_summary({"entries": entries}))
    assert max(w, h) <= MAX_SIDE_PX and w >= 900


def test_any_figure_is_saved_within_the_screen_cap():
    fig = new_figure((80.0, 3.2))  # the old summary's 9,408 x 384 px at 120 dpi
    fig.subplots().plot([0, 1], [0, 1])
    w, h = _png_size(fig)
    assert w == MAX_SIDE_PX and abs(h - 3.2 * MAX_SIDE_PX / 80.0) <= 1


def test_a_planner_keeps_its_colour_from_figure_to_figure():
    grid = load_map("builtin:empty-room")
    plan = AStar(grid).plan((2, 2), (13, 13))
    side = plot_side_by_side(grid, {"qlearning": plan, "hybrid": plan}, (2, 2), (13, 13))
    drawn = {line.get_label(): to_hex(line.get_color()) for ax in side.axes for line in ax.get_lines()}
    entries = [_entry("self", "m", p) for p in ("rule", "hybrid", "qlearning")]
    summary = plot_summary({"entries": entries})
    bars = {c.get_label(): to_hex(c.patches[0].get_facecolor()) for c in _bars(summary.axes[0])}
    band = (0.9, 0.8, 1.0)
    kinds = plot_kinds({"maze": {"hybrid": band, "rule": band}}, {"maze": {"hybrid": band, "rule": band}})
    kind_bars = {c.get_label(): to_hex(c.patches[0].get_facecolor()) for c in _bars(kinds.axes[0])}
    for planner in ("hybrid", "qlearning"):
        assert drawn[planner] == bars[planner] == PLANNER_COLOURS[planner]
    assert bars["rule"] == kind_bars["rule"] == PLANNER_COLOURS["rule"] == kind_bars["rule"]
    assert kind_bars["hybrid"] == PLANNER_COLOURS["hybrid"]


def test_the_gif_has_its_planners_colour_the_map_pictures_start_and_goal_a_title_and_a_legend(tmp_path):
    grid = load_map("builtin:empty-room")
    run = AStar(grid).plan((2, 2), (13, 13))
    run.planner = "hybrid"
    gif = Image.open(animate_run(grid, run, (13, 13), tmp_path / "r.gif", title="hybrid on empty-room"))
    palette = gif.getpalette()
    assert palette is not None

    def colour(index: int) -> tuple[int, int, int]:
        return tuple(palette[3 * index : 3 * index + 3])  # type: ignore[return-value]

    assert colour(ROBOT) == rgb255(PLANNER_COLOURS["hybrid"])
    assert colour(START) == rgb255(START_COLOUR) and colour(GOAL) == rgb255(GOAL_COLOUR)
    pixels = np.asarray(gif.convert("P"))
    title_strip, legend_strip = pixels[:14], pixels[-14:]
    assert (title_strip != title_strip[0, -1]).sum() > 50  # text in the title strip
    assert {START, GOAL, ROBOT} <= set(np.unique(legend_strip).tolist())  # the legend's swatches


def test_lengths_in_titles_are_in_the_axes_units():
    ros = load_map("builtin:ten-by-ten")  # metre axes
    free = [(int(x), int(y)) for x, y in ros.free_cells()]
    plan = AStar(ros).plan(free[0], free[-1])
    assert plan.success
    fig = plot_side_by_side(ros, {"astar": plan}, free[0], free[-1])
    title = fig.axes[0].get_title()
    assert f"length {plan.length * ros.resolution:.2f} m" in title and "cells" not in title
    assert "x (m" in fig.axes[0].get_xlabel()


def test_too_few_seeds_give_no_interval_in_the_table_or_the_figure():
    entries = [_entry("self", "m", "hybrid", seeds=2, ratio=(2.327, -4.672, 9.327))]
    text = format_summary({"suite": "t", "description": "", "entries": entries, "generalisation": [],
                           "failed_jobs": []})  # fmt: skip
    assert "-4.672" not in text and "n<3: none" in text
    fig = plot_summary({"entries": entries})
    length_ax = fig.axes[1]
    assert "no intervals" in length_ax.get_title()
    assert length_ax.get_ylim()[0] >= 0.0  # a length ratio is never negative


@pytest.mark.parametrize("records", [[], [{"status": "done", "curves": {}}]])
def test_an_empty_curves_panel_is_a_note(records):
    fig = plot_seed_curves(records)
    (ax,) = fig.axes
    assert not ax.axison and any("no learning curves" in t.get_text() for t in ax.texts)
