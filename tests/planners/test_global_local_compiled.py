"""global-local's compiled waypoint loop (:mod:`qnav.planners.global_local.kernel`): the very same runs as
the Python loop it replaced (tests/planners/gl_reference.py) on shipped and generated maps under
every setting, the compiled sight rule equal to the Python one, the drive's entered-pose table
left empty between legs, and the hybrid's policy kept while its arrays are the same."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from qnav.evaluate.compare import random_pairs
from qnav.learn.model import Model
from qnav.planners.astar import astar
from qnav.planners.global_local import GlobalLocalPlanner
from qnav.planners.global_local.waypoints import WaypointCode, WaypointRule, clearance, next_waypoint
from qnav.planners.learned import LearnedPlanner
from qnav.world.generators.registry import generate
from qnav.world.load import load_map

from ..strategies import grids_with_pair
from .gl_reference import PythonLoop
from .gl_reference import next_waypoint as python_next_waypoint

MAPS = {
    "room": load_map("builtin:room-32-32-4"),
    "maze": load_map("builtin:maze-32-32-2"),
    "field": load_map("builtin:random-64-64-20"),
    "rooms": generate("rooms", 40, 40, seed=1),
    "corridors": generate("corridors", 40, 40, seed=2),
}
#: Settings that take every branch of the loop: the three waypoint rules, the per-leg stall
#: budget, small waypoint steps with few replans, recovery off (``stuck``),
#: no turn first with few replans, and a step budget that runs out.
# The default (shortest steps only), and with detours allowed the settings that stall, replan,
# give up and recover.
SETTINGS = [
    {},
    {"spacing": 1, "stall_budget": None, "align": False},
    {"waypoints": "fixed", "stall_budget": None, "align": False, "shortest": False},
    {"waypoints": "clearance", "shortest": False},
    {"spacing": 2, "max_replans": 5, "shortest": False},
    {"recover": False, "spacing": 1, "stall_budget": None, "align": False, "shortest": False},
    {"align": False, "max_replans": 3, "spacing": 3, "shortest": False},
]


@pytest.fixture(scope="module")
def model(paper_model: Model) -> Model:
    return copy.deepcopy(paper_model)


def _same(a, b) -> None:  # type: ignore[no-untyped-def]
    da, db = a.to_dict(), b.to_dict()
    da.pop("seconds"), db.pop("seconds")
    assert da == db


def _name(settings: dict) -> str:  # type: ignore[type-arg]
    return ",".join(f"{k}={v}" for k, v in settings.items()) or "default"


@pytest.mark.parametrize("settings", SETTINGS, ids=_name)
def test_the_compiled_loop_drives_exactly_as_the_python_loop(model, settings):
    planner = GlobalLocalPlanner(model, **settings)
    reasons = set()
    for seed, grid in enumerate(MAPS.values()):
        for start, goal, heading in random_pairs(grid, 6, seed=seed):
            r = planner.plan(grid, start, goal, heading)
            _same(PythonLoop(planner).plan(grid, start, goal, heading), r)
            reasons.add(r.reason.split(":")[0])
            # A step budget that runs out mid-run ends both the same way.
            short = planner.plan(grid, start, goal, heading, max_steps=len(r.actions) // 2)
            _same(PythonLoop(planner).plan(grid, start, goal, heading, max_steps=len(r.actions) // 2), short)
    assert "" in reasons  # some runs reach the goal


def test_every_ending_is_met(model):
    """The comparison above is not vacuous: over the settings the runs end in success, on the
    replan limit, as ``stuck`` and on the step budget, with recoveries."""
    seen, recoveries = set(), 0
    for settings in SETTINGS:
        planner = GlobalLocalPlanner(model, **settings)
        for seed, grid in enumerate(MAPS.values()):
            for start, goal, heading in random_pairs(grid, 6, seed=seed):
                r = planner.plan(grid, start, goal, heading)
                seen.add(r.reason.split(":")[0])
                recoveries += r.recoveries
                short = planner.plan(grid, start, goal, heading, max_steps=len(r.actions) // 2)
                seen.add(short.reason.split(":")[0])
    assert seen == {"", "replans", "step budget", "stuck"} and recoveries > 0


@given(grids_with_pair(max_side=20), st.integers(1, 12), st.sampled_from(list(WaypointRule)))
def test_the_compiled_waypoint_rule_is_the_python_one(case, spacing, rule):
    grid, a, b = case
    found = astar(grid, a, b)
    if not found.success or len(found.path) < 2:
        return
    route = found.path
    cells = np.array(route, dtype=np.int64)
    room = clearance(grid.free)
    code = int(WaypointCode[rule.name])
    for at in range(len(route) - 1):
        want = python_next_waypoint(rule, route, at, spacing, grid.free, room)
        assert next_waypoint(code, cells, at, spacing, grid.free, room) == want


def test_the_entered_poses_are_forgotten_leg_by_leg(model):
    """Each leg clears only the poses it entered, and the table is empty after a run (the next
    run's legs count their poses from zero, as a fresh table would)."""
    planner = GlobalLocalPlanner(model)
    grid = MAPS["maze"]
    for start, goal, heading in random_pairs(grid, 4, seed=3):
        planner.plan(grid, start, goal, heading)
        memory = planner.local._memory
        assert memory is not None
        assert (memory.seen == -1).all() and (memory.counts == 0).all()


def test_the_policy_is_kept_while_its_arrays_are_the_same(model):
    local = LearnedPlanner(copy.deepcopy(model), "hybrid")
    first = local.policy()
    assert local.policy() is first
    table = local.model.table
    table.q[0, 0] += 1.0  # in place: the kept policy reads it
    assert local.policy() is first and local.policy().q[0, 0] == table.q[0, 0]
    local.model.network = copy.deepcopy(local.model.network)  # a refitted network: new arrays
    second = local.policy()
    assert second is not first and second.w1 is not first.w1
    np.testing.assert_array_equal(second.w1, first.w1)
    table.q = table.q.copy()  # a table that grew: new arrays
    assert local.policy() is not second and local.policy().q is table.q


@pytest.mark.parametrize("known", ["full", "sensed"])
def test_a_plan_after_other_drives_on_the_same_arrays_is_unchanged(model, known):
    """The legs' entered-pose table is filled only when it may not be empty (a plan leaves it
    empty; a reactive drive on the planner's arrays does not): interleaving plans with reactive
    drives and plans on another map changes no plan."""
    grid, other = MAPS["room"], MAPS["field"]
    pairs = random_pairs(grid, 4, seed=7)
    fresh = [GlobalLocalPlanner(model, known=known).plan(grid, s, g, h) for s, g, h in pairs]
    planner = GlobalLocalPlanner(model, known=known)
    (os, og, oh), *_ = random_pairs(other, 1, seed=1)
    for (s, g, h), alone in zip(pairs, fresh, strict=True):
        planner.local.drive(grid, (s[0], s[1], h), g, 200)  # dirties the table
        _same(alone, planner.plan(grid, s, g, h))
        planner.plan(other, os, og, oh)  # leaves it empty, on arrays sized for another map
        _same(alone, planner.plan(grid, s, g, h))


def test_a_leg_at_its_cap_fails_as_a_loop_does_in_both_loops(model, monkeypatch):
    """A policy leg takes at most ``leg_cap`` steps (1,024 or more: never met by the default
    legs). With a cap of 3 most legs meet it: the run goes on as after a loop (a replan, then
    the route follower for a repeat), the compiled loop and the Python one alike, and the run
    still arrives."""
    import qnav.planners.global_local.legs as legs

    from . import gl_reference

    monkeypatch.setattr(legs, "leg_cap", lambda spacing: 3)
    monkeypatch.setattr(gl_reference, "leg_cap", lambda spacing: 3)
    planner = GlobalLocalPlanner(model, align=False)
    grid = MAPS["room"]
    capped = 0
    for start, goal, heading in random_pairs(grid, 6, seed=3):
        r = planner.plan(grid, start, goal, heading)
        _same(PythonLoop(planner).plan(grid, start, goal, heading), r)
        assert r.success
        capped += r.recoveries
    assert capped > 0  # the cap was met, and its legs were taken over
