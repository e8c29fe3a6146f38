"""``global-local`` among walking obstacles (:mod:`qnav.planners.global_local.walking`): every move
is legal in the world as it was at that step, the run is the same for the same seed, and on a
corridor map where ``astar-replan`` gives up it waits and gets through."""

from __future__ import annotations

import itertools

import pytest

from qnav.errors import ArgumentError
from qnav.evaluate.compare import random_pairs
from qnav.evaluate.moving import evaluate_dynamic, pair_schedule, run_dynamic
from qnav.learn.model import Model, load_model
from qnav.planners.global_local.give_way import way_back
from qnav.planners.registry import make_moving_planner, planner_spec
from qnav.robot.headings import heading_towards
from qnav.robot.motion import can_advance
from qnav.world.generators.registry import generate
from qnav.world.load import load_map
from qnav.world.obstacle_schedule import ObstacleSpec

WALKERS = ObstacleSpec(count=10, period=3, kind="walk")


@pytest.fixture(scope="module")
def general() -> Model:
    return load_model("builtin:general")


def _legal(schedule, poses, corner_cutting: bool) -> bool:  # type: ignore[no-untyped-def]
    """Replay the world along ``poses``: every move goes into a cell free at that step."""
    world = schedule.world()
    for (x, y, _h), (x2, y2, _h2) in itertools.pairwise(poses):
        moved = (x2, y2) != (x, y)
        if moved and not can_advance(world.free, x, y, int(heading_towards(x2 - x, y2 - y)), corner_cutting):
            return False
        world.step((x2, y2))
    return True


def test_global_local_runs_among_moving_obstacles() -> None:
    assert planner_spec("global-local").dynamic and planner_spec("global-rule").dynamic


@pytest.mark.slow
@pytest.mark.parametrize("known", ["full", "sensed"])
def test_walking_moves_are_legal_and_the_same_for_the_same_seed(general: Model, known: str) -> None:
    grid = generate("rooms", 32, 32, seed=1)
    robot = make_moving_planner("global-local", general, known=known)
    for i, (s, g, h) in enumerate(random_pairs(grid, 6, seed=4)):
        schedule = pair_schedule(WALKERS, grid, s, g, seed=0, pair=i)
        first, again = robot.run(schedule, h), robot.run(schedule, h)
        assert first.poses == again.poses and first.length == again.length
        assert first.collisions == 0
        assert len(first.poses) == first.steps + 1
        assert _legal(schedule, first.poses, bool(general.config.learning.corner_cutting))
        assert first.decisions is not None and first.decisions.steps == first.steps
        assert (first.seen is not None) == (known == "sensed")


@pytest.mark.slow
def test_it_waits_where_astar_replan_gives_up(general: Model) -> None:
    """A corridor map: a walker in a 1-3 cell corridor closes it for a while; ``astar-replan``
    gives up after its waits in a row (``blocked``), global-local waits it out (one pair here,
    a walker that can never leave the one-cell corridor between robot and goal, neither solves)."""
    grid = generate("corridors", 32, 32, seed=1)
    pairs = random_pairs(grid, 12, seed=0, corner_cutting=bool(general.config.learning.corner_cutting))
    ev = evaluate_dynamic(grid, ["astar-replan", "global-local"], pairs, WALKERS, model=general, seed=0)
    replan, gl = ev.results["astar-replan"], ev.results["global-local"]
    assert all(r.collisions == 0 for r in gl)
    assert all(g.success for a, g in zip(replan, gl, strict=True) if a.success)
    rescued = [g for a, g in zip(replan, gl, strict=True) if a.reason.startswith("blocked") and g.success]
    assert len(rescued) >= 2 and all(g.waits > 0 for g in rescued)


def test_the_command_line_runs_it_among_walkers_with_the_settings_it_reads(capsys) -> None:  # type: ignore[no-untyped-def]
    from qnav.cli.main import main

    base = ["evaluate", "--model", "builtin:general", "--map", "builtin:empty-16-16", "--pairs", "2"]
    walk = ["--obstacles", "3", "--motion", "walk", "--period", "3", "--json", "-q"]
    assert main([*base, "--planners", "global-local", *walk]) == 0
    out = capsys.readouterr().out
    assert '"global-local"' in out and '"collisions": 0' in out
    assert main([*base, "--planners", "global-local", *walk, "--planner-option", "spacing=4"]) == 0
    assert main([*base, "--planners", "global-local", *walk, "--spacing", "2"]) == 0
    capsys.readouterr()
    assert main([*base, "--planners", "global-local", *walk, "--planner-option", "waypoints=fixed"]) == 2
    err = capsys.readouterr().err
    assert "waypoints not read among moving obstacles" in err and "spacing, stall_budget" in err


def test_its_settings_steer_the_walking_drive(general: Model) -> None:
    grid = load_map("builtin:empty-32-32")
    schedule = pair_schedule(WALKERS, grid, (2, 2), (29, 27), seed=4)
    default = run_dynamic("global-local", schedule, 4, model=general)  # facing away: it turns
    tight = run_dynamic("global-local", schedule, 4, model=general, settings={"spacing": 1, "align": False})
    assert default.success and tight.success
    assert len(tight.waypoints) > 2 * len(default.waypoints)  # a waypoint a route cell
    assert default.aligned_steps > 0 and tight.aligned_steps == 0
    with pytest.raises(ArgumentError, match="max_replans not read among moving obstacles"):
        run_dynamic("global-local", schedule, 0, model=general, settings={"max_replans": 3})


def test_a_route_through_a_doubtful_wall_is_replanned_when_the_wall_comes_in_sight(general: Model) -> None:
    """Sensed: a route planned through a cell seen blocked only briefly (a walker, or a wall) is
    cut when the window shows it blocked again; before, the robot waited at it to the end of
    its budget (1,692 waits at one cell) where astar-replan arrived."""
    grid = generate("corridors", 48, 48, seed=10_007 * 2 + 17)
    schedule = pair_schedule(WALKERS, grid, (37, 21), (14, 25), seed=2, pair=1)
    gl = run_dynamic("global-local", schedule, 6, model=general, known="sensed")
    assert run_dynamic("astar-replan", schedule, 6, known="sensed").success
    assert gl.success and gl.collisions == 0 and gl.waits < 100


def test_it_gives_way_to_a_walker_it_holds_in(general: Model) -> None:
    """room-32-32-4, the map known: the robot waited in a doorway for a walker that could leave
    its room only through that doorway (2,690 waits to the end of the budget). Now, after
    ``4 * patience`` waits with no way round, it backs off the way it came, holds still, and
    then goes on; astar-replan gives up there."""
    grid = load_map("builtin:room-32-32-4")
    schedule = pair_schedule(WALKERS, grid, (21, 14), (2, 3), seed=2, pair=2)
    gl = run_dynamic("global-local", schedule, 2, model=general)
    assert not run_dynamic("astar-replan", schedule, 2).success
    assert gl.success and gl.collisions == 0 and gl.waits < 200


def test_giving_way_again_at_the_same_place_backs_off_further(general: Model) -> None:
    """maze-32-32-2, the map known: walkers held in a one-cell corridor behind and ahead of the
    robot. Backing off 3 cells each time, it waited to the end of its budget (2,664 steps); now
    each give-way at the same place doubles the cells backed off and the hold, it waits while a
    walker stands on its way back, and it arrives. astar-replan gives up there."""
    grid = load_map("builtin:maze-32-32-2")
    schedule = pair_schedule(WALKERS, grid, (13, 24), (26, 26), seed=1, pair=7)
    gl = run_dynamic("global-local", schedule, 4, model=general)
    assert not run_dynamic("astar-replan", schedule, 4).success
    assert gl.success and gl.collisions == 0


def test_the_way_back_cuts_out_the_loops() -> None:
    # came east to (3, 0), went back to (1, 0), stepped aside and back, then east to (2, 0)
    cells = [(0, 0), (1, 0), (2, 0), (3, 0), (2, 0), (1, 0), (1, 1), (1, 0), (2, 0)]
    assert way_back(cells) == [(1, 0), (0, 0)]
    assert way_back([(0, 0), (1, 0), (2, 0)]) == [(1, 0), (0, 0)]
    assert way_back([(0, 0), (1, 0), (0, 0)]) == []  # back where it began
    assert way_back([(5, 5)]) == []


def test_a_wall_out_of_sight_may_have_been_a_walker(general: Model) -> None:
    """maze-32-32-2, the map sensed: ten walkers in the one-cell corridor to the goal. Walkers
    that stood still in the window longer than the belief's ``confirm`` steps were believed walls,
    and once out of sight they stayed walls: no route on what the robot believed, and it waited
    to the end of its budget (2,664 steps). Now, with no route even through the doubtful walls,
    it plans through the walls out of sight, goes to look, and arrives."""
    grid = load_map("builtin:maze-32-32-2")
    schedule = pair_schedule(WALKERS, grid, (31, 17), (31, 29), seed=0, pair=6)
    gl = run_dynamic("global-local", schedule, 2, model=general, known="sensed")
    assert not run_dynamic("astar-replan", schedule, 2, known="sensed").success
    assert gl.success and gl.collisions == 0
