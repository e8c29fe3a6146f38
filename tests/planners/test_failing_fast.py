"""Failing fast and the cell memory of the learned planners' drive (:mod:`qnav.planners.drive`):
a run that can never arrive ends early as ``hopeless``; the hopeless-run window never ends a run
that would have arrived; and the memory changes only escapes."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from qnav.evaluate.compare import random_pairs
from qnav.learn.model import load_model
from qnav.planners.learned import MIN_STALE, LearnedPlanner
from qnav.world.generators.random_field import random_field
from qnav.world.load import load_map


@pytest.fixture(scope="module")
def general():
    return load_model("builtin:general")


def test_a_trapped_run_ends_hopeless_sooner_with_its_reason(general):
    grid = load_map("builtin:u-trap")  # 24x15: the window is 2 * 39 steps
    # With the cell memory on, a run can go round the trap long before a pose repeats too often.
    # Which pairs do depends on the model, so the seeded pairs are searched for them.
    fast = LearnedPlanner(general, "hybrid", cell_memory=True)
    slow = LearnedPlanner(general, "hybrid", cell_memory=True, stale_sides=None)
    ended = 0
    for s, g, h in random_pairs(grid, 60, seed=0):
        quick = fast.plan(grid, s, g, h, max_steps=1000)
        if not quick.reason.startswith("hopeless"):
            continue
        ended += 1
        full = slow.plan(grid, s, g, h, max_steps=1000)
        assert not quick.success and quick.reason.startswith("hopeless: 78 steps without a new cell")
        assert quick.to_dict()["reason"].split(":")[0] == "hopeless"
        assert not full.success and not full.reason.startswith("hopeless")
        assert quick.steps < full.steps  # the same drive, ended sooner
        assert quick.poses == full.poses[: quick.steps + 1]
    assert ended >= 1


def test_the_window_scales_with_the_map_and_has_a_floor():
    planner = LearnedPlanner(None, "rule")
    assert planner.stale_steps(256, 256) == 1024
    assert planner.stale_steps(6, 6) == MIN_STALE
    assert LearnedPlanner(None, "rule", stale_sides=None).stale_steps(256, 256) is None


@settings(max_examples=12, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    density=st.floats(0.1, 0.35),
    kind=st.sampled_from(["hybrid", "rule"]),
    memory=st.booleans(),
)
def test_the_hopeless_window_never_ends_a_run_that_would_arrive(general, seed, density, kind, memory):
    grid = random_field(24, 24, density, seed=seed, single_component=True)
    model = general if kind == "hybrid" else None
    on = LearnedPlanner(model, kind, cell_memory=memory)
    off = LearnedPlanner(model, kind, cell_memory=memory, stale_sides=None)
    for s, g, h in random_pairs(grid, 8, seed=seed):
        a, b = on.plan(grid, s, g, h), off.plan(grid, s, g, h)
        if b.success:
            assert a.success and a.poses == b.poses
        else:  # the same failure, or the same drive ended sooner as hopeless
            sooner = a.reason.startswith("hopeless") and a.poses == b.poses[: a.steps + 1]
            assert a.reason == b.reason or sooner


def test_the_memory_changes_only_escapes(general):
    grid = random_field(32, 32, 0.25, seed=11, single_component=True)
    with_memory = LearnedPlanner(general, "hybrid", cell_memory=True, stale_sides=None)
    without = LearnedPlanner(general, "hybrid", cell_memory=False, stale_sides=None)
    changed = 0
    for s, g, h in random_pairs(grid, 30, seed=2):
        a, b = with_memory.plan(grid, s, g, h), without.plan(grid, s, g, h)
        if b.loops == 0:  # no escape: the policy's own steps, memory or not
            assert a.poses == b.poses
        changed += a.poses != b.poses
    assert changed > 0  # and where there were escapes it steered some runs elsewhere
