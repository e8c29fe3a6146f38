"""The stopping rules by name, the presets, and a table handed to ``train`` (even an empty one)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from qnav.errors import ArgumentError
from qnav.learn.episodes import StopRule
from qnav.learn.hybrid import HybridConfig
from qnav.learn.presets import PRESETS, apply_preset
from qnav.learn.qlearning import (
    DEFAULT_PATIENCE,
    STOP_RULES,
    STOPPED_BY_CAP,
    QLearningConfig,
    TrainConfig,
    train,
)
from qnav.learn.table import QTable
from qnav.world.load import load_map

PAPER = load_map("builtin:paper-20x20")


def _config(**learning: object) -> TrainConfig:
    return TrainConfig(learning=QLearningConfig(**learning))  # type: ignore[arg-type]


def test_the_rules_by_name_and_their_patience():
    assert STOP_RULES == {"dq": StopRule.DQ, "policy": StopRule.POLICY, "states": StopRule.STATES}
    # The library's default stays the strict |dQ| test (qnav train's own default is "states").
    assert QLearningConfig().stop_rule == "dq" and QLearningConfig().stop_patience == 10
    assert QLearningConfig(stop_rule="states").stop_patience == 3
    assert QLearningConfig(stop_rule="dq", patience=4).stop_patience == 4
    assert DEFAULT_PATIENCE == {"dq": 10, "policy": 3, "states": 3}
    with pytest.raises(ArgumentError, match="stop_rule"):
        QLearningConfig(stop_rule="never")


def test_the_paper_preset_sets_the_papers_choices():
    assert set(PRESETS) == {"paper", "general"}
    config, hybrid = apply_preset("paper", TrainConfig())
    learning = config.learning
    assert (learning.epsilon, learning.stop_rule, learning.stop_patience) == (1.0, "states", 3)
    assert learning.step_budget(PAPER) == 50 * (20 + 20)
    assert (hybrid.episodes_per_cycle, hybrid.stable_cycles) == (15, 3)
    # Everything the preset does not name keeps its default.
    assert config.state == TrainConfig().state and config.reward == TrainConfig().reward
    undone = dataclasses.replace(learning, epsilon=0.2, stop_rule="dq", patience=None, steps_per_side=4)
    assert undone == QLearningConfig()
    assert apply_preset(None, TrainConfig()) == (TrainConfig(), HybridConfig())
    with pytest.raises(ArgumentError, match="known: paper"):
        apply_preset("nope", TrainConfig())


def _snapshot(table: QTable) -> tuple[int, dict[int, int]]:
    keys, best = table.greedy()
    return len(table), dict(zip(keys.tolist(), best.tolist(), strict=True))


@pytest.mark.parametrize("rule", ["policy", "states"])
def test_the_rule_stops_exactly_after_three_unchanged_episodes(rule):
    """The loop's per-episode record against snapshots of the table after every episode (taken by
    re-running the same seed with a cap one higher each time: the episodes are a prefix)."""
    config = _config(epsilon=1.0, stop_rule=rule, steps_per_side=50)
    result = train(PAPER, config, seed=4)
    assert result.converged and result.stop_rule == rule
    n = result.episodes
    new, changes = result.stats["new_states"], result.stats["policy_changes"]
    unchanged = (new == 0) & ((changes == 0) | (rule == "states"))
    # A Python reading of the rule over the loop's trace: the first run of 3 unchanged episodes.
    run, first = 0, None
    for ep, calm in enumerate(unchanged.tolist()):
        run = run + 1 if calm else 0
        if run == 3:
            first = ep + 1
            break
    assert first == n
    # The record is true to the table: snapshots after each episode of the same run.
    if rule == "policy":
        capped = dataclasses.replace(config.learning, stop_rule="dq", tolerance=1e9, patience=1 << 30)
        snaps = {}  # episodes run -> (states, greedy actions) after them
        for k in range(n - 8, n + 1):
            learning = dataclasses.replace(capped, episodes=k)
            r = train(PAPER, dataclasses.replace(config, learning=learning), seed=4)
            assert r.stats["new_states"].tobytes() == new[:k].tobytes()
            snaps[k] = _snapshot(r.table)
        # Episode ep (from 0) takes the table from snapshot ep to snapshot ep + 1.
        for ep in range(n - 8, n):
            if unchanged[ep]:
                assert snaps[ep] == snaps[ep + 1], ep
        assert not unchanged[n - 4]  # else it had stopped an episode sooner
        assert np.all(changes[-3:] == 0) and np.all(new[-3:] == 0)
    else:
        assert np.all(changes == 0)  # only the policy rule counts greedy changes


def test_dq_rule_is_the_old_test():
    result = train(PAPER, _config(stop_rule="dq"), seed=0)
    assert result.converged and result.stop_rule == "dq"
    assert np.all(result.stats["max_dq"][-10:] <= 0.05) and result.stats["max_dq"][-11] > 0.05


def test_the_cap_is_reported_as_the_stop_rule():
    result = train(PAPER, _config(episodes=5, stop_rule="dq"), seed=0)
    assert not result.converged and result.stop_rule == STOPPED_BY_CAP == "episodes"
    summary = result.summary()
    assert summary["stop_rule"] == "episodes" and summary["timeouts"] == result.timeouts
    assert result.timeouts == int(np.sum(result.stats["steps"] == 4 * 40))


def test_the_states_rule_converges_on_a_32x32_map_with_random_endpoints():
    grid = load_map("builtin:room-32-32-4")
    result = train(grid, _config(start_goal="random", stop_rule="states"), seed=0)
    assert result.converged and result.stop_rule == "states"
    assert result.episodes < QLearningConfig().episodes
    assert not train(grid, _config(start_goal="random", episodes=1500), seed=0).converged  # dq


def test_an_empty_table_given_is_the_one_trained():
    table = QTable(64)
    assert len(table) == 0 and not table
    result = train(PAPER, _config(episodes=3), seed=0, table=table)
    assert result.table is table and len(table) == result.states > 0
