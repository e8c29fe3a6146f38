"""Planners among moving obstacles: no shielded robot ever collides, the blind A* does, replans and
waits are counted, and with no obstacles every robot does exactly what it does on the static map."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from qnav.env import GridNavEnv
from qnav.errors import ArgumentError
from qnav.evaluate.compare import random_pairs
from qnav.evaluate.moving import (
    DYNAMIC_PLANNERS,
    evaluate_dynamic,
    format_dynamic,
    run_dynamic,
    schedule_seed,
)
from qnav.learn.network import NetworkConfig
from qnav.learn.qlearning import QLearningConfig, TrainConfig
from qnav.planners.astar import AStar
from qnav.planners.learned import LearnedPlanner
from qnav.planners.pipeline import HybridConfig, run_pipeline
from qnav.planners.registry import SearchPlanner
from qnav.planners.replanning import run_astar, turn_toward
from qnav.planners.sensed import drive_budget
from qnav.plot.moving import OBSTACLE, ROBOT, TITLE_PX, frame_times, render_frames, replay_layouts
from qnav.robot import Action
from qnav.robot.motion import can_advance, turn_actions
from qnav.world.load import load_map
from qnav.world.obstacle_schedule import Obstacle, ObstacleSchedule, ObstacleSpec

PAPER = load_map("builtin:paper-20x20")
ROOM = load_map("builtin:empty-room")
CORRIDOR = load_map("builtin:corridor")
SPEC = ObstacleSpec(count=6, period=2, kind="mixed", size=2)


@pytest.fixture(scope="module")
def model(paper_model):
    return copy.deepcopy(paper_model)


@pytest.fixture(scope="module")
def evaluation(model):
    pairs = random_pairs(PAPER, 16, seed=2)
    return evaluate_dynamic(PAPER, DYNAMIC_PLANNERS, pairs, SPEC, model=model, seed=1)


def test_shielded_planners_never_collide_and_the_blind_one_does(model, evaluation):
    res = evaluation.results
    assert all(r.collisions == 0 for name in ("hybrid", "astar-replan") for r in res[name])
    assert sum(r.collisions for r in res["astar-once"]) >= 3  # the schedules are in the way
    assert all(r.success or r.reason.startswith("collision") for r in res["astar-once"])
    assert sum(r.success for r in res["astar-replan"]) >= 14
    assert sum(r.replans for r in res["astar-replan"]) >= 3
    # The hybrid reacts to what it senses: on some pairs it drives otherwise than on the static
    # map, and it never drives into an obstacle doing so.
    planner = LearnedPlanner(model, "hybrid")
    static = [planner.plan(PAPER, s, g, h) for s, g, h in evaluation.pairs]
    assert sum(r.path != p.path for r, p in zip(res["hybrid"], static, strict=True)) >= 3


def test_results_are_consistent_runs(evaluation):
    for name, rs in evaluation.results.items():
        for r, sched in zip(rs, evaluation.schedules, strict=True):
            assert r.planner == name and r.poses[0][:2] == sched.start
            assert len(r.poses) == r.steps + 1  # one pose per time step
            if r.success:
                assert r.poses[-1][:2] == sched.goal == r.path[-1]
                assert r.extra_length == pytest.approx(r.length - r.astar_length)
                assert r.extra_length >= -1e-9  # no robot beats the static optimum
                assert r.length_ratio == pytest.approx(r.length / r.astar_length)
            else:
                assert r.reason and r.extra_length is None and r.length_ratio is None
            for (x0, y0), (x1, y1) in zip(r.path, r.path[1:], strict=False):
                assert max(abs(x1 - x0), abs(y1 - y0)) == 1


def test_every_planner_meets_the_same_schedule_and_runs_repeat(model, evaluation):
    pairs = evaluation.pairs[:4]
    again = evaluate_dynamic(PAPER, DYNAMIC_PLANNERS, pairs, SPEC, model=model, seed=1)
    for name in DYNAMIC_PLANNERS:
        for a, b in zip(again.results[name], evaluation.results[name][:4], strict=True):
            assert a.poses == b.poses and a.reason == b.reason
    for i, sched in enumerate(evaluation.schedules):
        s, g = evaluation.pairs[i][:2]
        assert sched == SPEC.schedule(PAPER, s, g, schedule_seed(1, i), route=AStar(PAPER).plan(s, g).path)
    other = evaluate_dynamic(PAPER, ["astar-once"], pairs, SPEC, seed=2)
    assert other.schedules != again.schedules
    # The same obstacles for every robot: each run fits its pair's schedule replayed along its own
    # poses (it never stands in an obstacle; the blind robot's crash is into one), and two robots'
    # layouts agree tick by tick until an obstacle first waits for one of them, which is when the
    # robot stands where the robot-free layout puts an obstacle.
    compared = waited = 0
    for i, sched in enumerate(evaluation.schedules):
        runs = {name: evaluation.results[name][i] for name in DYNAMIC_PLANNERS}
        layouts, first_wait = {}, {}
        longest = max(len(r.poses) for r in runs.values())
        robot_free = [sched.grid.free & ~sched.free_at(t) for t in range(longest)]
        for name, r in runs.items():
            crashed = r.reason.startswith("collision")
            lay = layouts[name] = replay_layouts(sched, r.poses, collision=crashed)
            assert all(not lay[t][y, x] for t, (x, y, _h) in enumerate(r.poses))
            if crashed:
                x, y, h = r.poses[-1]
                assert not can_advance(sched.grid.free & ~lay[-1], x, y, h, False)
            end = len(r.poses) - crashed  # a crash's last frame keeps the layout it drove into
            wait = (t for t in range(1, end) if robot_free[t][r.poses[t][1], r.poses[t][0]])
            first_wait[name] = next(wait, end)
            if first_wait[name] < end:
                assert not np.array_equal(lay[first_wait[name]], robot_free[first_wait[name]])
                waited += 1
        for a in DYNAMIC_PLANNERS:
            for b in DYNAMIC_PLANNERS:
                for t in range(min(first_wait[a], first_wait[b])):
                    assert np.array_equal(layouts[a][t], layouts[b][t])
                    assert np.array_equal(layouts[a][t], robot_free[t])
                    compared += a < b and robot_free[t].any()
    assert compared > 300 and waited >= 1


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
    assert not any(c[0] == 8 and 7 <= c[1] <= 9 for c in replan.path)
    hybrid = run_dynamic("hybrid", schedule, 0, model=model)
    assert hybrid.collisions == 0
    assert not any(c[0] == 8 and 7 <= c[1] <= 9 for c in hybrid.path)


def test_astar_once_waits_for_a_first_plan_then_follows_it_blindly():
    # A blink closes the corridor two cells ahead, inside the first window, for 4 steps; a second
    # one, out of sight at the start, closes it further on from t = 8 to t = 38.
    gate = Obstacle("blink", (15, 3), on=4, off=50)
    later = Obstacle("blink", (20, 3), on=30, off=8, phase=30)
    start, goal = (13, 3), (28, 5)
    for obstacles in ((gate,), (gate, later)):
        schedule = ObstacleSchedule(CORRIDOR, start, goal, obstacles, period=1)
        replan = run_astar(schedule, heading=0, replan=True, wait_budget=40)
        once = run_astar(schedule, heading=0, replan=False, wait_budget=40)
        for run in (replan, once):  # both wait at the start until the gate opens
            assert [p[:2] for p in run.poses[:5]] == [start] * 5 and run.waits >= 4
            assert not run.reason.startswith("not connected")
        assert replan.success and replan.collisions == 0
        if len(obstacles) == 1:
            assert once.success and once.waits == 4 and once.replans == 4 and once.path == replan.path
        else:  # its first plan, followed blindly, runs into the second gate; replan waits for it
            assert once.reason == "collision: forward from (19, 3) into (20, 3)" and once.waits == 4
            assert replan.waits > 20
    closed = ObstacleSchedule(CORRIDOR, start, goal, (Obstacle("blink", (15, 3), on=500, off=5),), period=1)
    once = run_astar(closed, heading=0, replan=False)
    assert once.reason == "blocked: no path for 9 steps in a row" and once.collisions == 0
    walled = CORRIDOR.with_free(CORRIDOR.free & ~(np.arange(CORRIDOR.width) == 15)[None, :])
    for replan in (True, False):
        cut = run_astar(ObstacleSchedule(walled, start, goal), heading=0, replan=replan)
        assert cut.reason.startswith("not connected") and cut.steps == 0


@pytest.mark.slow
def test_with_corner_cutting_no_robot_beats_the_static_reference():
    config = TrainConfig(learning=QLearningConfig(episodes=2000, start_goal="random", corner_cutting=True))
    hybrid = HybridConfig(max_cycles=2, network=NetworkConfig(epochs=40), ann_samples=2000)
    cutting = run_pipeline(PAPER, config, hybrid, seed=0).model
    pairs = random_pairs(PAPER, 16, seed=2)
    shorter = [
        i
        for i, (s, g, _h) in enumerate(pairs)
        if AStar(PAPER, corner_cutting=True).plan(s, g).length < AStar(PAPER).plan(s, g).length - 1e-9
    ]
    assert len(shorter) >= 4  # pairs on which cutting corners pays
    ev = evaluate_dynamic(PAPER, DYNAMIC_PLANNERS, pairs, SPEC, model=cutting, seed=1)
    for name, rs in ev.results.items():
        for r, (s, g, _h) in zip(rs, pairs, strict=True):
            assert r.astar_length == pytest.approx(AStar(PAPER, corner_cutting=True).plan(s, g).length)
            if r.success:
                assert r.extra_length >= -1e-9, (name, r.extra_length)
    assert sum(ev.results["astar-replan"][i].success for i in shorter) >= 3
    bare = ObstacleSchedule(PAPER, pairs[shorter[0]][0], pairs[shorter[0]][1])  # no obstacles
    for replan in (True, False):
        run = run_astar(bare, replan=replan, corner_cutting=True)
        assert run.success and run.extra_length == pytest.approx(0.0)
    with pytest.raises(ArgumentError, match="differs from the model's corner rule"):
        evaluate_dynamic(PAPER, ["astar-replan"], pairs[:1], SPEC, model=cutting, corner_cutting=False)


def test_every_robot_gets_the_same_step_budget(model, evaluation):
    budget = PAPER.width + PAPER.height  # tight: some runs end on it
    ev = evaluate_dynamic(
        PAPER, DYNAMIC_PLANNERS, evaluation.pairs, SPEC, model=model, seed=1, max_steps=budget
    )
    for name in ("hybrid", "global-local", "astar-replan"):
        rs = ev.results[name]
        assert all(r.steps <= budget for r in rs)
        assert any(r.reason == f"step budget: {budget} steps without reaching the goal" for r in rs), name
    # Without one, every robot's is drive_budget: 4 steps per free cell here (more than 4 * (w + h)).
    default = drive_budget(PAPER, 4)
    assert default == 4 * PAPER.free_count > 4 * (PAPER.width + PAPER.height)
    for name in ("hybrid", "astar-replan"):
        run = run_dynamic(name, evaluation.schedules[0], model=model, max_steps=None)
        assert run.steps <= default


def test_a_loop_is_a_pose_entered_again_with_the_window_of_the_world_it_acted_in(model):
    # A robot walled in on its 8 neighbours can only turn, next to a blink (in its window's outer
    # ring) that flips every 2 ticks: the run ends on the first (pose, window) entered
    # max_revisits + 1 times, the window taken in the layout the robot acted in, as the search
    # for a fresh action judges it.
    free = ROOM.free.copy()
    free[4:7, 4:7] = False
    free[5, 5] = True
    pocket = ROOM.with_free(free)
    blink = Obstacle("blink", (7, 5), on=2, off=2)
    schedule = ObstacleSchedule(pocket, (5, 5), (13, 13), (blink,), period=1)
    planner = LearnedPlanner(model, "hybrid")
    run = planner.run(schedule, heading=0)
    assert run.reason.startswith("loop") and run.collisions == 0
    assert all(p[:2] == (5, 5) for p in run.poses) and run.steps > 8  # turned, again and again
    world = schedule.world()

    def window_of(free, x, y):
        return tuple(free[y + dy, x + dx] for dy in range(-2, 3) for dx in range(-2, 3))

    seen = {}
    expected = None
    for t, (x, y, h) in enumerate(run.poses):
        state = (x, y, h, window_of(world.free, x, y))  # the layout of time t - 1 (t = 0: its own)
        seen[state] = seen.get(state, 0) + 1
        if seen[state] > planner.max_revisits:
            expected = t
            break
        if t:  # the layout of time t, which the robot acts in next
            world.step((x, y))
    assert expected is not None and run.steps == expected
    # Counted in the layout after the obstacles' step instead, the run would have ended elsewhere.
    world, seen, after = schedule.world(), {}, None
    for t, (x, y, h) in enumerate(run.poses):
        if t:
            world.step((x, y))
        state = (x, y, h, window_of(world.free, x, y))
        seen[state] = seen.get(state, 0) + 1
        if seen[state] > planner.max_revisits:
            after = t
            break
    assert after != expected


def test_the_crash_frame_shows_the_layout_the_robot_drove_into():
    # A blink on the straight path that is there only at t = 5, when the blind robot drives into it.
    flash = Obstacle("blink", (8, 8), on=1, off=20, phase=16)
    schedule = ObstacleSchedule(ROOM, (2, 8), (13, 8), (flash,), period=1)
    once = run_astar(schedule, heading=0, replan=False)
    assert once.reason == "collision: forward from (7, 8) into (8, 8)" and len(once.poses) == 7
    layouts = replay_layouts(schedule, once.poses, collision=True)
    assert len(layouts) == len(once.poses) and layouts[-1][8, 8] and layouts[-1] is layouts[-2]
    assert not replay_layouts(schedule, once.poses)[-1][8, 8]  # a step later it is gone
    s = 12
    frames = render_frames(
        schedule, {"astar-once": once.poses}, outcomes={"astar-once": "collision"}, scale=s
    )
    img = np.asarray(frames[-1])
    top, left = 2 * (TITLE_PX + 2), 1
    assert tuple(img[top + 8 * s + 1, left + 8 * s + s // 2]) == OBSTACLE  # the crash cell, beside the cross
    assert tuple(img[top + 8 * s + s // 2, left + 7 * s + 1]) == ROBOT


def test_a_long_run_ends_on_its_verdict_within_the_frame_cap():
    flash = Obstacle("blink", (8, 8), on=1, off=20, phase=16)
    schedule = ObstacleSchedule(ROOM, (2, 8), (13, 8), (flash,), period=1)
    runs = {
        "astar-replan": run_astar(schedule, heading=4, replan=True),
        "astar-once": run_astar(schedule, replan=False),
    }
    poses = {k: r.poses for k, r in runs.items()}
    outcomes = {"astar-replan": "arrived", "astar-once": "collision"}
    assert len(poses["astar-replan"]) > 12
    capped = render_frames(schedule, poses, outcomes=outcomes, max_frames=12)
    full = render_frames(schedule, poses, outcomes=outcomes, max_frames=1000)
    assert len(capped) == 12 and len(full) == len(poses["astar-replan"]) + 8
    assert np.array_equal(np.asarray(capped[-1]), np.asarray(full[-1]))  # the same ending
    assert frame_times([30], 20)[:1] == [0] and frame_times([30], 20)[-9:] == [29] * 9
    assert len(frame_times([30], 20)) == 20 and frame_times([5], 400) == [0, 1, 2, 3, 4, *[4] * 8]
    with pytest.raises(ArgumentError, match="max_frames"):
        render_frames(schedule, poses, max_frames=3)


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
        dyn = planner.run(schedule, h)
        assert dyn.success == static.success and dyn.path == static.path
        assert dyn.poses == static.poses and dyn.steps == static.steps and dyn.turns == static.turns
        ref = astar.plan(PAPER, s, g, h)
        for replan in (True, False):
            a = run_astar(schedule, h, replan=replan)
            assert a.success and a.path == ref.path and a.length == pytest.approx(ref.length)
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
    """The hybrid drives :class:`GridNavEnv` among moving obstacles and never collides; some
    runs arrive, so it did drive among them. (With the network trained to convergence the first
    6 pairs, the test's before, give 1 arrival, so it takes 12 pairs: measured 2 arrivals, the
    bound leaves one run's margin.)"""
    planner = LearnedPlanner(model, "hybrid")
    arrived = 0
    for i, (s, g, _h) in enumerate(random_pairs(PAPER, 12, seed=7)):
        schedule = SPEC.schedule(PAPER, s, g, i, route=AStar(PAPER).plan(s, g).path)
        env = GridNavEnv(obstacles=schedule)
        obs, info = env.reset(seed=i)
        for _ in range(env.max_episode_steps):
            obs, _, terminated, truncated, info = env.step(planner.act(obs, info))
            assert not info["collision"]
            if terminated or truncated:
                break
        arrived += info["success"]
    assert arrived >= 1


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


def test_a_runs_seconds_leave_out_numbas_compilation(model, evaluation, monkeypatch):
    """Each run's ``seconds`` is its wall time less the compiling done during it: a clock that
    says every run compiled for an hour leaves nothing, a still one leaves the wall time."""
    import qnav.evaluate.moving as moving

    pairs = evaluation.pairs[:3]
    clock = iter(range(0, 10**6, 3600))
    monkeypatch.setattr(moving, "compile_seconds", lambda: float(next(clock)))
    compiled = evaluate_dynamic(PAPER, ["hybrid", "astar-replan"], pairs, SPEC, model=model, seed=1)
    assert all(r.seconds == 0.0 for rs in compiled.results.values() for r in rs)
    monkeypatch.setattr(moving, "compile_seconds", lambda: 0.0)
    still = evaluate_dynamic(PAPER, ["hybrid", "astar-replan"], pairs, SPEC, model=model, seed=1)
    assert all(r.seconds > 0.0 for rs in still.results.values() for r in rs)
