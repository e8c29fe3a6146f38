"""The global-local planner: A* waypoints driven by the hybrid policy. Mazes the hybrid alone
cannot solve, legal paths, replans on a stall, the spacing option, determinism, bad arguments,
the command line, the large suite and the picture."""

from __future__ import annotations

import json
import math
from importlib import resources

import pytest
from matplotlib.figure import Figure

from qnav.bench.suite import MapSpec, Regime, parse_suite, run_job
from qnav.cli.main import main
from qnav.errors import ArgumentError
from qnav.evaluate.compare import random_pairs
from qnav.learn.hybrid import HybridConfig, run_pipeline
from qnav.learn.model import Model, save_model
from qnav.learn.network import NetworkConfig
from qnav.learn.qlearning import QLearningConfig, TrainConfig
from qnav.planners.astar import astar
from qnav.planners.global_local import GlobalLocalPlanner, GlobalLocalResult, route_waypoints
from qnav.planners.learned import LearnedPlanner
from qnav.planners.registry import ALL_PLANNERS, make_planner
from qnav.plot.global_local import plot_global_local
from qnav.robot import Action, Heading, Pose, path_length, step, validate_path
from qnav.world.ascii import parse_ascii
from qnav.world.generators import perfect_maze
from qnav.world.load import load_map

PAPER = load_map("builtin:paper-20x20")
MAZE = load_map("builtin:maze-32-32-2")  # MovingAI maze, corridors 2 wide
HALL = parse_ascii("\n".join(["." * 30] * 9), name="hall-30x9")
STOP = int(Action.STOP)


def train(episodes: int = 2000, cycles: int = 2, epochs: int = 40, seed: int = 0) -> Model:
    config = TrainConfig(learning=QLearningConfig(episodes=episodes, start_goal="random"))
    hybrid = HybridConfig(max_cycles=cycles, network=NetworkConfig(epochs=epochs), ann_samples=2000)
    return run_pipeline(PAPER, config, hybrid, seed=seed).model


@pytest.fixture(scope="module")
def model() -> Model:
    """The model of the learned planners' tests: random starts and goals on the paper map."""
    return train()


def check_run(grid, start, goal, heading, r: GlobalLocalResult, planner: GlobalLocalPlanner) -> None:
    """Every invariant of a run: the poses replay under the move rule from the start, the path is
    legal, the counts add up, the global side is consistent, success and failure as documented."""
    assert isinstance(r, GlobalLocalResult) and r.planner == "global-local"
    assert r.collisions == 0
    assert validate_path(grid, r.cells) is None
    assert r.cells[0] == start and r.poses[0] == (*start, int(heading) % 8)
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
    assert r.cells == cells
    assert r.steps == len(moves) and r.turns == sum(a != int(Action.FORWARD) for a in moves)
    assert r.route == astar(grid, start, goal).cells
    if len(r.route) > planner.spacing + 1:
        assert r.waypoints[0] == r.route[planner.spacing]
    assert len(r.replan_cells) == r.replans <= planner.max_replans
    assert all(c in r.cells for c in r.replan_cells)
    if r.success:
        assert r.reason == "" and r.cells[-1] == goal and r.actions[-1] == STOP
        assert r.length == pytest.approx(path_length(r.cells), abs=1e-9)
        assert r.length >= astar(grid, start, goal).length - 1e-9
        assert r.waypoints[-1] == goal if r.waypoints else start == goal
    else:
        assert math.isinf(r.length) and STOP not in r.actions
        assert r.reason.startswith(("replans", "step budget", "not connected")), r.reason
        assert r.to_dict()["length"] is None


def run_pairs(planner, grid, pairs):
    out = []
    for s, g, h in pairs:
        r = planner.plan(grid, s, g, h)
        check_run(grid, s, g, h, r, planner)
        out.append(r)
    return out


# -- mazes -----------------------------------------------------------------------------------------


def test_global_local_reaches_goals_in_a_maze_where_the_hybrid_fails(model):
    pairs = random_pairs(MAZE, 20, seed=0)
    hybrid = [LearnedPlanner(model, "hybrid").plan(MAZE, s, g, h) for s, g, h in pairs]
    ours = run_pairs(GlobalLocalPlanner(model), MAZE, pairs)
    assert sum(r.success for r in hybrid) <= 10  # a 5x5 window does not find its way in a maze
    assert sum(r.success for r in ours) >= 17
    rescued = [o.success for h, o in zip(hybrid, ours, strict=True) if not h.success]
    assert len(rescued) >= 10 and sum(rescued) >= len(rescued) - 2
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
    assert not r.success and r.reason.startswith("not connected") and r.cells == [(0, 0)]
    assert r.steps == 0 and math.isinf(r.length)


# -- stalls and replans ----------------------------------------------------------------------------


def test_a_stall_is_replanned_from_where_the_robot_stands(model):
    """Facing away from the goal, no first step can bring the robot nearer, so with a stall
    budget of one step the first drive stalls: A* is asked again from where it stands, and the
    next waypoint is half the spacing along that fresh route."""
    start, goal = (3, 4), (26, 4)
    planner = GlobalLocalPlanner(model, spacing=8, stall_budget=1)
    r = planner.plan(HALL, start, goal, Heading.WEST)
    check_run(HALL, start, goal, 4, r, planner)
    assert r.success and r.replans >= 1
    assert r.waypoints[0] == (11, 4)
    first_stall = r.replan_cells[0]
    assert first_stall == r.poses[1][:2]  # one step, then the replan
    assert r.waypoints[1] == astar(HALL, first_stall, goal).cells[4]
    # Dense waypoints until it is past the one it stalled on, then the full spacing again.
    assert all(y == 4 for _, y in r.waypoints)
    gaps = [b[0] - a[0] for a, b in zip(r.waypoints[1:-1], r.waypoints[2:-1], strict=False)]
    assert min(gaps) < 8 and gaps[-1] == 8
    # With no replans allowed the same stall ends the run.
    strict = GlobalLocalPlanner(model, spacing=8, stall_budget=1, max_replans=0)
    r0 = strict.plan(HALL, start, goal, Heading.WEST)
    check_run(HALL, start, goal, 4, r0, strict)
    assert not r0.success and r0.reason.startswith("replans") and "stall" in r0.reason
    assert r0.replans == 0 and r0.steps == 1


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


# -- the spacing option ----------------------------------------------------------------------------


def test_route_waypoints_are_every_kth_cell_and_the_goal():
    route = [(i, 0) for i in range(20)]
    assert route_waypoints(route, 1) == route[1:]
    assert route_waypoints(route, 5) == [(5, 0), (10, 0), (15, 0), (19, 0)]
    assert route_waypoints(route, 19) == [(19, 0)]
    assert route_waypoints(route, 50) == [(19, 0)]
    assert route_waypoints([(3, 3)], 8) == [(3, 3)]


def test_spacing_changes_the_waypoints(model):
    s, g, h = (1, 1), (31, 31), 0
    runs = {k: GlobalLocalPlanner(model, spacing=k).plan(MAZE, s, g, h) for k in (1, 2, 4, 8)}
    for k, r in runs.items():
        check_run(MAZE, s, g, h, r, GlobalLocalPlanner(model, spacing=k))
        assert r.success and r.waypoints[0] == r.route[k]
    assert runs[1].waypoints == runs[1].route[1:] and runs[1].replans == 0  # A*'s route, cell by cell
    counts = [len(runs[k].waypoints) for k in (1, 2, 4, 8)]
    assert counts == sorted(counts, reverse=True) and counts[0] > 3 * counts[-1]
    assert make_planner("global-local", model, spacing=4).spacing == 4


# -- determinism -----------------------------------------------------------------------------------


def test_the_same_seed_gives_the_same_run(model):
    pairs = random_pairs(MAZE, 6, seed=5)
    a = [GlobalLocalPlanner(model).plan(MAZE, s, g, h) for s, g, h in pairs]
    b = [GlobalLocalPlanner(model).plan(MAZE, s, g, h) for s, g, h in pairs]
    small_a, small_b = train(300, 1, 10, seed=3), train(300, 1, 10, seed=3)
    c = [GlobalLocalPlanner(small_a).plan(MAZE, s, g, h) for s, g, h in pairs]
    d = [GlobalLocalPlanner(small_b).plan(MAZE, s, g, h) for s, g, h in pairs]
    for x, y in (*zip(a, b, strict=True), *zip(c, d, strict=True)):
        assert (x.actions, x.poses, x.waypoints, x.replan_cells, x.replans, x.reason) == (
            y.actions,
            y.poses,
            y.waypoints,
            y.replan_cells,
            y.replans,
            y.reason,
        )
    assert [x.actions for x in a] != [x.actions for x in c]  # a different model drives differently


# -- bad arguments ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "word"),
    [
        ({"spacing": 0}, "spacing"),
        ({"spacing": -3}, "spacing"),
        ({"spacing": 2.5}, "spacing"),
        ({"spacing": True}, "spacing"),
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


def test_global_local_needs_a_model_with_the_hybrids_network(model):
    with pytest.raises(ArgumentError, match="network"):
        GlobalLocalPlanner(Model(model.table, model.config))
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
    assert validate_path(MAZE, [tuple(c) for c in out["path"]]) is None
    assert png.read_bytes().startswith(b"\x89PNG")
    code = main([str(a) for a in [*argv[:-2], "--spacing", "0"]])
    err = capsys.readouterr().err
    assert code == 2 and len(err.splitlines()) == 1 and "spacing" in err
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
    spec = MapSpec("small-maze", "builtin:small-maze", pairs=3)
    regime = Regime("tiny", episodes=200, cycles=1, epochs=10)
    record = run_job(spec, regime, 0, ["hybrid", "global-local", "astar"])
    rows = [r for r in record["rows"] if r["planner"] == "global-local"]
    assert len(rows) == 3 and all(r["collisions"] == 0 for r in rows)
    for r in rows:
        assert (r["length_ratio"] is None) == (not r["success"])
        assert r["success"] == 0 or r["length_ratio"] >= 1 - 1e-9


def test_the_picture_marks_route_waypoints_and_replans(model, tmp_path):
    planner = GlobalLocalPlanner(model, stall_budget=1)
    r = planner.plan(HALL, (3, 4), (26, 4), Heading.WEST)
    fig = plot_global_local(HALL, r, (3, 4), (26, 4))
    assert isinstance(fig, Figure) and len(fig.axes) == 1
    labels = fig.axes[0].get_legend_handles_labels()[1]
    assert {"driven", "first A* route", "waypoints", f"replans ({r.replans})"} <= set(labels)
    big = load_map("builtin:turtlebot3-world")
    s, g, h = random_pairs(big, 1, seed=1)[0]
    fig = plot_global_local(big, GlobalLocalPlanner(model).plan(big, s, g, h), s, g)
    assert len(fig.axes) == 2  # the whole map and a zoom
