"""global-local's newer rules: the line-of-sight waypoints (:mod:`qnav.planners.global_local.waypoints`),
replans counted since the last progress, the turn toward each waypoint, and the shares of the
steps by who took them."""

from __future__ import annotations

import copy
import statistics

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from qnav.errors import ArgumentError
from qnav.evaluate.compare import random_pairs
from qnav.learn.model import Model
from qnav.planners.astar import astar
from qnav.planners.global_local import GlobalLocalPlanner
from qnav.planners.global_local.waypoints import WaypointRule, clearance, visible
from qnav.world.ascii import parse_ascii
from qnav.world.load import load_map

from ..strategies import grids_with_pair
from .gl_reference import next_waypoint

MAZE = load_map("builtin:maze-32-32-2")
FIELD = load_map("builtin:random-64-64-20")
#: The rules the planner first drove by: every k-th route cell, no turn first, the per-leg stall budget.
OLD_RULES = {"waypoints": "fixed", "align": False, "stall_budget": None}


@pytest.fixture(scope="module")
def model(paper_model: Model) -> Model:
    return copy.deepcopy(paper_model)


def _cells_on_segment(a, b, samples=400):
    """The cells the segment between the centres of ``a`` and ``b`` passes strictly through."""
    out = set()
    for t in np.linspace(0.0, 1.0, samples):
        x = a[0] + t * (b[0] - a[0]) + 0.5
        y = a[1] + t * (b[1] - a[1]) + 0.5
        fx, fy = x - np.floor(x), y - np.floor(y)
        if min(fx, 1 - fx) > 1e-6 and min(fy, 1 - fy) > 1e-6:  # inside a cell, not on its edge
            out.add((int(np.floor(x)), int(np.floor(y))))
    return out


@given(grids_with_pair(max_side=16))
def test_a_visible_segment_crosses_only_free_cells(case):
    grid, a, b = case
    seen = visible(grid.free, a, b)
    assert seen == visible(grid.free, b, a)
    if seen:
        assert all(grid.free[y, x] for x, y in _cells_on_segment(a, b))
    if not all(grid.free[y, x] for x, y in _cells_on_segment(a, b)):
        assert not seen


@given(st.integers(1, 20), st.integers(1, 20))
def test_everything_is_in_view_on_an_empty_map(dx, dy):
    free = np.ones((21, 21), dtype=bool)
    assert visible(free, (0, 0), (dx, dy)) and visible(free, (dx, 0), (0, dy))


def test_a_corner_is_not_seen_past():
    room = parse_ascii("...\n.#.\n...\n", name="pillar")
    assert not visible(room.free, (0, 0), (2, 2))  # through the pillar
    assert visible(room.free, (0, 0), (2, 0)) and visible(room.free, (0, 0), (0, 2))
    # Exactly through a cell corner: both cells beside it must be free (no corner cutting).
    notch = parse_ascii(".#\n..\n", name="notch")
    assert not visible(notch.free, (0, 0), (1, 1)) and not visible(notch.free, (1, 1), (0, 0))


def test_the_next_waypoint_is_the_farthest_route_cell_in_view():
    hall = parse_ascii("\n".join(["." * 20, "." * 20, "#" * 10 + "." * 10]), name="bend")
    route = astar(hall, (0, 0), (15, 2)).path
    k = 8
    i = next_waypoint(WaypointRule.SIGHT, route, 0, k, hall.free)
    assert i == min(k, len(route) - 1) and visible(hall.free, route[0], route[i])
    corner = parse_ascii("\n".join([".........", "########.", "........."]), name="hairpin")
    route = astar(corner, (0, 0), (0, 2)).path  # along row 0, down the end, back along row 2
    i = next_waypoint(WaypointRule.SIGHT, route, 4, 8, corner.free)
    assert route[i] == (8, 0) or (i < 4 + 8 and not visible(corner.free, route[4], route[i + 1]))
    assert visible(corner.free, route[4], route[i])
    assert next_waypoint(WaypointRule.FIXED, route, 4, 8, corner.free) == 12
    room = clearance(corner.free)
    assert room[0, 0] == 1.0 and room[1, 0] == 0.0
    assert next_waypoint(WaypointRule.CLEARANCE, route, 0, 8, corner.free, room) == 1


def test_a_bad_waypoint_rule_is_refused(model):
    with pytest.raises(ArgumentError, match="waypoints must be one of sight, fixed, clearance"):
        GlobalLocalPlanner(model, waypoints="zigzag")
    for label in ("recover", "align"):
        with pytest.raises(ArgumentError, match=f"{label} must be true or false"):
            GlobalLocalPlanner(model, **{label: 1})


def test_replans_are_counted_since_the_last_progress(model):
    """With at most 2 replans in a row without progress, runs that replan 9 times in all still
    reach the goal: getting nearer the goal (along A*) than ever before resets the count.
    (Measured with the tests' model: 20 of 20 on the maze, the most replans of a run 9.)"""
    pairs = random_pairs(MAZE, 20, seed=0)
    runs = [GlobalLocalPlanner(model, max_replans=2).plan(MAZE, s, g, h) for s, g, h in pairs]
    assert sum(r.success for r in runs) >= 19 and max(r.replans for r in runs) > 2
    for r in runs:
        assert r.success or r.reason.startswith("replans: stalled again after 2 replans in a row")


def test_sight_waypoints_and_the_turn_shorten_the_paths(model):
    """On maze-32-32-2 (20 pairs, the tests' model), with detours allowed (``shortest`` off, as
    the rules were chosen), the medians of the path length to A*'s were 1.05 with the sight rule
    and the turn first and 1.48 with the old rules; both reach all 20. The bounds leave room."""
    pairs = random_pairs(MAZE, 20, seed=0)
    medians = {}
    for label, kwargs in (("new", {"shortest": False}), ("old", {**OLD_RULES, "shortest": False})):
        runs = [GlobalLocalPlanner(model, **kwargs).plan(MAZE, s, g, h) for s, g, h in pairs]
        assert sum(r.success for r in runs) >= 19
        medians[label] = statistics.median(
            r.length / astar(MAZE, s, g).length for r, (s, g, _) in zip(runs, pairs, strict=True) if r.success
        )
    assert medians["new"] <= 1.15 and medians["old"] - medians["new"] >= 0.2


def test_the_shares_of_the_steps_add_up(model):
    s, g, h = random_pairs(FIELD, 1, seed=3)[0]
    r = GlobalLocalPlanner(model, spacing=4).plan(FIELD, s, g, h)
    d = r.to_dict()
    assert d["policy_share"] + d["recovery_share"] + d["align_share"] == pytest.approx(1.0)
    assert d["align_share"] == pytest.approx(r.aligned_steps / r.steps) and r.aligned_steps > 0
    assert d["decision_steps"]["route"] == r.recovery_steps + r.aligned_steps
    steps = d["decision_steps"]
    policy = steps["table"] + steps["network"] + steps["rule"] + steps["escape"]
    assert d["policy_share"] == pytest.approx(policy / r.steps)
    off = GlobalLocalPlanner(model, spacing=4, align=False).plan(FIELD, s, g, h)
    assert off.aligned_steps == 0 and off.to_dict()["align_share"] == 0.0
