"""Who decided each step of a learned planner's run, and the shield's vetoes: the counts sum to the
steps, agree with a recount in Python at every recorded pose, and show the hybrid's network at
work on a map its table never saw."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from qnav.evaluate.compare import random_pairs
from qnav.learn.encoders import features, network_key
from qnav.learn.scp import seek_goal
from qnav.learn.transition import allowed, sense
from qnav.planners.global_local import GlobalLocalPlanner
from qnav.planners.learned import PLANNER_NAMES, LearnedPlanner
from qnav.planners.result import Decisions
from qnav.robot.map_arrays import MapSet
from qnav.robot.sensing import goal_distance
from qnav.world.generators.random_field import random_field
from qnav.world.load import load_map

PAPER = load_map("builtin:paper-20x20")
#: A map the test model's table never saw (it is trained on the paper map only).
UNSEEN = random_field(20, 20, 0.2, seed=11, single_component=True)
ALL_MOVING = (1 << 6) - 1


@pytest.fixture(scope="module")
def model(paper_model):
    return copy.deepcopy(paper_model)


def recount(planner: LearnedPlanner, grid, goal, result) -> Decisions:  # type: ignore[no-untyped-def]
    """Who decided each step of ``result`` and its vetoes, recomputed in Python at every recorded
    pose: the first choice from the table's row (or the network's scores, or the goal-seeking
    rule) over every moving action, then the mask, then the ranking's first allowed action
    against the action executed."""
    model, rules, table = planner.model, planner.rules(), planner.model.table
    net = {"hybrid": model.network, "ann": model.ann, "qlearning": None}[planner.name]
    view = MapSet.build([grid], model.config.learning.corner_cutting).view()
    gx, gy = goal
    counts = {"table": 0, "network": 0, "rule": 0, "escape": 0}
    vetoes = 0
    for (x, y, h), action in zip(result.poses[:-1], result.actions, strict=False):
        key, rel, _phi = sense(view, rules, x, y, h, gx, gy)
        mask = int(allowed(view, x, y, h, rel, True))
        moving = [a for a in range(6) if (mask >> a) & 1]
        row = table.row(int(key)) if planner.name != "ann" else -1
        tried_all = [a for a in range(6) if row >= 0 and table.visits[row, a] > 0]
        tried = [a for a in tried_all if a in moving]
        scores = None
        if net is not None:
            paper = network_key(rules, view, key, x, y, h, gx, gy, rel, goal_distance(x, y, gx, gy))
            scores = net.scores(features(int(paper))[None, :].astype(np.float64))[0]
        # The first choice before the mask.
        if tried_all:
            first = max(tried_all, key=lambda a: (table.q[row, a], -a))
        elif scores is not None:
            first = max(range(6), key=lambda a: (scores[a], -a))
        else:
            first = int(seek_goal(ALL_MOVING, rel))
        vetoes += not (mask >> first) & 1
        # Who ranked, and the ranking's first allowed action.
        if tried:
            who, top = "table", max(tried, key=lambda a: (table.q[row, a], -a))
        elif scores is not None:
            who, top = "network", max(moving, key=lambda a: (scores[a], -a))
        else:
            who, top = "rule", int(seek_goal(mask, rel))
        counts["escape" if action != top else who] += 1
    return Decisions(**counts, vetoes=vetoes)


@pytest.mark.parametrize("kind", PLANNER_NAMES)
def test_the_drive_counts_what_a_python_recount_finds(model, kind):
    planner = LearnedPlanner(model, kind)
    vetoed = 0
    for grid in (PAPER, UNSEEN):
        for s, g, h in random_pairs(grid, 6, seed=3):
            result = planner.plan(grid, s, g, h, max_steps=30)  # a short run
            d = result.decisions
            assert d is not None and d.route is None
            assert d == recount(planner, grid, g, result), (grid.name, s, g)
            assert d.escape == result.loops
            vetoed += d.vetoes
    assert vetoed > 0  # the recount is tested on vetoes, not only on zeros


@pytest.mark.parametrize("kind", PLANNER_NAMES)
def test_decisions_sum_to_the_steps_and_to_one(model, kind):
    planner = LearnedPlanner(model, kind)
    for grid in (PAPER, UNSEEN):
        for s, g, h in random_pairs(grid, 8, seed=4):
            r = planner.plan(grid, s, g, h)
            assert r.decisions is not None and r.decisions.steps == r.steps
            shares = r.decisions.shares()
            assert set(shares) == {"table", "network", "rule", "escape"}
            assert math.isclose(sum(shares.values()), 1.0)
            d = r.to_dict()
            assert d["decisions"] == shares and d["decision_steps"] == r.decisions.counts()
            assert d["shield_vetoes"] == {"count": r.decisions.vetoes, "share": r.decisions.veto_share()}
            # Each planner decides only by what it has.
            if kind == "ann":
                assert r.decisions.table == r.decisions.rule == 0
            if kind == "qlearning":
                assert r.decisions.network == 0
            if kind == "hybrid":
                assert r.decisions.rule == 0
            assert r.decisions.network + r.decisions.rule <= r.fallbacks or kind == "ann"


def test_on_a_map_its_table_never_saw_the_hybrid_uses_its_network(model):
    planner = LearnedPlanner(model, "hybrid")
    total = Decisions()
    for s, g, h in random_pairs(UNSEEN, 10, seed=5):
        total = total + planner.plan(UNSEEN, s, g, h).decisions
    shares = total.shares()
    assert shares["network"] > 0 and shares["table"] > 0
    assert math.isclose(sum(shares.values()), 1.0)


def test_global_local_counts_its_route_follower_apart(model):
    planner = GlobalLocalPlanner(model, spacing=1, align=False, stall_budget=None, shortest=False)
    # A drive that stalls twice from the same pose: the route follower takes it (2 steps). The
    # query is tests/planners/test_global_local.py's SHUTTLE, where the policy circles the goal
    # (with no turn toward each waypoint first and detours allowed; with either rule, the policy
    # never stalls twice there).
    field = load_map("builtin:random-64-64-20")
    r = planner.plan(field, (1, 5), (58, 18), 3)
    d = r.decisions
    assert r.recoveries == 1 and d is not None and d.route == r.recovery_steps > 0
    assert d.steps == r.steps and math.isclose(sum(d.shares().values()), 1.0)
    assert d.table + d.network + d.escape == r.steps - r.recovery_steps and d.rule == 0
    assert r.to_dict()["decision_steps"]["route"] == r.recovery_steps


def test_planners_without_a_policy_have_no_decisions():
    from qnav.planners.registry import make_planner

    r = make_planner("astar").plan(PAPER, (1, 18), (18, 1))
    assert r.decisions is None and "decisions" not in r.to_dict() and "shield_vetoes" not in r.to_dict()
