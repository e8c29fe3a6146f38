"""The global-local planner: A* waypoints driven by the hybrid policy. Mazes the hybrid alone
cannot solve, legal paths, replans exactly where a drive stalls, the recovery from a repeated
stall, the per-leg stall budget, the spacing option, pinned runs, bad arguments, the command
line, the large suite and the picture."""

from __future__ import annotations

import copy
import itertools
import json
import math
from dataclasses import dataclass
from importlib import resources

import numpy as np
import pytest
from matplotlib.colors import to_hex
from matplotlib.figure import Figure

from qnav.bench.suite import MapSpec, Regime, parse_suite, run_job
from qnav.cli.main import main
from qnav.errors import ArgumentError, QnavError
from qnav.evaluate.compare import random_pairs
from qnav.learn.model import Model, save_model
from qnav.learn.network import NetworkConfig
from qnav.learn.qlearning import QLearningConfig, TrainConfig
from qnav.learn.scp import allowed_actions
from qnav.planners.astar import astar
from qnav.planners.global_local import RECOVERY_ACTIONS_PER_CELL, GlobalLocalPlanner, GlobalLocalResult
from qnav.planners.global_local.recovery import follow_route
from qnav.planners.global_local.waypoints import WaypointCode, next_waypoint, visible
from qnav.planners.learned import Drive, LearnedPlanner, check_query
from qnav.planners.pipeline import HybridConfig, run_pipeline
from qnav.planners.registry import ALL_PLANNERS, make_planner
from qnav.plot.global_local import plot_global_local, zoom_window
from qnav.plot.palette import PLANNER_COLOURS
from qnav.robot import Action, Heading, Pose, path_length, step, validate_path
from qnav.world.ascii import parse_ascii
from qnav.world.generators.maze import perfect_maze
from qnav.world.load import load_map

from .gl_reference import PythonLoop, leg_stall_budget

PAPER = load_map("builtin:paper-20x20")
MAZE = load_map("builtin:maze-32-32-2")  # MovingAI maze, corridors 2 wide
FIELD = load_map("builtin:random-64-64-20")
HALL = parse_ascii("\n".join(["." * 30] * 9), name="hall-30x9")
STOP = int(Action.STOP)
#: A query whose drive shuttles (the trained network of the tests' model, fitted to early
#: stopping): at spacing 1 the policy circles the goal (58, 18) and stalls, again and again, on
#: the four cells beside it; a later replan is at (59, 18) a second time toward the same
#: waypoint, the repeat the route follower takes (without it: "stuck"). (Its figures were
#: re-recorded when the networks' fitting became mini-batches: 36 replans, 277 steps, where the
#: full-batch network made 38 and 290; the shuttle itself is the same.) Until the network was
#: trained to convergence this was the reviewer's ((61, 44), (51, 1), 3), which shuttled between
#: (61, 44) and (62, 43); the new network drives that one without a repeated stall.
SHUTTLE = ((1, 5), (58, 18), 3)


def train(episodes: int = 2000, cycles: int = 2, epochs: int = 40, seed: int = 0) -> Model:
    config = TrainConfig(learning=QLearningConfig(episodes=episodes, start_goal="random"))
    hybrid = HybridConfig(max_cycles=cycles, network=NetworkConfig(epochs=epochs), ann_samples=2000)
    return run_pipeline(PAPER, config, hybrid, seed=seed).model


@pytest.fixture(scope="module")
def model(paper_model: Model) -> Model:
    """The model of the learned planners' tests: random starts and goals on the paper map."""
    return copy.deepcopy(paper_model)


# -- the invariants of a run, leg by leg -----------------------------------------------------------


@dataclass
class Leg:
    kind: str  # "policy" (the hybrid's drive) or "recovery" (the route follower)
    pose: tuple[int, int, int]
    waypoint: tuple[int, int]
    stall_budget: int | None
    drive: Drive


class Spy:
    """Records every leg the reference loop (:mod:`.gl_reference`) runs for a planner: each
    policy drive, each turn first and each recovery, with its inputs."""

    def __init__(self, planner: GlobalLocalPlanner) -> None:
        self.legs: list[Leg] = []
        self.loop = loop = PythonLoop(planner)
        drive, follow, turn = loop.drive, loop.follow, loop.turn

        def spy_drive(grid, pose, goal, max_steps, stall_budget=None, shortest=False):  # type: ignore[no-untyped-def]
            out = drive(grid, pose, goal, max_steps, stall_budget, shortest=shortest)
            self.legs.append(Leg("policy", tuple(pose), tuple(goal), stall_budget, out))
            return out

        def spy_follow(grid, pose, cells, max_steps):  # type: ignore[no-untyped-def]
            out = follow(grid, pose, cells, max_steps)
            self.legs.append(Leg("recovery", tuple(pose), tuple(cells[-1]), None, out))
            return out

        def spy_align(grid, pose, target, max_steps):  # type: ignore[no-untyped-def]
            out = turn(grid, pose, target, max_steps)
            if out.actions:
                self.legs.append(Leg("align", tuple(pose), tuple(target), None, out))
            return out

        loop.drive, loop.follow, loop.turn = spy_drive, spy_follow, spy_align  # type: ignore[method-assign]
        self.planner = planner

    def plan(self, grid, start, goal, heading=Heading.EAST, max_steps=None) -> GlobalLocalResult:  # type: ignore[no-untyped-def]
        """The planner's (compiled) plan, after the Python reference loop planned the same query
        leg by leg into ``legs`` and gave the very same result."""
        r = self.planner.plan(grid, start, goal, heading, max_steps)
        self.legs.clear()
        assert_same(self.loop.plan(grid, start, goal, heading, max_steps), r)
        return r


def assert_same(reference: GlobalLocalResult, r: GlobalLocalResult) -> None:
    """Two results of one query agree in everything but the time they took."""
    a, b = reference.to_dict(), r.to_dict()
    a.pop("seconds"), b.pop("seconds")
    assert a == b


def check_run(
    grid, start, goal, heading, r: GlobalLocalResult, planner: GlobalLocalPlanner, legs=None
) -> None:
    """Every invariant of a run: the poses replay under the move rule from the start, the path is
    legal, the counts add up, success and failure as documented; with the ``legs`` a
    :class:`Spy` recorded, also the global side: where each replan happened and where it sent
    the robot, each leg's stall budget, and that no failed drive was ever driven again."""
    assert isinstance(r, GlobalLocalResult) and r.planner == "global-local"
    assert r.collisions == 0
    assert validate_path(grid, r.path) is None
    assert r.path[0] == start and r.poses[0] == (*start, int(heading) % 8)
    moves = r.actions[:-1] if r.success else r.actions
    pose = Pose(start[0], start[1], Heading(int(heading) % 8))
    replayed = [(pose.x, pose.y, int(pose.heading))]
    for a in moves:
        assert a != STOP
        out = step(grid, pose, Action(a))
        assert not out.collided
        pose = out.pose
        replayed.append((pose.x, pose.y, int(pose.heading)))
    assert r.poses == replayed
    cells = [start]
    for x, y, _ in r.poses[1:]:
        if (x, y) != cells[-1]:
            cells.append((x, y))
    assert r.path == cells
    assert r.steps == len(moves) and r.turns == sum(a != int(Action.FORWARD) for a in moves)
    assert r.route == astar(grid, start, goal).path
    if r.waypoints and r.route:
        # The first waypoint: at most k route cells on and, by the sight rule, in view.
        first = r.route.index(r.waypoints[0])
        assert 1 <= first <= planner.spacing
        if planner.waypoints == "fixed":
            assert first == min(planner.spacing, len(r.route) - 1)
        elif planner.waypoints == "sight":
            assert visible(grid.free, start, r.waypoints[0])
    assert 0 <= r.recovery_steps <= r.steps and 0 <= r.aligned_steps <= r.turns
    if r.steps:
        shares = (r.policy_share, r.recovery_share, r.align_share)
        assert sum(shares) == pytest.approx(1.0) and min(shares) >= 0
        assert r.decisions.route == r.recovery_steps + r.aligned_steps
    if r.success:
        assert r.reason == "" and r.path[-1] == goal and r.actions[-1] == STOP
        assert r.length == pytest.approx(path_length(r.path), abs=1e-9)
        assert r.length >= astar(grid, start, goal).length - 1e-9
        assert r.waypoints or start == goal
    else:
        assert math.isinf(r.length) and STOP not in r.actions
        assert r.reason.startswith(("replans", "step budget", "not connected", "stuck")), r.reason
        assert r.to_dict()["length"] is None
        if r.reason.startswith("replans"):
            assert r.replans >= planner.max_replans
    if legs is None:
        return
    # The legs chain: each starts where the last ended, and together they are the run. An
    # alignment (turns in place) goes before a policy drive toward the same waypoint.
    assert [leg.waypoint for leg in legs if leg.kind != "align"] == r.waypoints
    assert r.aligned_steps == sum(len(leg.drive.actions) for leg in legs if leg.kind == "align")
    for a, b in itertools.pairwise(legs):
        assert a.kind != "align" or (b.kind == "policy" and b.waypoint == a.waypoint)
    aligned = {j + 1 for j, leg in enumerate(legs) if leg.kind == "align"}
    assert [a for leg in legs for a in leg.drive.actions] == moves
    at = r.poses[0]
    for leg in legs:
        assert leg.pose == at and leg.drive.poses[0] == at
        at = leg.drive.poses[-1]
    # Replans: exactly after the drives that stopped short (the last one ends the run instead),
    # from where each stopped, toward a waypoint on the fresh A* route half the failed leg on.
    # (A run ends on its last leg, unless it ends on a repeat with recovery off, before a leg;
    # a leg that stalls on the goal on its way to a waypoint beyond it ends the run there.)
    short = [j for j, leg in enumerate(legs) if not leg.drive.arrived and leg.kind != "align"]
    last = -1 if r.reason.startswith("stuck: the drive") else len(legs) - 1
    replanned = [j for j in short if j != last]
    if r.success and legs:
        assert legs[-1].drive.poses[-1][:2] == goal
    assert len(replanned) == r.replans
    assert r.replan_cells == [legs[j].drive.poses[-1][:2] for j in replanned]
    # Before the first replan the route is the first A* route (afterwards a local repair of it).
    route, failed = r.route, {}
    for j, leg in enumerate(legs):
        # A failed drive is remembered by the pose its leg began at, before any alignment.
        began = legs[j - 1].pose if j in aligned else leg.pose
        if route is not None:
            cells_to_go = route.index(leg.waypoint) - route.index(leg.pose[:2])
            assert 1 <= cells_to_go <= planner.spacing
        if leg.kind == "policy":
            # The stall budget of every leg: min(current spacing, route cells to the waypoint) + 4.
            if planner.stall_budget:
                assert leg.stall_budget == planner.stall_budget
            elif route is not None:
                assert leg.stall_budget == cells_to_go + 4
            else:
                assert 5 <= leg.stall_budget <= planner.spacing + 4
            # Never a drive that already failed from this pose toward this waypoint.
            assert leg.stall_budget > failed.get((began, leg.waypoint), 0)
            if not leg.drive.arrived:
                stalled = leg.drive.reason.startswith("stall")
                failed[(began, leg.waypoint)] = leg.stall_budget if stalled else math.inf
        elif leg.kind == "recovery":
            # A recovery replaces a drive known to fail, and follows the route to its end.
            assert planner.recover and (leg.pose, leg.waypoint) in failed
            assert leg.drive.arrived or leg.drive.reason.startswith("step budget")
            assert len(leg.drive.actions) <= RECOVERY_ACTIONS_PER_CELL * planner.spacing
        if j in replanned:
            route = None
    assert r.recoveries == sum(leg.kind == "recovery" for leg in legs) == len(r.recovery_cells)
    assert r.recovery_cells == [leg.pose[:2] for leg in legs if leg.kind == "recovery"]
    assert r.recovery_steps == sum(len(leg.drive.actions) for leg in legs if leg.kind == "recovery")


def run_pairs(planner, grid, pairs):
    out = []
    for s, g, h in pairs:
        spy = Spy(planner)
        r = spy.plan(grid, s, g, h)
        check_run(grid, s, g, h, r, planner, spy.legs)
        out.append(r)
    return out


# -- mazes -----------------------------------------------------------------------------------------


def test_global_local_reaches_goals_in_a_maze_where_the_hybrid_fails(model):
    pairs = random_pairs(MAZE, 20, seed=0)
    hybrid = [LearnedPlanner(model, "hybrid").plan(MAZE, s, g, h) for s, g, h in pairs]
    ours = run_pairs(GlobalLocalPlanner(model), MAZE, pairs)
    # Measured with the tests' model (network fitted to early stopping): the hybrid alone 4 of 20,
    # global-local 18 of 20 (the two failures run out of steps), 14 of the hybrid's 16 failures
    # rescued; the bounds leave a margin of one or two runs.
    assert sum(r.success for r in hybrid) <= 6  # a 5x5 window does not find its way in a maze
    assert sum(r.success for r in ours) >= 17
    rescued = [o.success for h, o in zip(hybrid, ours, strict=True) if not h.success]
    assert len(rescued) >= 14 and sum(rescued) >= len(rescued) - 3
    assert sum(r.replans for r in ours) > 0  # mazes make the policy stall, and it recovers


def test_one_cell_corridors_need_near_waypoints(model):
    maze = perfect_maze(8, 8, seed=1)
    pairs = random_pairs(maze, 20, seed=0)
    hybrid = sum(LearnedPlanner(model, "hybrid").plan(maze, s, g, h).success for s, g, h in pairs)
    near = run_pairs(GlobalLocalPlanner(model, spacing=2), maze, pairs)
    assert hybrid <= 12 and sum(r.success for r in near) >= 19


@pytest.mark.parametrize("name", ["builtin:ten-by-ten", "builtin:turtlebot3-world", "builtin:four-rooms"])
def test_runs_on_built_in_maps_are_legal(model, name):
    grid = load_map(name)
    results = run_pairs(GlobalLocalPlanner(model), grid, random_pairs(grid, 10, seed=2))
    assert sum(r.success for r in results) >= 8


def test_start_on_goal_and_unreachable_goal(model):
    planner = GlobalLocalPlanner(model)
    r = planner.plan(MAZE, (1, 1), (1, 1), Heading.WEST)
    check_run(MAZE, (1, 1), (1, 1), 4, r, planner)
    assert r.success and r.actions == [STOP] and r.length == 0.0 and r.waypoints == []
    split = parse_ascii("..#..\n..#..\n..#..", name="split")
    r = planner.plan(split, (0, 0), (4, 2))
    assert not r.success and r.reason.startswith("not connected") and r.path == [(0, 0)]
    assert r.steps == 0 and math.isinf(r.length)


def test_the_query_checks_and_step_budget_are_the_learned_planners(model):
    """Both closed-loop planners start with :func:`check_query`: the same refusals, the same
    budget (global-local's never less than 4 steps per cell of its first route)."""
    assert check_query(HALL, (0, 0), (5, 5), 4) == ((0, 0), (5, 5), 4 * (30 + 9))
    assert check_query(HALL, (0, 0), (5, 5), 4, max_steps=7)[2] == 7
    walled = parse_ascii("...\n.#.\n...", name="walled")
    for planner in (LearnedPlanner(model, "hybrid"), GlobalLocalPlanner(model)):
        for start, goal, word in (
            ((1, 1), (0, 0), "start"),
            ((0, 0), (1, 1), "goal"),
            ((9, 0), (0, 0), "start"),
        ):
            with pytest.raises(QnavError) as exc:
                planner.plan(walled, start, goal)
            with pytest.raises(QnavError) as same:
                check_query(walled, start, goal, 4)
            assert str(exc.value) == str(same.value) and word in str(exc.value)
    long_route = astar(MAZE, (1, 1), (31, 31))
    r = GlobalLocalPlanner(model, steps_per_side=1).plan(MAZE, (1, 1), (31, 31))
    assert r.success and r.steps <= max(1 * (32 + 32), math.ceil(4 * long_route.length))


# -- stalls, replans and recovery ------------------------------------------------------------------


def test_a_stall_is_replanned_from_where_the_robot_stands(model):
    """Facing away from the goal, no first step can bring the robot nearer, so with a stall
    budget of one step the first drive stalls (with no turn toward the waypoint first): A* is
    asked again from where it stands, and the next waypoint is half the leg along that fresh
    route."""
    start, goal = (3, 4), (26, 4)
    planner = GlobalLocalPlanner(model, spacing=8, stall_budget=1, align=False)
    spy = Spy(planner)
    r = spy.plan(HALL, start, goal, Heading.WEST)
    check_run(HALL, start, goal, 4, r, planner, spy.legs)
    assert r.success and r.replans >= 1
    assert r.waypoints[0] == (11, 4)
    first_stall = r.replan_cells[0]
    assert first_stall == r.poses[1][:2]  # one step, then the replan
    assert r.waypoints[1] == astar(HALL, first_stall, goal).path[4]
    # Dense waypoints until it is past the one it stalled on, then the full spacing again.
    assert all(y == 4 for _, y in r.waypoints)
    gaps = [b[0] - a[0] for a, b in zip(r.waypoints[1:-1], r.waypoints[2:-1], strict=False)]
    assert min(gaps) < 8 and gaps[-1] == 8
    # With no replans allowed the same stall ends the run, and the reason says so.
    strict = GlobalLocalPlanner(model, spacing=8, stall_budget=1, max_replans=0, align=False)
    r0 = strict.plan(HALL, start, goal, Heading.WEST)
    check_run(HALL, start, goal, 4, r0, strict)
    assert not r0.success and r0.reason.startswith("replans") and "stall:" in r0.reason
    assert "replanning is off (max_replans 0)" in r0.reason and "after 0 replans" not in r0.reason
    assert r0.replans == 0 and r0.steps == 1
    one = GlobalLocalPlanner(model, spacing=8, stall_budget=1, max_replans=1, align=False)
    r1 = one.plan(HALL, start, goal, Heading.WEST)
    check_run(HALL, start, goal, 4, r1, one)
    if not r1.success:
        assert "again after 1 replans in a row without progress, the limit" in r1.reason


def test_replans_happen_exactly_where_the_policy_stalls(model):
    """In a 1-cell corridor the policy stalls at the corners; every replan is where a drive
    stopped short, and the run still reaches the goal."""
    maze = perfect_maze(8, 8, seed=1)
    # Fixed waypoints and no turn toward them first: the stalls the other rules avoid.
    planner = GlobalLocalPlanner(model, stall_budget=None, spacing=3, waypoints="fixed", align=False)
    results = run_pairs(planner, maze, random_pairs(maze, 12, seed=4))
    assert sum(r.success for r in results) >= 11 and sum(r.replans for r in results) >= 12


def test_a_repeated_stall_is_driven_by_the_route_follower(model):
    """A shuttle (:data:`SHUTTLE`): the same drive (same pose, same waypoint) stalls every time,
    so replanning never gets anywhere. The second attempt is the route follower's, and the run
    succeeds; with recovery off it stops at that repeat as ``stuck``."""
    start, goal, heading = SHUTTLE
    # shortest off: the free drive stalls here (with shortest steps only it never does).
    planner = GlobalLocalPlanner(model, stall_budget=None, spacing=1, align=False, shortest=False)
    spy = Spy(planner)
    r = spy.plan(FIELD, start, goal, heading)
    check_run(FIELD, start, goal, heading, r, planner, spy.legs)
    assert r.success and r.replans == 36 and r.recoveries == 1 and r.recovery_cells == [(59, 18)]
    assert r.recovery_steps == 2 and r.steps == 277 and r.length == pytest.approx(129.438600, abs=1e-6)
    # From the 24th replan on, every stall is on one of the four cells beside the goal (58, 18):
    # the policy circles it, and stalls at (59, 18) four times before the follower takes over.
    # (With replans by a fresh A* from the robot, not the local repair: 31 replans, 261 steps.)
    beside = {(59, 18), (57, 18), (58, 19), (58, 17)}
    assert set(r.replan_cells[23:]) == beside and r.replan_cells.count((59, 18)) == 4
    # Turned toward each waypoint before the policy drives (the default), or on shortest steps
    # only (the default too), it never shuttles.
    for rule in ({"shortest": False}, {"align": False, "stall_budget": None}):
        fixed = GlobalLocalPlanner(model, spacing=1, **rule).plan(FIELD, start, goal, heading)
        assert fixed.success and fixed.recoveries == 0 and fixed.length < r.length
    off = GlobalLocalPlanner(model, stall_budget=None, spacing=1, recover=False, align=False, shortest=False)
    spy = Spy(off)
    r = spy.plan(FIELD, start, goal, heading)
    check_run(FIELD, start, goal, heading, r, off, spy.legs)
    assert not r.success and r.replans == 36 and r.recoveries == 0 and r.steps == 275
    assert r.reason.startswith("stuck: the drive from (59, 18, north) toward waypoint (58, 18)")


@pytest.mark.parametrize("grid", [MAZE, FIELD], ids=["maze", "field"])
def test_spacing_one_does_not_shuttle_until_the_replan_limit(model, grid):
    """At k = 1 halving cannot bring a waypoint nearer: before the recovery, runs that stalled
    twice at the same pose used up all 50 replans (maze-32-32-2: 5 of 60 pairs), whatever the
    route's length. With it every run succeeds, and replans fewer times than its first route
    has cells: at k = 1 each route cell is a waypoint, and a run that never drives a failed
    drive again has no way to pile up replans beyond its route's cells. (Measured with the
    tests' model: at most 0.82 replans per route cell, 9 on an 11-cell route; the field's
    (1, 5) to (58, 18) needs its recovery, without which it ends ``stuck``.)"""
    planner = GlobalLocalPlanner(model, spacing=1)
    results = run_pairs(planner, grid, random_pairs(grid, 30, seed=0))
    assert all(r.success for r in results)
    assert all(r.replans < len(r.route) - 1 for r in results)
    assert max(r.replans for r in results) < planner.max_replans


def test_the_route_follower_takes_only_shielded_actions():
    """The recovery on a constructed route: forward where it faces the next cell, forward where
    the shield forces it (the cell 45 degrees off and the cell ahead free) and back, turns
    that never leave the cell 45 degrees off with forward forced."""
    route = [(3, 4), (4, 3), (5, 3), (6, 4)]
    cases = {
        # facing north: forward is forced to (3, 3) (the diagonal cell 45 degrees off), right90
        # to face (4, 3), forward; forward to (5, 3); forced to (6, 3), right90, forward.
        int(Heading.NORTH): [0, 4, 0, 0, 0, 4, 0],
        # facing west, the cell 135 degrees off: right45 first (right90 would leave it 45
        # degrees off with forward forced), right90, forward; then 45-degree bends, each a
        # forced forward beside the cell and the turns back to it.
        int(Heading.WEST): [2, 4, 0, 0, 2, 4, 0, 0, 3, 0],
        int(Heading.NORTHEAST): [0, 0, 2, 4, 0, 0, 3, 0],
        int(Heading.SOUTHWEST): [5, 0, 0, 2, 4, 0, 0, 3, 0],  # reverse first
    }
    for heading, expected in cases.items():
        run = follow_route(HALL, (3, 4, heading), route, 100)
        assert run.arrived and run.poses[-1][:2] == (6, 4) and run.actions == expected, heading
        # Every action is one the SCP allows toward the route cell the robot is heading for.
        todo = list(route[1:])
        for (x, y, h), a in zip(run.poses, run.actions, strict=False):
            assert Action(a) in allowed_actions(HALL, Pose(x, y, Heading(h)), todo[0])
            nxt = step(HALL, Pose(x, y, Heading(h)), Action(a)).pose
            if (nxt.x, nxt.y) == todo[0]:
                todo.pop(0)
        assert todo == []
    short = follow_route(HALL, (3, 4, int(Heading.WEST)), route, 2)
    assert short.reason.startswith("step budget") and len(short.actions) == 2


def test_the_step_budget_ends_a_run(model):
    planner = GlobalLocalPlanner(model)
    r = planner.plan(HALL, (3, 4), (26, 4), Heading.EAST, max_steps=5)
    check_run(HALL, (3, 4), (26, 4), 0, r, planner)
    assert not r.success and r.reason == "step budget: 5 steps without reaching the goal" and r.steps == 5


def test_drive_stops_on_a_stall_and_otherwise_is_plan(model):
    local = LearnedPlanner(model, "hybrid")
    run = local.drive(HALL, (3, 4, int(Heading.WEST)), (26, 4), 100, stall_budget=1)
    assert run.reason.startswith("stall") and len(run.actions) == 1 and not run.arrived
    free = local.drive(HALL, (3, 4, int(Heading.WEST)), (26, 4), 100)
    plan = local.plan(HALL, (3, 4), (26, 4), Heading.WEST, max_steps=100)
    assert free.actions + [STOP] * plan.success == plan.actions and free.poses == plan.poses


# -- the stall budget ------------------------------------------------------------------------------


def test_the_stall_budget_follows_the_leg(model):
    """The reference's per-leg budget (the compiled loop's is checked against it leg by leg, in
    :func:`check_run` through a :class:`Spy`)."""
    planner = GlobalLocalPlanner(model, stall_budget=None, spacing=100000)
    assert leg_stall_budget(planner, 8, 8) == 12 and leg_stall_budget(planner, 4, 8) == 8
    assert leg_stall_budget(planner, 100000, 23) == 27 and leg_stall_budget(planner, 1, 1) == 5
    assert leg_stall_budget(GlobalLocalPlanner(model, stall_budget=3), 100000, 23) == 3


def test_a_huge_spacing_still_notices_a_stall(model):
    """With k = 100000 the only waypoint is the goal: the stall budget is the route's 28 cells
    + 4, not k + 4 (with which this drive never counted as stalled and wandered on until it
    happened on the goal), and the replan halves the leg (a waypoint half the fresh route on,
    not the goal again)."""
    # (Until the network was trained to convergence the query was (8, 26) to (27, 20), heading 7,
    # a 23-cell route; the new network drives that one to the goal without a stall.)
    start, goal, heading = (9, 2), (31, 8), 3
    # shortest off: the free drive stalls here (with shortest steps only it never does).
    free = {"stall_budget": None, "spacing": 100000, "waypoints": "fixed", "align": False, "shortest": False}
    planner = GlobalLocalPlanner(model, max_replans=0, **free)
    r = planner.plan(MAZE, start, goal, heading)
    check_run(MAZE, start, goal, heading, r, planner)
    assert len(r.route) - 1 == 28 and r.waypoints == [goal]
    assert r.reason.endswith("(stall: 32 steps without getting nearer the goal)")
    planner = GlobalLocalPlanner(model, **free)
    spy = Spy(planner)
    r = spy.plan(MAZE, start, goal, heading)
    check_run(MAZE, start, goal, heading, r, planner, spy.legs)
    assert r.success and r.replans >= 1
    fresh = astar(MAZE, r.replan_cells[0], goal).path
    half = min(14, len(fresh) - 1)  # 28 // 2, or the goal if that is nearer
    assert r.waypoints[1] == fresh[half] and spy.legs[1].stall_budget == half + 4
    # Over 20 pairs a huge spacing replans wherever the policy stalls, and most runs succeed
    # (with a budget of k + 4: 4 of the 20; measured with the tests' model, network fitted to
    # early stopping: 12 of the 20, 137 replans; the bound leaves two runs' margin).
    pairs = random_pairs(MAZE, 20, seed=0)
    # (Since the local repair: 20 of 20, 184 replans; with the sight rule and the turn toward
    # each waypoint, the defaults, 20 of 20 with 33.)
    huge = GlobalLocalPlanner(model, stall_budget=None, spacing=100000, waypoints="fixed", align=False)
    results = run_pairs(huge, MAZE, pairs)
    assert sum(r.success for r in results) >= 10 and sum(r.replans for r in results) >= 40
    results = run_pairs(GlobalLocalPlanner(model, spacing=100000), MAZE, pairs)
    assert sum(r.success for r in results) >= 18


# -- the spacing option ----------------------------------------------------------------------------


def route_waypoints(route, spacing):  # type: ignore[no-untyped-def]
    """The waypoints of a robot that reaches each one, by the compiled fixed rule."""
    cells, at, out = np.array(route, dtype=np.int64).reshape(-1, 2), 0, []
    free = np.ones((1, 1), dtype=np.bool_)
    while at < len(route) - 1:
        at = next_waypoint(int(WaypointCode.FIXED), cells, at, spacing, free, np.zeros((1, 1)))
        out.append(tuple(route[at]))
    return out or [tuple(route[-1])]


def test_route_waypoints_are_every_kth_cell_and_the_goal():
    route = [(i, 0) for i in range(20)]
    assert route_waypoints(route, 1) == route[1:]
    assert route_waypoints(route, 5) == [(5, 0), (10, 0), (15, 0), (19, 0)]
    assert route_waypoints(route, 19) == [(19, 0)]
    assert route_waypoints(route, 50) == [(19, 0)]
    assert route_waypoints([(3, 3)], 8) == [(3, 3)]


def test_spacing_changes_the_waypoints(model):
    # A query every spacing drives without a replan, so the waypoints are the route's own. (Until
    # the network was trained to convergence this was (1, 1) to (31, 31); the new network
    # replans on that 121-cell route at every spacing, 49 times at k = 1.)
    s, g, h = (24, 2), (14, 1), 1
    runs = {k: GlobalLocalPlanner(model, spacing=k).plan(MAZE, s, g, h) for k in (1, 2, 4, 8)}
    for k, r in runs.items():
        check_run(MAZE, s, g, h, r, GlobalLocalPlanner(model, spacing=k))
        assert r.success and r.waypoints[0] == r.route[k]
    assert runs[1].waypoints == runs[1].route[1:] and runs[1].replans == 0  # every route cell
    counts = [len(runs[k].waypoints) for k in (1, 2, 4, 8)]
    assert counts == sorted(counts, reverse=True) and counts[0] > 3 * counts[-1]
    assert make_planner("global-local", model, spacing=4).spacing == 4


def test_spacing_one_does_not_replay_the_route(model):
    """The module docstring's point: the shield forces forward within 45 degrees, so a diagonal
    waypoint is reached by two straight steps, and k = 1 with no replan drives 12 cells, 11.0
    long, where A*'s route is 11 cells, 10.4 long. (Until the network was trained to
    convergence the example was (1, 1) to (31, 31), 135 cells against 121; the new network
    replans on that route, so it no longer shows a drive of the waypoints alone.)"""
    planner = GlobalLocalPlanner(model, stall_budget=None, spacing=1, align=False, shortest=False)
    r = planner.plan(MAZE, (24, 2), (14, 1), 1)
    route = astar(MAZE, (24, 2), (14, 1))
    assert r.success and r.replans == 0 and r.recoveries == 0 and r.path != route.path
    assert r.waypoints == route.path[1:]  # every route cell a waypoint, and still not replayed
    assert (len(r.path), round(r.length, 1)) == (12, 11.0)
    assert (len(route.path), round(route.length, 1)) == (11, 10.4)


# -- bad arguments ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "word"),
    [
        ({"spacing": 0}, "spacing"),
        ({"spacing": -3}, "spacing"),
        ({"spacing": 2.5}, "spacing"),
        ({"spacing": 4.0}, "spacing"),
        ({"spacing": np.float64(4.0)}, "spacing"),
        ({"spacing": True}, "spacing"),
        ({"spacing": np.bool_(True)}, "spacing"),
        ({"spacing": "4"}, "spacing"),
        ({"spacing": np.int64(0)}, "spacing"),
        ({"stall_budget": 0}, "stall_budget"),
        ({"max_replans": -1}, "max_replans"),
        ({"steps_per_side": 0}, "steps_per_side"),
        ({"max_revisits": 0}, "max_revisits"),
    ],
)
def test_bad_arguments_raise_one_line_argument_errors(model, kwargs, word):
    with pytest.raises(ArgumentError) as exc:
        GlobalLocalPlanner(model, **kwargs)
    message = str(exc.value)
    assert "\n" not in message and word in message and repr(next(iter(kwargs.values()))) in message
    assert message.startswith("global-local: ")


def test_numpy_integers_are_integers(model):
    planner = GlobalLocalPlanner(
        model, spacing=np.int64(4), max_replans=np.int32(0), stall_budget=np.uint8(9)
    )
    assert (planner.spacing, planner.max_replans, planner.stall_budget) == (4, 0, 9)
    assert type(planner.spacing) is int and type(planner.max_replans) is int


def test_global_local_needs_a_model_with_the_hybrids_network(model):
    with pytest.raises(ArgumentError, match=r"^global-local: .*network"):
        GlobalLocalPlanner(Model(model.table, model.config))
    with pytest.raises(ArgumentError, match=r"planner global-local: the model m\.npz has no network"):
        make_planner("global-local", Model(model.table, model.config), model_file="m.npz")
    with pytest.raises(ArgumentError, match="model"):
        make_planner("global-local", None)
    assert "global-local" in ALL_PLANNERS


# -- command line, suite, picture ------------------------------------------------------------------


def test_plan_and_evaluate_accept_global_local(model, tmp_path, capsys):
    path = save_model(model, tmp_path / "m.npz")
    query = ["--map", "builtin:maze-32-32-2", "--start", "1,1", "--goal", "31,31"]
    png = tmp_path / "gl.png"
    argv = ["plan", "--model", path, "--planner", "global-local", *query, "--spacing", "4"]
    code = main([str(a) for a in [*argv, "--json", "--plot", png]])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["success"] is True and out["planner"] == "global-local"
    assert out["waypoints"][0] == out["route"][4] and out["replans"] == len(out["replan_cells"])
    assert out["recoveries"] == len(out["recovery_cells"]) and out["recovery_steps"] >= 0
    assert validate_path(MAZE, [tuple(c) for c in out["path"]]) is None
    assert png.read_bytes().startswith(b"\x89PNG")
    code = main([str(a) for a in [*argv[:-2], "--spacing", "0"]])
    err = capsys.readouterr().err
    assert code == 2 and len(err.splitlines()) == 1 and "--spacing: 0 must be at least 1" in err
    evaluate = ["evaluate", "--model", str(path), "--map", "builtin:maze-32-32-2", "--pairs", "4"]
    code = main([*evaluate, "--planners", "hybrid", "global-local", "astar", "--json"])
    result = json.loads(capsys.readouterr().out)
    assert code == 0 and set(result["planners"]) == {"hybrid", "global-local", "astar"}
    assert result["planners"]["global-local"]["pairs"] == 4


def test_the_large_suite_parses_and_a_job_runs_global_local():
    text = (resources.files("qnav") / "bench" / "suites" / "large.toml").read_text()
    suite = parse_suite(text, "large.toml")
    assert suite.planners == ("hybrid", "global-local", "astar")
    maps = {m.map for m in suite.maps}
    assert {"builtin:maze512-32-9", "builtin:turtlebot3-world", "builtin:depot"} <= maps
    spec = MapSpec("small-maze", "builtin:small-maze", pairs=8)
    regime = Regime("tiny", episodes=200, cycles=1, epochs=10)
    record = run_job(spec, regime, 0, ["hybrid", "global-local", "astar"])
    rows = {p: [r for r in record["rows"] if r["planner"] == p] for p in ("hybrid", "global-local")}
    ours = rows["global-local"]
    assert len(ours) == 8 and all(r["collisions"] == 0 for r in ours)
    for r in ours:
        assert (r["length_ratio"] is None) == (not r["success"])
        assert r["success"] == 0 or r["length_ratio"] >= 1 - 1e-9
    # Even a model trained for 200 episodes drives a maze along A*'s waypoints, replanning on the
    # way (measured since the network is trained to convergence: 6 of 8 with 50 replans, where
    # the hybrid alone solves 2; before, 8 of 8 against 1). The bounds leave one run's margin.
    assert sum(r["success"] for r in ours) >= 5 and sum(r["success"] for r in rows["hybrid"]) <= 3
    assert sum(r["success"] for r in ours) > sum(r["success"] for r in rows["hybrid"])
    # (Before the sight rule and the turn toward each waypoint it replanned at least 8 times on
    # the way; now it drives these 8 pairs with no replan.)


def test_the_picture_marks_route_waypoints_and_replans(model, tmp_path):
    planner = GlobalLocalPlanner(model, stall_budget=1, align=False, shortest=False)  # one that replans
    r = planner.plan(HALL, (3, 4), (26, 4), Heading.WEST)
    fig = plot_global_local(HALL, r, (3, 4), (26, 4))
    assert isinstance(fig, Figure) and len(fig.axes) == 1
    labels = fig.axes[0].get_legend_handles_labels()[1]
    assert {"global-local (driven)", "first A* route", "waypoints", f"replans ({r.replans})"} <= set(labels)
    driven = next(line for line in fig.axes[0].get_lines() if line.get_label() == "global-local (driven)")
    assert to_hex(driven.get_color()) == PLANNER_COLOURS["global-local"]  # its colour in every figure
    assert fig.axes[0].get_title().endswith(f"; policy {100 * r.policy_share:.0f}% of steps")
    big = load_map("builtin:turtlebot3-world")
    s, g, h = random_pairs(big, 1, seed=1)[0]
    fig = plot_global_local(big, GlobalLocalPlanner(model).plan(big, s, g, h), s, g)
    assert len(fig.axes) == 2  # the whole map and a zoom
    start, goal, heading = SHUTTLE
    free = GlobalLocalPlanner(model, stall_budget=None, spacing=1, align=False, shortest=False)
    r = free.plan(FIELD, start, goal, heading)
    labels = plot_global_local(FIELD, r, start, goal).axes[0].get_legend_handles_labels()[1]
    assert "recoveries (1)" in labels


def test_the_zoom_stays_inside_the_map(model):
    assert zoom_window(3, 4, 30) == (0, 8) and zoom_window(27, 4, 30) == (21, 29)
    assert zoom_window(15, 4, 30) == (11, 19) and zoom_window(4, 24, 9) == (0, 8)
    # A replan next to the map's edge (the first stall, one step from the start in row 4 of 9):
    # the zoom panel shows cells of the map only, on both axes.
    r = GlobalLocalPlanner(model, stall_budget=1).plan(HALL, (3, 4), (26, 4), Heading.WEST)
    fig = plot_global_local(HALL, r, (3, 4), (26, 4), zoom=6)
    zoomed = fig.axes[1]
    assert zoomed.get_xlim() == (-0.5, 12.5) and zoomed.get_ylim() == (8.5, -0.5)
    # maze512: a replan near the bottom edge no longer shows rows past the map's last.
    big = load_map("builtin:maze512-32-9")
    fake = GlobalLocalResult("global-local", False, [(113, 500)], replan_cells=[(113, 500)], replans=1)
    zoomed = plot_global_local(big, fake, (113, 500), (22, 12)).axes[1]
    assert zoomed.get_ylim() == (511.5, 462.5) and zoomed.get_xlim() == (88.5, 137.5)
