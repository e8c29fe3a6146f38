"""``global-local``'s ``shortest`` setting (the default): between waypoints the policy steps
forward only where that is an octile-shortest step toward the waypoint, so it chooses the
staircase and when to turn but never takes a detour."""

from __future__ import annotations

import statistics

import numpy as np
import pytest

from qnav.evaluate.compare import random_pairs
from qnav.learn.model import Model, load_model
from qnav.planners.astar import astar
from qnav.planners.drive import _shortest_only
from qnav.planners.global_local import GlobalLocalPlanner
from qnav.planners.learned import LearnedPlanner, untrained_model
from qnav.robot.actions import Action
from qnav.robot.headings import Heading
from qnav.robot.map_arrays import MapSet
from qnav.world.generators.random_field import random_field
from qnav.world.grid import Grid
from qnav.world.load import load_map

F, L45, R45, L90 = (1 << int(a) for a in (Action.FORWARD, Action.LEFT45, Action.RIGHT45, Action.LEFT90))
E, NE = int(Heading.EAST), int(Heading.NORTHEAST)


@pytest.fixture(scope="module")
def general() -> Model:
    return load_model("builtin:general")


def _view(grid: Grid):  # type: ignore[no-untyped-def]
    return MapSet.build([grid]).view()


OPEN = _view(Grid(np.ones((16, 16), dtype=bool), name="open"))


def test_forward_stays_where_it_is_a_shortest_step() -> None:
    # East toward a goal 5 east and 2 up (rows grow downward): east is on a shortest staircase.
    assert _shortest_only(OPEN, 3, 8, E, 8, 6, F | L45 | R45) == F | L45 | R45
    # Northeast toward the same goal: also shortest (one of the two headings of the staircase).
    assert _shortest_only(OPEN, 3, 8, NE, 8, 6, F | L45) == F | L45


def test_forward_goes_where_it_would_be_a_detour() -> None:
    # East toward a goal straight up: a step east is no step nearer along any shortest path.
    assert _shortest_only(OPEN, 3, 8, E, 3, 2, F | L45 | L90) == L45 | L90


def test_a_forward_only_mask_becomes_the_turn_onto_the_staircase() -> None:
    # The SCP forces forward while the goal is within 45 degrees of the heading. From (3, 13)
    # heading northwest toward (2, 13), due west, forward (to (2, 12)) is a detour: the turn
    # left 45 degrees, to west, is the heading of the shortest step.
    nw = int(Heading.NORTHWEST)
    assert _shortest_only(OPEN, 3, 13, nw, 2, 13, F) == L45


def test_a_blocked_staircase_leaves_the_shields_mask() -> None:
    """Where no shortest step is legal (the one cell of an axis-straight staircase is a wall),
    forward is not taken away: the drive must be free to go round."""
    free = np.ones((5, 7), dtype=bool)
    free[2, 3] = False
    walled = _view(Grid(free, name="wall"))
    # At (2, 2) the only shortest heading toward (5, 2), east, faces the wall: northeast's step
    # (a detour) stays allowed, and no turn is forced onto the blocked east.
    assert _shortest_only(walled, 2, 2, NE, 5, 2, F | L45 | R45) == F | L45 | R45
    assert _shortest_only(walled, 2, 2, NE, 5, 2, F) == F
    rule = LearnedPlanner(untrained_model(), "rule")
    for shortest in (False, True):
        drive = rule.drive(Grid(free, name="wall"), (1, 2, E), (5, 2), 50, shortest=shortest)
        assert drive.reason == "" and drive.cells()[-1] == (5, 2)


def test_on_an_open_map_every_path_is_as_short_as_astars(general: Model) -> None:
    """On an empty room the sight rule sees the goal (or the route's last bend) and every
    forward step is a shortest one, so global-local's and global-rule's lengths are A*'s: the
    free drive (``shortest`` off) is longer on most of the same pairs (24 of 30)."""
    grid = load_map("builtin:empty-32-32")
    pairs = random_pairs(grid, 30, seed=4)
    optimum = [astar(grid, s, g).length for s, g, _ in pairs]
    for local in ("hybrid", "rule"):
        tight = GlobalLocalPlanner(general, local=local)
        lengths = [tight.plan(grid, s, g, h).length for s, g, h in pairs]
        assert lengths == pytest.approx(optimum, abs=1e-9)
    free = GlobalLocalPlanner(general, shortest=False)
    free_lengths = [free.plan(grid, s, g, h).length for s, g, h in pairs]
    assert sum(f > a + 1e-9 for f, a in zip(free_lengths, optimum, strict=True)) >= 10


@pytest.mark.slow
def test_on_a_sensed_field_shortest_steps_shorten_the_drive(general: Model) -> None:
    """A 48x48 random field qnav never trained on, the map sensed as it drives: with shortest
    steps global-local reaches every goal and its median length to the optimum is lower than
    the free drive's. (Measured on this field, 30 pairs: 1.078 against 1.143; D* Lite 1.068.)"""
    grid = random_field(48, 48, density=0.2, seed=9_301, single_component=True)
    pairs = random_pairs(grid, 30, seed=2)
    optimum = np.array([astar(grid, s, g).length for s, g, _ in pairs])
    medians = {}
    for shortest in (True, False):
        planner = GlobalLocalPlanner(general, known="sensed", shortest=shortest)
        runs = [planner.plan(grid, s, g, h) for s, g, h in pairs]
        assert all(r.success for r in runs)
        medians[shortest] = statistics.median(np.array([r.length for r in runs]) / optimum)
    assert medians[True] < medians[False] - 0.03
