"""The proof that a pair among moving obstacles is impossible: it finds the walker or patrol that
keeps the only one-cell way shut, it does not claim a pair an obstacle can step aside from, and no
robot, planned or random, ever reaches a goal it calls impossible."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from qnav.evaluate.feasibility import blocking_obstacle
from qnav.evaluate.moving import evaluate_dynamic, pair_schedule, run_dynamic
from qnav.planners.astar import AStar
from qnav.robot.headings import HEADING_DX, HEADING_DY, N_HEADINGS
from qnav.robot.motion import can_advance
from qnav.world.ascii import parse_ascii
from qnav.world.generators.registry import generate
from qnav.world.load import load_map
from qnav.world.obstacle_schedule import Obstacle, ObstacleSchedule, ObstacleSpec

# Two rooms joined by a one-cell corridor along row 2 (x = 4..9).
ROOMS = ["....######....", "....######....", "..............", "....######....", "....######...."]
TWO_ROOMS = parse_ascii("\n".join(ROOMS), name="two-rooms")
# The same with a pocket above the corridor at x = 7: a walker there can step out of the way.
POCKET = parse_ascii("\n".join([ROOMS[0], "....###.##....", *ROOMS[2:]]), name="pocket")
START, GOAL = (0, 2), (13, 2)


def _schedule(grid, *obstacles: Obstacle) -> ObstacleSchedule:
    return ObstacleSchedule(grid, START, GOAL, obstacles, period=1, seed=3)


def test_a_walker_pacing_the_only_corridor_is_proof():
    walker = Obstacle("walk", (6, 2), span=2)
    assert blocking_obstacle(_schedule(TWO_ROOMS, walker)) == 0
    # The index is the blocking obstacle's, whatever comes before it.
    aside = Obstacle("walk", (1, 0), span=1)
    assert blocking_obstacle(_schedule(TWO_ROOMS, aside, Obstacle("blink", (2, 4)), walker)) == 2


def test_a_patrol_along_or_across_the_corridor_is_proof():
    along = Obstacle("patrol", (6, 2), axis=(1, 0), span=2)
    across = Obstacle("patrol", (6, 2), axis=(0, 1), span=3)  # walls both sides: it never moves
    assert blocking_obstacle(_schedule(TWO_ROOMS, along)) == 0
    assert blocking_obstacle(_schedule(TWO_ROOMS, across)) == 0


def test_no_proof_where_the_robot_can_get_past():
    # A walker that can reach the pocket lets the robot by; one whose span stops short does not.
    assert blocking_obstacle(_schedule(POCKET, Obstacle("walk", (6, 2), span=2))) is None
    assert blocking_obstacle(_schedule(POCKET, Obstacle("walk", (5, 2), span=1))) == 0
    # A blink is absent part of every cycle; a walker in a room can be walked round.
    assert blocking_obstacle(_schedule(TWO_ROOMS, Obstacle("blink", (6, 2), on=5, off=1))) is None
    assert blocking_obstacle(_schedule(TWO_ROOMS, Obstacle("walk", (11, 2), span=3))) is None
    assert blocking_obstacle(_schedule(TWO_ROOMS)) is None


def test_a_block_too_wide_for_the_corridor_never_enters_it():
    # A 2x2 walker in the left room cannot fit the corridor, so it cannot shut it.
    assert blocking_obstacle(_schedule(TWO_ROOMS, Obstacle("walk", (1, 1), size=(2, 2), span=4))) is None


def _random_robot(schedule: ObstacleSchedule, steps: int, seed: int) -> bool:
    """A robot that moves to a random legal neighbour (or stays) each step: True if it reaches
    the goal. It sees the obstacles as they are, as every robot of a run does."""
    rng = np.random.default_rng(seed)
    world = schedule.world()
    x, y = schedule.start
    for _ in range(steps):
        k = int(rng.integers(N_HEADINGS + 1))
        if k < N_HEADINGS and can_advance(world.free, x, y, k, False):
            x, y = x + int(HEADING_DX[k]), y + int(HEADING_DY[k])
        if (x, y) == schedule.goal:
            return True
        world.step((x, y))
    return False


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 10_000), kind=st.sampled_from(["corridors", "maze"]))
def test_no_robot_reaches_a_goal_proven_impossible(seed, kind):
    grid = generate(kind, 16, 16, seed)
    spec = ObstacleSpec(count=8, period=1, kind="mixed", size=1)
    rng = np.random.default_rng(seed)
    free = grid.free_cells()
    routes = AStar(grid)
    for pair in range(10):
        s, g = (tuple(int(v) for v in free[i]) for i in rng.choice(len(free), 2, replace=False))
        if not routes.plan(s, g).success:
            continue
        schedule = pair_schedule(spec, grid, s, g, seed, pair, routes)
        if blocking_obstacle(schedule) is None:
            continue
        assert not _random_robot(schedule, 3000, seed)
        replan = run_dynamic("astar-replan", schedule, 0, max_steps=4000)
        assert not replan.success and replan.collisions == 0


def test_evaluations_leave_impossible_pairs_out_of_the_possible_success():
    corridor = load_map("builtin:corridor")
    pairs = [((2, 5), (27, 3), 0), ((15, 3), (24, 3), 0), ((2, 3), (5, 4), 0)]
    spec = ObstacleSpec(count=10, period=3, kind="walk")
    ev = evaluate_dynamic(corridor, ["astar-replan", "astar-once"], pairs, spec, seed=0)
    assert ev.impossible == [i for i, b in enumerate(ev.blocked) if b is not None]
    assert ev.impossible  # the walkers shut the corridor on at least one of these
    for name, s in ev.summary().items():
        runs = ev.results[name]
        assert not any(runs[i].success for i in ev.impossible)
        possible = [r.success for i, r in enumerate(runs) if i not in ev.impossible]
        assert s["success_rate_possible"] == (sum(possible) / len(possible) if possible else None)
