"""``qnav bench rl``: the same maps for every agent, unseen maps that are not training maps, the
CLI's refusals, and a ``--quick`` run of all four agents (the ``rl`` extra)."""

from __future__ import annotations

import json

import pytest

from qnav.bench.rl import AGENTS, RLBenchConfig, training_maps, unseen_maps
from qnav.cli.main import main


def test_unseen_maps_are_not_training_maps_and_the_seeds_draw_new_training_maps():
    config = RLBenchConfig(train_maps=3, eval_maps=3, size=(12, 12))
    unseen = {g.digest() for g in unseen_maps(config)}
    seen = {g.digest() for seed in (0, 1) for g in training_maps(config, seed)}
    assert len(unseen) == 3 and len(seen) == 6
    assert not unseen & seen
    assert [g.digest() for g in training_maps(config, 0)] == [g.digest() for g in training_maps(config, 0)]


@pytest.mark.parametrize(
    ("argv", "fault"),
    [
        (["--agents", "ppo", "ppo"], "--agents"),
        (["--steps", "5"], "--steps"),
        (["--pairs", "0"], "--pairs"),
        (["--size", "big"], "--size"),
        (["--density", "1.5"], "--density"),
        (["--seeds", "0"], "--seeds"),
    ],
)
def test_bad_options_exit_2_naming_the_option(argv, fault, capsys):
    assert main(["bench", "rl", "--quick", "--agents", "qnav-hybrid", *argv]) == 2
    assert fault in capsys.readouterr().err


@pytest.mark.slow
def test_quick_run_trains_and_judges_every_agent(capsys):
    pytest.importorskip("torch")
    pytest.importorskip("sb3_contrib")
    assert main(["bench", "rl", "--quick", "--steps", "500", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["config"]["size"] == [12, 12] and out["config"]["pairs"] == 10
    agents = {a["agent"]: a for a in out["agents"]}
    assert list(agents) == list(AGENTS)
    for name, a in agents.items():
        (run,) = a["runs"]
        assert run["pairs"] == 10 and 0 <= run["successes"] <= 10
        assert a["train_seconds"] > 0 and a["seconds_per_plan"] > 0
        if name != "qnav-hybrid":
            assert run["train_steps"] >= 500  # SB3 rounds up to whole rollouts
    hybrid = agents["qnav-hybrid"]["runs"][0]
    assert hybrid["train_steps"] > 10_000  # Q-learning to convergence on two fields (measured 47,585)
    assert hybrid["successes"] >= 6  # measured 9 of 10 on this unseen field
    assert hybrid["length_ratio_median"] >= 1.0  # never shorter than A*
