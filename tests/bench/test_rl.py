"""``qnav bench rl``: the same maps for every agent, unseen maps that are not training maps, the
CLI's refusals, and a ``--quick`` run of all four agents (the ``rl`` extra)."""

from __future__ import annotations

import json

import pytest

from qnav.bench.rl import (
    AGENTS,
    MIN_SEEDS,
    RATIO_BOUNDS,
    RLBenchConfig,
    Run,
    seed_interval,
    set_common,
    training_maps,
    unseen_maps,
)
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
        (["--escape", "sometimes"], "--escape"),
    ],
)
def test_bad_options_exit_2_naming_the_option(argv, fault, capsys):
    assert main(["bench", "rl", "--quick", "--agents", "qnav-hybrid", *argv]) == 2
    assert fault in capsys.readouterr().err


def test_the_general_regime_trains_on_the_general_presets_maps():
    from qnav.learn.presets import preset_maps

    config = RLBenchConfig(regime="general", steps=1000)
    assert [g.digest() for g in training_maps(config, 1)] == [g.digest() for g in preset_maps("general", 1)]
    assert not {g.digest() for g in unseen_maps(config)} & {g.digest() for g in training_maps(config, 0)}


def _run(agent: str, ratios: list[float | None]) -> Run:
    return Run(agent, 0, True, 0, 0.0, len(ratios), 0, None, None, 0.0, 0.0, ratios=ratios)


def test_the_general_regime_without_qnav_needs_a_budget():
    from qnav.errors import ArgumentError

    with pytest.raises(ArgumentError, match="--steps"):
        RLBenchConfig(regime="general", agents=("ppo",)).check()
    RLBenchConfig(regime="general", agents=("ppo",), steps=1000).check()


def test_common_lengths_are_over_the_pairs_every_agent_solved():
    a = _run("a", [1.0, 1.2, None, 1.4, 2.0])
    b = _run("b", [1.1, None, 1.3, 1.5, 3.0])
    set_common([a, b])  # pairs 0, 3 and 4 are common
    assert a.length_ratio_common == 1.4 and b.length_ratio_common == 1.5
    c = _run("c", [None, 1.0, None, None, None])
    set_common([a, b, c])
    assert a.length_ratio_common is None and c.length_ratio_common is None


def test_fewer_than_three_seeds_give_no_interval():
    two = seed_interval([0.5, 0.7])
    assert two.mean == pytest.approx(0.6) and not two.known and "seeds" in two.method
    three = seed_interval([0.5, 0.7, 0.6], bounds=(0.0, 1.0))
    assert three.known and three.n == MIN_SEEDS and three.lo < 0.6 < three.hi


def test_a_length_ratio_interval_stays_inside_its_range():
    """Three spread seeds: Student's t reaches below 0, which no length ratio can be."""
    samples = [0.1, 0.2, 3.0]
    assert seed_interval(samples).lo < 0
    clipped = seed_interval(samples, bounds=RATIO_BOUNDS)
    assert clipped.known and clipped.lo == 0.0 and clipped.hi == seed_interval(samples).hi


@pytest.mark.slow
def test_quick_run_trains_and_judges_every_agent_on_one_budget(capsys):
    pytest.importorskip("torch")
    pytest.importorskip("sb3_contrib")
    assert main(["bench", "rl", "--quick", "--steps", "3000", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["config"]["size"] == [12, 12] and out["config"]["pairs"] == 10
    assert out["config"]["escape"] == "both" and out["config"]["steps"] == 3000
    rows = {(a["agent"], a["escape"]): a for a in out["agents"]}
    assert set(rows) == {(name, e) for name in AGENTS for e in ("on", "off")}
    for (name, escape), a in rows.items():
        (run,) = a["runs"]
        assert run["pairs"] == 10 and 0 <= run["successes"] <= 10 and run["escape"] == escape
        assert a["train_seconds"] > 0 and a["seconds_per_plan"] > 0
        assert a["success_rate"]["lo"] is None and a["success_rate"]["n"] == 1  # one seed: no interval
        assert "mean" in a["length_ratio_common"]
        if escape == "off":
            assert run["escape_share"] == 0
        if name == "qnav-hybrid":
            assert run["train_steps"] == 3000  # the budget, spent exactly, stops its learner
        else:
            assert 3000 <= run["train_steps"] < 3000 + 2048 * 2  # SB3 runs whole rollouts
    hybrid = rows["qnav-hybrid", "on"]["runs"][0]
    assert hybrid["length_ratio_median"] is None or hybrid["length_ratio_median"] >= 1.0


def test_the_general_presets_observations_lie_in_the_environments_space():
    import numpy as np

    from qnav.bench.rl_agents import settings
    from qnav.env import GridNavEnv
    from qnav.learn.presets import preset_maps

    env = GridNavEnv(preset_maps("general", 0)[0], config=settings("general")[0])
    seen = []
    for i in range(100):
        obs, info = env.reset(seed=i)
        for _ in range(20):
            seen.append(obs)
            assert env.observation_space.contains(obs)
            obs, _, done, _, info = env.step(int(np.flatnonzero(info["action_mask"])[-1]))
            if done:
                break
    assert np.max(seen, axis=0)[27] >= 6  # the signed bearing's levels past the paper's 6
