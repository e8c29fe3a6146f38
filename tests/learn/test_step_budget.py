"""The environment-step budget of training (``train(step_budget=...)``, the pipeline's): it is
never exceeded, the last episode is cut exactly at it, and without one nothing changes."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from qnav.errors import ArgumentError
from qnav.learn.hybrid import train_pipeline
from qnav.learn.hybrid_config import HybridConfig
from qnav.learn.network import NetworkConfig
from qnav.learn.qlearning import STOPPED_BY_BUDGET, QLearningConfig, TrainConfig, train
from qnav.world.generators.random_field import random_field

MAPS = [random_field(12, 12, 0.2, seed=s, single_component=True) for s in range(3)]
RANDOM = TrainConfig(learning=QLearningConfig(episodes=3000, start_goal="random", epsilon=0.5))


@settings(max_examples=15, deadline=None)
@given(st.integers(min_value=0, max_value=40_000))
def test_training_spends_exactly_the_budget_or_stops_on_its_own(budget):
    r = train(MAPS, RANDOM, seed=3, step_budget=budget)
    assert r.steps <= budget
    if r.stop_rule == STOPPED_BY_BUDGET:
        assert r.steps == budget  # the last episode is cut at the budget, not before
    else:
        assert r.steps < budget and (r.converged or r.episodes == 3000)


def test_a_budget_run_is_the_prefix_of_the_unbudgeted_run():
    free = train(MAPS, RANDOM, seed=5)
    cut = train(MAPS, RANDOM, seed=5, step_budget=free.steps // 3)
    n = cut.episodes
    assert cut.stop_rule == STOPPED_BY_BUDGET and 0 < n < free.episodes
    # Every episode but the cut last one is the unbudgeted run's own, step for step.
    np.testing.assert_array_equal(cut.starts, free.starts[:n])
    np.testing.assert_array_equal(cut.stats["steps"][:-1], free.stats["steps"][: n - 1])
    assert cut.stats["steps"][-1] <= free.stats["steps"][n - 1]


def test_no_budget_and_a_budget_never_reached_give_the_same_table():
    free = train(MAPS, RANDOM, seed=2)
    roomy = train(MAPS, RANDOM, seed=2, step_budget=free.steps + 10_000)
    for a, b in zip(free.table.export(), roomy.table.export(), strict=True):
        np.testing.assert_array_equal(a, b)
    assert roomy.stop_rule == free.stop_rule


def test_a_negative_budget_is_refused():
    with pytest.raises(ArgumentError, match="step budget"):
        train(MAPS, RANDOM, step_budget=-1)


def _probe(model, grid, start, goal):
    from qnav.planners.pipeline import hybrid_probe

    return hybrid_probe(model, grid, start, goal)


@pytest.mark.slow
def test_the_pipeline_counts_its_cycles_into_the_budget():
    config = TrainConfig(learning=QLearningConfig(episodes=400, start_goal="random", stop_rule="states"))
    hybrid = HybridConfig(network=NetworkConfig(epochs=50), max_cycles=4, stable_cycles=4)
    free = train_pipeline(MAPS, config, hybrid, 1, probe_route=_probe)
    q = free.training.steps
    assert len(free.cycles) == 4 and all(c.steps > 0 for c in free.cycles)
    budget = q + free.cycles[0].steps + 5  # the second cycle is cut after 5 steps
    cut = train_pipeline(MAPS, config, hybrid, 1, probe_route=_probe, step_budget=budget)
    assert cut.training.steps == q
    assert [c.steps for c in cut.cycles] == [free.cycles[0].steps, 5]
    spent = train_pipeline(MAPS, config, hybrid, 1, probe_route=_probe, step_budget=q // 2)
    assert spent.training.steps == q // 2 and spent.cycles == []
