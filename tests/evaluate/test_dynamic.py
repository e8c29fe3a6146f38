"""Planners among moving obstacles: no shielded robot ever collides, the blind A* does, replans and
waits are counted, and with no obstacles every robot does exactly what it does on the static map."""

from __future__ import annotations

import math

import numpy as np
import pytest

from qnav.env import GridNavEnv
from qnav.errors import ArgumentError
from qnav.evaluate.compare import random_pairs
from qnav.evaluate.dynamic import (
    DYNAMIC_PLANNERS,
    evaluate_dynamic,
    format_dynamic,
    run_astar,
    run_dynamic,
    run_learned,
    schedule_seed,
    turn_toward,
)
from qnav.learn.hybrid import HybridConfig, run_pipeline
from qnav.learn.network import NetworkConfig
from qnav.learn.qlearning import QLearningConfig, TrainConfig
from qnav.planners.learned import LearnedPlanner
from qnav.planners.registry import SearchPlanner
from qnav.robot import Action
from qnav.robot.motion import turn_actions
from qnav.world.load import load_map
from qnav.world.obstacles import Obstacle, ObstacleSchedule, ObstacleSpec

PAPER = load_map("builtin:paper-20x20")
ROOM = load_map("builtin:empty-room")
CORRIDOR = load_map("builtin:corridor")
SPEC = ObstacleSpec(count=6, period=2, kind="mixed", size=2)


@pytest.fixture(scope="module")
def model():
    config = TrainConfig(learning=QLearningConfig(episodes=2000, start_goal="random"))
    hybrid = HybridConfig(max_cycles=2, network=NetworkConfig(epochs=40), ann_samples=2000)
    return run_pipeline(PAPER, config, hybrid, seed=0).model


@pytest.fixture(scope="module")
def evaluation(model):
    pairs = random_pairs(PAPER, 16, seed=2)
    return evaluate_dynamic(PAPER, DYNAMIC_PLANNERS, pairs, SPEC, model=model, seed=1)


def test_shielded_planners_never_collide_and_the_blind_one_does(evaluation):
    res = evaluation.results
    assert all(r.collisions == 0 for name in ("hybrid", "astar-replan") for r in res[name])
    assert sum(r.collisions for r in res["astar-once"]) >= 3  # the schedules are in the way
    assert all(r.success or r.reason.startswith("collision") for r in res["astar-once"])
    assert sum(r.success for r in res["astar-replan"]) >= 14
    assert sum(r.replans for r in res["astar-replan"]) >= 3
    assert all(r.replans == 0 and r.waits == 0 for r in res["hybrid"])


def test_results_are_consistent_runs(evaluation):
    for name, rs in evaluation.results.items():
        for r, sched in zip(rs, evaluation.schedules, strict=True):
            assert r.planner == name and r.poses[0][:2] == sched.start
            assert len(r.poses) == r.steps + 1  # one pose per time step
            if r.success:
                assert r.poses[-1][:2] == sched.goal == r.cells[-1]
                assert r.extra_length == pytest.approx(r.length - r.astar_length)
                assert r.extra_length >= -1e-9  # no robot beats the static optimum
                assert r.length_ratio == pytest.approx(r.length / r.astar_length)
            else:
                assert r.reason and r.extra_length is None and r.length_ratio is None
            for (x0, y0), (x1, y1) in zip(r.cells, r.cells[1:], strict=False):
                assert max(abs(x1 - x0), abs(y1 - y0)) == 1


def test_every_planner_meets_the_same_schedule_and_runs_repeat(model, evaluation):
    pairs = evaluation.pairs[:4]
    again = evaluate_dynamic(PAPER, DYNAMIC_PLANNERS, pairs, SPEC, model=model, seed=1)
    for name in DYNAMIC_PLANNERS:
        for a, b in zip(again.results[name], evaluation.results[name][:4], strict=True):
            assert a.poses == b.poses and a.reason == b.reason
    for i, sched in enumerate(evaluation.schedules):
        assert sched == SPEC.schedule(PAPER, *evaluation.pairs[i][:2], schedule_seed(1, i))
    other = evaluate_dynamic(PAPER, ["astar-once"], pairs, SPEC, seed=2)
    assert other.schedules != again.schedules


def test_a_schedule_that_blocks_the_path_stops_astar_once_and_makes_astar_replan_replan(model):
    # A block on the straight path, 6 cells ahead: out of the window when the plans are made.
    wall = Obstacle("blink", (8, 7), size=(1, 3), on=1000, off=1)
    schedule = ObstacleSchedule(ROOM, (2, 8), (13, 8), (wall,), period=1)
    once = run_astar(schedule, heading=0, replan=False)
    assert not once.success and once.collisions == 1 and once.reason.startswith("collision")
    assert once.poses[-1][:2] == (7, 8) and once.steps == 6  # five moves, then the crash
    assert once.length == 5.0 and once.extra_length is None
    replan = run_astar(schedule, heading=0, replan=True)
    assert replan.success and replan.collisions == 0
    assert replan.replans == 1 and replan.waits == 0 and replan.extra_length > 0
    assert not any(c[0] == 8 and 7 <= c[1] <= 9 for c in replan.cells)
    hybrid = run_dynamic("hybrid", schedule, 0, model=model)
    assert hybrid.collisions == 0
    assert not any(c[0] == 8 and 7 <= c[1] <= 9 for c in hybrid.cells)


def test_astar_replan_waits_when_no_path_exists_then_goes_on():
    # A blink closes the one-cell corridor for the first 30 steps.
    gate = Obstacle("blink", (15, 3), on=30, off=50)
    schedule = ObstacleSchedule(CORRIDOR, (1, 1), (28, 5), (gate,), period=1)
    run = run_astar(schedule, heading=0, replan=True, wait_budget=40)
    assert run.success and run.collisions == 0 and run.waits > 0
    assert run.replans >= run.waits  # each wait retried A*
    patient = run_astar(schedule, heading=0, replan=True, wait_budget=2)
    assert not patient.success and patient.reason.startswith("blocked") and patient.collisions == 0
    once = run_astar(schedule, heading=0, replan=False)
    assert once.reason.startswith("collision") and once.poses[-1][:2] == (14, 3)


def test_without_obstacles_every_robot_does_what_it_does_on_the_static_map(model):
    astar = SearchPlanner("astar")
    planner = LearnedPlanner(model, "hybrid")
    for s, g, h in random_pairs(PAPER, 8, seed=5):
        schedule = ObstacleSchedule(PAPER, s, g)
        static = planner.plan(PAPER, s, g, h)
        dyn = run_learned(planner, schedule, h)
        assert dyn.success == static.success and dyn.cells == static.cells
        assert dyn.poses == static.poses and dyn.steps == static.steps and dyn.turns == static.turns
        ref = astar.plan(PAPER, s, g, h)
        for replan in (True, False):
            a = run_astar(schedule, h, replan=replan)
            assert a.success and a.cells == ref.cells and a.length == pytest.approx(ref.length)
            assert a.steps == ref.steps and a.turns == ref.turns and a.extra_length == pytest.approx(0.0)


def test_turn_toward_takes_the_fewest_turns():
    for h in range(8):
        for want in range(8):
            heading, n = h, 0
            while heading != want:
                action = turn_toward(heading, want)
                assert action.is_turn
                heading = (heading + action.rotation) % 8
                n += 1
            assert n == turn_actions(h, want)
    assert turn_toward(3, 3) == Action.FORWARD


def test_the_learned_planner_driving_the_env_never_collides(model):
    planner = LearnedPlanner(model, "hybrid")
    arrived = 0
    for i, (s, g, _h) in enumerate(random_pairs(PAPER, 6, seed=7)):
        schedule = SPEC.schedule(PAPER, s, g, i)
        env = GridNavEnv(obstacles=schedule)
        obs, info = env.reset(seed=i)
        for _ in range(env.max_episode_steps):
            obs, _, terminated, truncated, info = env.step(planner.act(obs, info))
            assert not info["collision"]
            if terminated or truncated:
                break
        arrived += info["success"]
    assert arrived >= 2


def test_format_summary_and_errors(evaluation):
    text = format_dynamic(evaluation)
    assert all(name in text for name in DYNAMIC_PLANNERS) and "replans" in text
    s = evaluation.summary()
    assert s["astar-once"]["collisions"] > 0 and s["hybrid"]["collisions"] == 0
    assert math.isfinite(s["astar-replan"]["replans_mean"])
    d = evaluation.results["hybrid"][0].to_dict()
    assert set(d) >= {"success", "collisions", "extra_length", "replans", "poses", "path"}
    schedule = evaluation.schedules[0]
    with pytest.raises(ArgumentError, match="needs a trained model"):
        run_dynamic("hybrid", schedule)
    with pytest.raises(ArgumentError, match="cannot run among moving obstacles"):
        evaluate_dynamic(PAPER, ["dijkstra"], evaluation.pairs[:1], SPEC)
    with pytest.raises(ArgumentError, match="is not one of"):
        run_dynamic("astar", schedule)
    assert np.isfinite(evaluation.results["astar-replan"][0].astar_length)
