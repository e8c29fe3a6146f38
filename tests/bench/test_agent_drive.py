"""The shared drive of ``qnav bench rl``: with the hybrid planner's ranking and the loop breaker on
it is the hybrid planner's own drive, run for run; with it off the first-ranked action is always
taken; the shield holds for any ranking."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from qnav.bench.agent_drive import drive, planner_ranker, score_ranker
from qnav.evaluate.compare import random_pairs
from qnav.learn.model import load_model
from qnav.learn.qlearning import TrainConfig
from qnav.planners.learned import LearnedPlanner, check_query
from qnav.robot.map_arrays import MapSet
from qnav.world.generators.random_field import random_field

FIELD = random_field(24, 24, 0.25, seed=7, single_component=True)
VIEW = MapSet.build([FIELD], False).view()
PAIRS = random_pairs(FIELD, 25, seed=3)


@pytest.mark.parametrize("kind", ["hybrid", "rule"])
def test_with_the_breaker_on_it_is_the_planners_own_drive(kind):
    # The shared drive has the loop breaker only: the planner's cell memory and hopeless window off.
    model = load_model("builtin:general") if kind == "hybrid" else None
    planner = LearnedPlanner(model, kind, cell_memory=False, stale_sides=None)
    ranker = planner_ranker(planner)
    escapes = 0
    for s, g, h in PAIRS:
        ours = planner.plan(FIELD, s, g, h)
        _, _, budget = check_query(FIELD, s, g, planner.steps_per_side)
        out = drive(VIEW, ranker, s, h, g, budget, escape=True)
        assert (out.success, out.steps, out.escapes) == (ours.success, ours.steps, ours.loops)
        if out.success:
            assert out.length == pytest.approx(ours.length)
        escapes += out.escapes
    assert escapes > 0  # the breaker had work to do on this field


def test_with_the_breaker_off_a_spinning_agent_loops_and_with_it_on_it_escapes():
    spin = lambda view, x, y, h, gx, gy, mask: sorted(  # noqa: E731
        (a for a in range(6) if (mask >> a) & 1), key=lambda a: a != 2
    )
    s, g, h = PAIRS[0]
    off = drive(VIEW, spin, s, h, g, 500, escape=False)
    assert not off.success and off.reason == "loop" and off.escapes == 0
    on = drive(VIEW, spin, s, h, g, 500, escape=True)
    assert on.escapes > 0 and on.steps > off.steps


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(-10, 10), min_size=7, max_size=7), st.integers(0, len(PAIRS) - 1), st.booleans())
def test_any_scores_drive_without_collision_within_the_budget(scores, i, escape):
    import numpy as np

    ranker = score_ranker(TrainConfig().rules(), lambda obs: np.array(scores))
    s, g, h = PAIRS[i]
    out = drive(VIEW, ranker, s, h, g, 200, escape=escape)  # a collision would raise
    assert out.steps <= 200 and (out.success or out.reason in ("loop", "step budget"))
    assert escape or out.escapes == 0
