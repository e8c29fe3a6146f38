"""The ``rule`` planner: the SCP's goal-seeking rule with no learning, in the learned planners'
drive (shield and loop breaker). By definition it is ``qlearning`` with an empty Q-table; it
never collides; it reaches goals on open ground; it runs among moving obstacles."""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from qnav.evaluate.compare import random_pairs
from qnav.evaluate.moving import evaluate_dynamic
from qnav.learn.model import Model
from qnav.learn.qlearning import TrainConfig
from qnav.learn.table import QTable
from qnav.planners.learned import LearnedPlanner, untrained_model
from qnav.planners.registry import make_moving_planner, make_planner, planner_spec
from qnav.robot import validate_path
from qnav.world.ascii import parse_ascii
from qnav.world.generators.random_field import random_field
from qnav.world.load import load_map
from qnav.world.obstacle_schedule import ObstacleSpec

PAPER = load_map("builtin:paper-20x20")
FIELD = random_field(40, 40, 0.2, seed=3, single_component=True)
OPEN = parse_ascii("\n".join(["." * 30] * 30), name="open-30x30")


@pytest.fixture(scope="module")
def model(paper_model: Model) -> Model:
    return copy.deepcopy(paper_model)


def _empty_table_qlearning(model: Model) -> LearnedPlanner:
    return LearnedPlanner(Model(QTable(), model.config), "qlearning")


@pytest.mark.parametrize("grid", [PAPER, FIELD, load_map("builtin:room-32-32-4")], ids=lambda g: g.name)
def test_rule_is_qlearning_with_an_empty_table_step_for_step(model, grid):
    rule = make_planner("rule", model)
    empty = _empty_table_qlearning(model)
    solved = 0
    for s, g, h in random_pairs(grid, 40, seed=7):
        a, b = rule.plan(grid, s, g, h), empty.plan(grid, s, g, h)
        assert a.poses == b.poses and a.actions == b.actions
        assert (a.success, a.reason, a.turns, a.loops) == (b.success, b.reason, b.turns, b.loops)
        assert a.length == b.length
        # Every step is the rule's or an escape; the table's "fallbacks" are the rule's own steps.
        assert a.decisions.table == a.decisions.network == 0 == a.fallbacks
        assert a.decisions.rule + a.decisions.escape == a.steps
        assert b.decisions.rule == a.decisions.rule and b.fallbacks == b.steps
        solved += a.success
    assert solved > 10  # a real comparison, not one of failures only


def test_rule_without_a_model_takes_the_default_settings(model):
    rule = make_planner("rule")
    assert rule.model.config == TrainConfig() and len(rule.model.table) == 0
    assert make_planner("rule", corner_cutting=True).model.config.learning.corner_cutting
    assert not planner_spec("rule").needs_model
    # The paper model's settings are the defaults but for what it learned: same runs.
    with_model = make_planner("rule", model)
    for s, g, h in random_pairs(PAPER, 15, seed=2):
        assert rule.plan(PAPER, s, g, h).poses == with_model.plan(PAPER, s, g, h).poses


def test_rule_with_a_model_follows_its_corner_rule(model):
    cut = copy.deepcopy(model)
    cut.config = dataclasses.replace(
        cut.config, learning=dataclasses.replace(cut.config.learning, corner_cutting=True)
    )
    plain, cutting = make_planner("rule", model), make_planner("rule", cut)
    pairs = random_pairs(FIELD, 30, seed=4)
    runs = [(plain.plan(FIELD, s, g, h), cutting.plan(FIELD, s, g, h)) for s, g, h in pairs]
    assert any(a.poses != b.poses for a, b in runs)
    for a, b in runs:
        if a.success:
            assert validate_path(FIELD, a.path, corner_cutting=False) is None
        if b.success:
            assert validate_path(FIELD, b.path, corner_cutting=True) is None


def test_rule_reaches_every_goal_on_open_ground():
    rule = make_planner("rule")
    for s, g, h in random_pairs(OPEN, 50, seed=1):
        r = rule.plan(OPEN, s, g, h)
        assert r.success, (s, g, h, r.reason)
        assert r.path[0] == s and r.path[-1] == g


@given(
    st.integers(4, 24),
    st.integers(4, 24),
    st.sampled_from([0.1, 0.2, 0.3, 0.4]),
    st.integers(0, 2**16),
    st.sampled_from([False, True]),
)
def test_rule_never_collides(width, height, density, seed, corner_cutting):
    grid = random_field(width, height, density, seed=seed)
    rule = LearnedPlanner(untrained_model(corner_cutting), "rule")
    for s, g, h in random_pairs(grid, 3, seed=seed, corner_cutting=corner_cutting):
        r = rule.plan(grid, s, g, h)
        assert r.collisions == 0
        assert all(grid.free[y, x] for x, y, _ in r.poses)
        assert validate_path(grid, r.path, corner_cutting=corner_cutting) is None
        assert r.success == (r.path[-1] == g and r.reason == "")


def test_rule_runs_among_moving_obstacles(model):
    pairs = random_pairs(PAPER, 6, seed=5)
    spec = ObstacleSpec(count=4, period=2, kind="mixed", size=2)
    ev = evaluate_dynamic(PAPER, ["rule", "qlearning"], pairs, spec, model=model, seed=3)
    runs = ev.results["rule"]
    assert len(runs) == 6 and all(r.moving and r.collisions == 0 for r in runs)
    assert all(r.decisions.table == r.decisions.network == 0 for r in runs)
    assert sum(r.steps for r in runs) == sum(r.decisions.rule + r.decisions.escape for r in runs)
    # Without a model, the defaults: the same runs as with the paper model (whose settings are them).
    alone = evaluate_dynamic(PAPER, ["rule"], pairs, spec, model=None, seed=3)
    assert [r.poses for r in alone.results["rule"]] == [r.poses for r in runs]
    assert make_moving_planner("rule").name == "rule"


def test_rule_needs_nothing_a_learned_planner_needs():
    assert np.isfinite(make_planner("rule").plan(OPEN, (0, 0), (29, 29), 0).length)
