"""The paper's whole pipeline: Q-learning to convergence, the networks on the converged table,
the hybrid cycles and their stopping rule, the ANN-only network, and the two datasets."""

from __future__ import annotations

import dataclasses
import json
import math
from collections import defaultdict

import numpy as np
import pytest

from qnav.errors import ArgumentError
from qnav.learn.hybrid import CycleRecord, HybridConfig, rule_dataset, table_dataset, train_pipeline
from qnav.learn.network import RULES, NetworkConfig
from qnav.learn.qlearning import QLearningConfig, TrainConfig, train
from qnav.learn.scp import allowed_mask, seek_goal
from qnav.learn.state import StateConfig, encode, features, features_batch
from qnav.planners.learned import LearnedPlanner
from qnav.planners.pipeline import hybrid_probe, run_pipeline
from qnav.robot import Heading, Pose
from qnav.robot.sensing import bearing, window_masks
from qnav.world.generators.random_field import random_field
from qnav.world.load import load_map

PAPER = load_map("builtin:paper-20x20")
FAST = HybridConfig(max_cycles=4, network=NetworkConfig(epochs=60))
CYCLE_FIELDS = (
    "cycle",
    "episodes",
    "new_states",
    "max_dq",
    "policy_changes",
    "route_success",
    "route_length",
    "agreement",
    "unchanged",
    "steps",
)
HEADING_BITS = ~(np.int64(7) << 32)


@pytest.fixture(scope="module")
def pipeline():
    return run_pipeline(PAPER, hybrid=FAST, seed=0)


@pytest.fixture(scope="module")
def pipeline_again():
    return run_pipeline(PAPER, hybrid=FAST, seed=0)


def weights(net):
    return [getattr(net, n).tobytes() for n in ("w1", "b1", "w2", "b2")]


# -- run_pipeline --------------------------------------------------------------------------------


def test_training_converges_without_collisions_on_the_paper_map(pipeline):
    t = pipeline.training
    assert t.converged and t.training_collisions == 0
    assert t.episodes < QLearningConfig().episodes
    assert np.all(t.starts[:, [0, 1, 3, 4]] == [1, 18, 18, 1])  # the map's S and G
    assert pipeline.probe == ((1, 18), (18, 1))


def test_agreements_of_both_rules_and_of_the_ann_are_reported(pipeline):
    assert set(pipeline.agreement) == set(RULES)
    _, y = table_dataset(pipeline.training.table, "paper")
    for rule, a in pipeline.agreement.items():
        for value in (a.train, a.held_out, a.all):
            assert value is not None and 0.0 <= value <= 1.0, rule
        assert a.states == len(y) and a.confusion.sum() == len(y)
        assert a.matches == int(np.trace(a.confusion))
        # Far above a uniform guess among six actions (1/6); with 60 epochs both rules stay
        # near the share of the commonest label (forward, about a third), not above it.
        assert a.all >= 0.25
    assert 0.0 <= pipeline.ann_agreement <= 1.0
    # The ANN-only net is trained on a rule of the mask and bearing; it learns much of it.
    assert pipeline.ann_agreement >= 0.4


def test_cycles_are_recorded_with_their_fields(pipeline):
    cycles = pipeline.cycles
    assert 1 <= len(cycles) <= FAST.max_cycles
    assert [c.cycle for c in cycles] == list(range(1, len(cycles) + 1))
    assert tuple(f.name for f in dataclasses.fields(CycleRecord)) == CYCLE_FIELDS
    last_route = None
    for c in cycles:
        assert c.episodes == FAST.episodes_per_cycle
        assert c.steps >= c.episodes  # every episode takes at least one step
        assert c.new_states >= 0 and c.policy_changes >= 0 and c.max_dq >= 0.0
        assert 0.0 <= c.agreement <= 1.0
        assert isinstance(c.route_success, bool)
        assert math.isfinite(c.route_length) == c.route_success
        same_route = (
            last_route is not None
            and last_route[0] == c.route_success
            and math.isclose(last_route[1], c.route_length)
        )
        assert c.unchanged == (c.new_states == 0 and c.policy_changes == 0 and same_route)
        last_route = (c.route_success, c.route_length)
    assert not cycles[0].unchanged  # nothing to compare the first route with
    # The cycles added exactly the states they report to the converged table.
    assert len(pipeline.model.table) == pipeline.training.states + sum(c.new_states for c in cycles)
    summary = pipeline.summary()
    assert summary["states"] == pipeline.training.states
    assert summary["states_after_cycles"] == len(pipeline.model.table)
    assert summary["cycles"] == [dataclasses.asdict(c) for c in cycles]
    json.dumps(summary)  # JSON-ready


def test_the_last_cycle_route_is_what_the_final_model_plans(pipeline):
    last = pipeline.cycles[-1]
    route = LearnedPlanner(pipeline.model, "hybrid").plan(PAPER, *pipeline.probe)
    assert route.success == last.route_success
    assert route.length == last.route_length
    assert route.collisions == 0


def test_the_model_has_a_table_and_both_networks(pipeline):
    model = pipeline.model
    assert len(model.table) > 100
    assert model.network is not None and model.ann is not None
    assert model.network.rule == FAST.network.rule == "paper" and model.ann.rule == "paper"
    assert model.network.w1.shape == (FAST.network.hidden, 28) and model.ann.w2.shape == (7, 10)
    assert weights(model.network) != weights(model.ann)
    assert model.meta["seed"] == 0
    assert model.meta["training"]["states"] == pipeline.training.states
    assert [c["cycle"] for c in model.meta["cycles"]] == [c.cycle for c in pipeline.cycles]
    assert set(model.meta["agreement"]) == set(RULES)
    assert model.meta["network_config"]["epochs"] == 60


def test_the_converged_table_is_kept_apart_from_the_cycles(pipeline):
    """``training`` reports the convergence; the cycles go on with a copy in the model."""
    assert pipeline.training.table is not pipeline.model.table
    keys = pipeline.training.table.export()[0]
    mkeys = pipeline.model.table.export()[0]
    assert set(keys.tolist()) <= set(mkeys.tolist())
    assert len(keys) == pipeline.training.states


def test_the_same_seed_gives_the_same_pipeline(pipeline, pipeline_again):
    a, b = pipeline, pipeline_again
    for x, y in zip(a.model.table.export(), b.model.table.export(), strict=True):
        assert x.dtype == y.dtype and x.tobytes() == y.tobytes()
    assert weights(a.model.network) == weights(b.model.network)
    assert weights(a.model.ann) == weights(b.model.ann)
    assert [dataclasses.asdict(c) for c in a.cycles] == [dataclasses.asdict(c) for c in b.cycles]
    assert {r: x.to_dict() for r, x in a.agreement.items()} == {
        r: x.to_dict() for r, x in b.agreement.items()
    }
    assert a.ann_agreement == b.ann_agreement and a.stable == b.stable


def check_stability(result, hybrid):
    k = hybrid.stable_cycles
    flags = [c.unchanged for c in result.cycles]
    if result.stable:
        assert len(flags) >= k and all(flags[-k:])
        # It stopped at the first run of k unchanged cycles, not later.
        assert not any(all(flags[i : i + k]) for i in range(len(flags) - k))
    else:
        assert len(flags) == hybrid.max_cycles
        assert not any(all(flags[i : i + k]) for i in range(len(flags) - k + 1))


def test_stability_logic_of_the_default_pipeline(pipeline):
    check_stability(pipeline, FAST)


def test_the_probe_route_is_the_callers_and_decides_the_cycles(pipeline):
    # The learning layer drives no planner: each cycle calls the probe it is given, once, with
    # that cycle's model, on the first map between the probe's ends; the hybrid probe is what
    # qnav.planners.pipeline passes, so the same seed gives the same cycles.
    calls = []

    def probe(model, grid, start, goal):
        calls.append((model.network is not None, grid.name, start, goal))
        return hybrid_probe(model, grid, start, goal)

    again = train_pipeline(PAPER, hybrid=FAST, seed=0, probe_route=probe)
    assert calls == [(True, PAPER.name, *pipeline.probe)] * len(pipeline.cycles)
    assert again.cycles == pipeline.cycles and weights(again.model.network) == weights(pipeline.model.network)

    class Never:  # a probe that never arrives: no cycle is calm, so all of them run
        success, length, cells = False, math.inf, []

    stuck = train_pipeline(PAPER, hybrid=FAST, seed=0, probe_route=lambda *_: Never())
    assert len(stuck.cycles) == FAST.max_cycles and not any(c.route_success for c in stuck.cycles)


def test_learning_imports_no_planner():
    import subprocess
    import sys

    code = "import sys, qnav.learn.hybrid; print(any(m.startswith('qnav.planners') for m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_two_calm_cycles_end_the_cycles_early():
    hybrid = dataclasses.replace(FAST, stable_cycles=2, max_cycles=6)
    result = run_pipeline(PAPER, hybrid=hybrid, seed=0)
    check_stability(result, hybrid)
    assert result.stable and len(result.cycles) < hybrid.max_cycles
    assert result.cycles[-1].unchanged and result.cycles[-2].unchanged


@pytest.mark.parametrize(
    "changes",
    [
        {"episodes_per_cycle": 0},
        {"cycle_epochs": 0},
        {"stable_cycles": 0},
        {"max_cycles": 0},
        {"ann_samples": 9},
    ],
)
def test_hybrid_config_validation(changes):
    with pytest.raises(ArgumentError, match="hybrid config"):
        HybridConfig(**changes)


# -- table_dataset -------------------------------------------------------------------------------


def test_table_dataset_paper_is_the_greedy_table(pipeline):
    table = pipeline.training.table
    x, y = table_dataset(table, "paper")
    keys, best = table.greedy()
    ok = best >= 0
    assert 0 < ok.sum() <= len(keys)
    assert x.dtype == np.float64 and x.shape == (int(ok.sum()), 28)
    assert np.array_equal(x, features_batch(keys[ok]).astype(np.float64))
    assert np.array_equal(y, best[ok]) and y.dtype == np.int64
    assert np.all((y >= 0) & (y < 6))


def test_table_dataset_paper_heading_drops_the_heading_and_keeps_the_most_visited_label():
    config = TrainConfig(
        state=StateConfig(encoder="paper-heading"),
        learning=QLearningConfig(episodes=300, start_goal="random", tolerance=0.0),
    )
    table = train(random_field(12, 12, 0.2, seed=3, single_component=True), config, seed=1).table
    x, y = table_dataset(table, "paper-heading")
    keys, best = table.greedy()
    _, _, visits = table.export()
    assert np.any(keys >> 32)  # the table really has headings in its keys
    chosen: dict[int, tuple[int, int, int]] = {}  # paper key -> (visits, -full key, label)
    for k, a, n in zip(keys.tolist(), best.tolist(), visits.sum(axis=1).tolist(), strict=True):
        if a < 0:
            continue
        cand = (n, -k, a)
        pk = k & int(HEADING_BITS)
        if pk not in chosen or cand > chosen[pk]:
            chosen[pk] = cand
    paper_keys = sorted(chosen)
    assert len(paper_keys) < int((best >= 0).sum())  # several headings did collapse
    assert len(y) == len(paper_keys)  # one row per paper key
    assert np.array_equal(x, features_batch(np.array(paper_keys, dtype=np.int64)).astype(np.float64))
    assert y.tolist() == [chosen[k][2] for k in paper_keys]
    assert len({tuple(r) for r in x.tolist()}) == len(y)


def test_table_dataset_refuses_the_full_encoder():
    config = TrainConfig(
        state=StateConfig(encoder="full"), learning=QLearningConfig(episodes=20, start_goal="random")
    )
    table = train(random_field(8, 8, 0.1, seed=0, single_component=True), config, seed=0).table
    with pytest.raises(ArgumentError, match="full"):
        table_dataset(table, "full")


def test_pipeline_refuses_the_full_encoder():
    config = TrainConfig(
        state=StateConfig(encoder="full"), learning=QLearningConfig(episodes=20, start_goal="random")
    )
    with pytest.raises(ArgumentError, match="full"):
        run_pipeline(random_field(8, 8, 0.1, seed=0, single_component=True), config, FAST, seed=0)


# -- rule_dataset ---------------------------------------------------------------------------------


def rule_labels_by_features(grid, config):
    """For every pose and goal of ``grid``: the goal-seeking rule's label of the sensed SCP mask
    and bearing, grouped by the paper's 28 values."""
    win = window_masks(grid.free)
    de, ae = np.asarray(config.state.distance_edges), np.asarray(config.state.angle_edges)
    cells = [(int(c[0]), int(c[1])) for c in grid.free_cells()]
    labels: dict[tuple[int, ...], set[int]] = defaultdict(set)
    for x, y in cells:
        for h in range(8):
            for gx, gy in cells:
                if (gx, gy) == (x, y):
                    continue
                m = allowed_mask(grid, Pose(x, y, Heading(h)), (gx, gy))
                bits = sum(int(v) << a for a, v in enumerate(m))
                key = int(encode(0, win[y, x], x, y, h, gx, gy, grid.width, grid.height, de, ae))
                labels[tuple(features(key).tolist())].add(int(seek_goal(bits, bearing(x, y, h, gx, gy))))
    return labels


def test_rule_dataset_labels_are_the_goal_seeking_rule_of_the_sensed_state():
    grid = random_field(9, 9, 0.25, seed=1, single_component=True)
    config = TrainConfig()
    x, y = rule_dataset([grid], config, samples=400, seed=0)
    assert x.shape == (len(y), 28) and x.dtype == np.float64 and y.dtype == np.int64
    assert 0 < len(y) <= 400
    assert len({tuple(r) for r in x.tolist()}) == len(y)  # distinct states
    assert np.all((y >= 0) & (y < 6))
    possible = rule_labels_by_features(grid, config)
    unique = 0
    for row, label in zip(x.astype(np.int64).tolist(), y.tolist(), strict=True):
        options = possible[tuple(row)]
        assert label in options, (row, label, options)
        unique += len(options) == 1
    assert unique >= len(y) // 2  # most samples have exactly one possible label: a sharp check
    # Forward only when the goal is within 45 degrees, so only at angle levels 0-2.
    assert np.all(x[y == 0, 27] <= 2)
    assert np.any(y == 0) and np.any(y > 0)
    again = rule_dataset([grid], config, samples=400, seed=0)
    assert np.array_equal(again[0], x) and np.array_equal(again[1], y)
    other = rule_dataset([grid], config, samples=400, seed=1)
    assert not np.array_equal(other[0], x)


def test_rule_dataset_draws_from_every_map():
    grids = [random_field(8, 8, 0.2, seed=s, single_component=True) for s in range(2)]
    x, y = rule_dataset(grids, TrainConfig(), samples=200, seed=2)
    assert len(y) == 200
    sets = [rule_labels_by_features(g, TrainConfig()) for g in grids]
    homes = [sum(tuple(r) in s for r in x.astype(np.int64).tolist()) for s in sets]
    assert all(h > 0 for h in homes)
    for row, label in zip(x.astype(np.int64).tolist(), y.tolist(), strict=True):
        assert any(label in s.get(tuple(row), ()) for s in sets)


def test_table_dataset_keeps_the_most_visited_states_when_capped(pipeline):
    from qnav.learn.state import features_batch

    table = pipeline.training.table
    _, y_all = table_dataset(table, "paper")
    x, y = table_dataset(table, "paper", max_states=50)
    assert len(y) == 50 < len(y_all)
    keys, best = table.greedy()
    _, _, visits = table.export()
    ok = best >= 0
    weight = {
        tuple(f): int(v)
        for f, v in zip(features_batch(keys[ok]).tolist(), visits[ok].sum(axis=1), strict=True)
    }
    kept = {tuple(r) for r in x.astype(int).tolist()}
    dropped = set(weight) - kept
    assert min(weight[k] for k in kept) >= max(weight[k] for k in dropped)
