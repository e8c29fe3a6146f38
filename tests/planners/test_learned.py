"""The learned planners (hybrid, qlearning, ann): runs that replay under the move rule, the SCP
shield on many random maps, loop handling, the step budget, unseen maps, the Gymnasium closed
loop and model files."""

from __future__ import annotations

import copy
import math
from collections import Counter

import gymnasium as gym
import numpy as np
import pytest

from qnav.env import ENV_ID
from qnav.errors import ArgumentError
from qnav.evaluate.compare import random_pairs
from qnav.learn.model import Model, load_model, save_model
from qnav.learn.network import Network
from qnav.learn.qlearning import TrainConfig
from qnav.learn.scp import allowed_actions
from qnav.learn.table import QTable, find_or_insert
from qnav.learn.transition import sense
from qnav.planners.learned import PLANNER_NAMES, LearnedPlanner
from qnav.planners.registry import make_planner
from qnav.robot import Action, Heading, Pose, path_length, step, validate_path
from qnav.robot.map_arrays import MapSet
from qnav.world.ascii import parse_ascii
from qnav.world.generators.maze import perfect_maze
from qnav.world.generators.random_field import random_field
from qnav.world.load import load_map

PAPER = load_map("builtin:paper-20x20")
STOP = int(Action.STOP)
OPEN_ROOM = parse_ascii("\n".join(["." * 9] * 9), name="open-9x9")


@pytest.fixture(scope="module")
def model(paper_model: Model) -> Model:
    """A small model: random starts and goals on the paper map, two short hybrid cycles."""
    return copy.deepcopy(paper_model)


def check_run(planner: LearnedPlanner, grid, start, goal, heading, result) -> None:
    """Every invariant of a learned run: the poses replay from the start under the move rule,
    no collision, free cells only, the counts, success and failure as documented."""
    assert result.planner == planner.name
    assert result.collisions == 0
    moves = result.actions[:-1] if result.success else result.actions
    pose = Pose(start[0], start[1], Heading(int(heading) % 8))
    replayed = [(pose.x, pose.y, int(pose.heading))]
    for a in moves:
        assert a != STOP
        out = step(grid, pose, Action(a))
        assert not out.collided
        pose = out.pose
        replayed.append((pose.x, pose.y, int(pose.heading)))
    assert result.poses == replayed
    # Each action is one the SCP allows there, and leads to a pose not yet entered whenever
    # some allowed action does (the loop rule).
    entered = {result.poses[0]}
    for (x, y, h), a, nxt in zip(result.poses, moves, result.poses[1:], strict=False):
        pose = Pose(x, y, Heading(h))
        allowed = allowed_actions(grid, pose, goal)
        assert Action(a) in allowed
        reachable = {
            (o.pose.x, o.pose.y, int(o.pose.heading)) for o in (step(grid, pose, b) for b in allowed)
        }
        if reachable - entered:
            assert nxt not in entered
        entered.add(nxt)
    assert all(grid.is_free((x, y)) for x, y, _ in result.poses)
    cells = [start]
    for x, y, _ in result.poses[1:]:
        if (x, y) != cells[-1]:
            cells.append((x, y))
    assert result.path == cells
    assert validate_path(grid, result.path) is None
    assert result.steps == len(moves)
    assert result.turns == sum(a != int(Action.FORWARD) for a in moves)
    assert 0 <= result.loops <= result.steps and 0 <= result.fallbacks <= result.steps
    assert all((x, y) != goal for x, y, _ in result.poses[:-1])  # it stops on arrival
    visits = Counter(result.poses)
    assert max(visits.values()) <= planner.max_revisits + 1
    if result.success:
        assert result.reason == ""
        assert result.path[-1] == goal and result.actions[-1] == STOP
        assert result.length == pytest.approx(path_length(result.path), abs=1e-9)
    else:
        assert math.isinf(result.length)
        assert result.reason.startswith(("loop", "step budget")), result.reason
        assert result.path[-1] != goal
        assert STOP not in result.actions
        if result.reason.startswith("loop"):
            assert max(visits.values()) == planner.max_revisits + 1
        d = result.to_dict()
        assert d["success"] is False and d["length"] is None


def run_pairs(planner, grid, pairs, **kwargs):
    out = []
    for s, g, h in pairs:
        r = planner.plan(grid, s, g, h, **kwargs)
        check_run(planner, grid, s, g, h, r)
        out.append(r)
    return out


# -- single runs ---------------------------------------------------------------------------------


@pytest.mark.parametrize("kind", PLANNER_NAMES)
def test_runs_on_the_training_map_replay_under_the_move_rule(model, kind):
    planner = LearnedPlanner(model, kind)
    results = run_pairs(planner, PAPER, random_pairs(PAPER, 30, seed=1))
    assert sum(r.success for r in results) >= 20
    # The paper's own query.
    r = planner.plan(PAPER, (1, 18), (18, 1), Heading.EAST)
    check_run(planner, PAPER, (1, 18), (18, 1), 0, r)
    assert r.success and r.length >= 17 * math.sqrt(2) - 1e-9


@pytest.mark.parametrize("kind", PLANNER_NAMES)
def test_a_step_budget_of_three_on_a_far_goal_fails(model, kind):
    planner = LearnedPlanner(model, kind)
    r = planner.plan(PAPER, (1, 18), (18, 1), Heading.EAST, max_steps=3)
    check_run(planner, PAPER, (1, 18), (18, 1), 0, r)
    assert not r.success and r.reason.startswith("step budget") and "3 steps" in r.reason
    assert len(r.actions) == r.steps == 3 and len(r.poses) == 4
    assert math.isinf(r.length)


@pytest.mark.parametrize("kind", PLANNER_NAMES)
def test_the_default_step_budget_is_steps_per_side_times_width_plus_height(model, kind):
    maze = perfect_maze(15, 15, seed=2)
    planner = LearnedPlanner(model, kind, steps_per_side=1)
    budget = maze.width + maze.height
    pairs = random_pairs(maze, 20, seed=3)
    results = run_pairs(planner, maze, pairs)
    for r, (s, _, _) in zip(results, pairs, strict=True):
        assert r.path[0] == s and r.steps <= budget
        if r.reason.startswith("step budget"):
            assert r.steps == budget and f"{budget} steps" in r.reason
    assert any(r.reason.startswith("step budget") for r in results)


@pytest.mark.parametrize("kind", PLANNER_NAMES)
def test_a_start_on_the_goal_stops_at_once(model, kind):
    planner = LearnedPlanner(model, kind)
    r = planner.plan(PAPER, (5, 5), (5, 5), Heading.WEST)
    check_run(planner, PAPER, (5, 5), (5, 5), 4, r)
    assert r.success and r.actions == [STOP] and r.path == [(5, 5)] and r.poses == [(5, 5, 4)]
    assert r.length == 0.0 and r.steps == 0 and r.turns == 0


def test_planning_is_deterministic(model):
    pairs = random_pairs(PAPER, 10, seed=5)
    for kind in PLANNER_NAMES:
        a = [LearnedPlanner(model, kind).plan(PAPER, s, g, h) for s, g, h in pairs]
        b = [LearnedPlanner(model, kind).plan(PAPER, s, g, h) for s, g, h in pairs]
        assert [r.actions for r in a] == [r.actions for r in b]


# -- loops -----------------------------------------------------------------------------------------


@pytest.mark.parametrize("kind", PLANNER_NAMES)
@pytest.mark.parametrize("max_revisits", [1, 2, 3, 5])
def test_a_robot_walled_in_turns_until_a_pose_repeats_and_fails_with_loop(model, kind, max_revisits):
    """The start cell has no free neighbour: only turns are allowed, every heading comes round
    again, and the run ends as a loop once a pose is entered more than ``max_revisits`` times."""
    grid = parse_ascii(".#.\n##.\n...", name="walled-in")
    planner = LearnedPlanner(model, kind, max_revisits=max_revisits, cell_memory=False, stale_sides=None)
    r = planner.plan(grid, (0, 0), (2, 0), Heading.NORTH, max_steps=1000)
    check_run(planner, grid, (0, 0), (2, 0), 2, r)
    assert not r.success and r.reason.startswith("loop")
    assert r.path == [(0, 0)] and r.turns == r.steps > 0
    visits = Counter(r.poses)
    assert max(visits.values()) == max_revisits + 1
    assert sum(v == max_revisits + 1 for v in visits.values()) == 1  # only the last pose got there
    assert r.poses[-1] in visits and visits[r.poses[-1]] == max_revisits + 1
    assert len(visits) == 8  # it turned through every heading before any pose came round twice
    if max_revisits > 1:
        assert r.loops > 0


def alternating_model(grid, start, goal) -> Model:
    """A hand-made table for the 8 headings on ``start`` aiming at ``goal``: left45 best when
    the heading is even, right45 when odd (so the greedy robot turns back and forth), the other
    turns next, forward worst; every action tried. The networks are untrained."""
    config = TrainConfig()
    view = MapSet.build([grid], False).view()
    rules = config.rules()
    table = QTable(1 << 8)
    wanted: dict[int, int] = {}
    for h in range(8):
        key, _, _ = sense(view, rules, *start, h, *goal)
        best = Action.LEFT45 if h % 2 == 0 else Action.RIGHT45
        assert wanted.setdefault(int(key), best) == best  # headings sharing a key agree
        row = find_or_insert(table.keys, table.size, np.int64(key))
        table.q[row] = [0.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.0]
        table.q[row, best] = 3.0
        table.visits[row, :6] = 1
    return Model(table, config, network=Network.initial(10, "paper", 0), ann=Network.initial(10, "paper", 1))


@pytest.mark.parametrize("kind", ["qlearning", "hybrid"])
@pytest.mark.parametrize("max_revisits", [1, 3])
def test_a_table_that_turns_back_and_forth_is_broken_out_of(kind, max_revisits):
    start, goal = (4, 4), (8, 4)
    # The loop breaker alone: the cell memory and the hopeless window off.
    table = alternating_model(OPEN_ROOM, start, goal)
    planner = LearnedPlanner(table, kind, max_revisits=max_revisits, cell_memory=False, stale_sides=None)
    r = planner.plan(OPEN_ROOM, start, goal, Heading.NORTH)
    check_run(planner, OPEN_ROOM, start, goal, 2, r)
    # Facing north with the goal 90 degrees right, the table turns left45 (to heading 3), where
    # it wants right45 straight back: the loop rule takes the next choice, left45, instead; so
    # again at heading 5. At heading 7 the goal is 45 degrees off and the SCP forces forward.
    assert r.actions[:6] == [Action.LEFT45] * 5 + [Action.FORWARD]
    assert [p[2] for p in r.poses[:6]] == [2, 3, 4, 5, 6, 7]
    assert r.loops >= 2
    assert r.fallbacks > 0  # off the start cell the table knows nothing
    assert r.success or r.reason.startswith("loop")


# -- the shield ------------------------------------------------------------------------------------


def test_the_shield_holds_over_ten_thousand_steps_on_random_maps(model):
    total = Counter()
    for seed in range(3):
        grid = random_field(28, 28, 0.15 + 0.05 * seed, seed=seed)
        pairs = random_pairs(grid, 22, seed=seed)
        for kind in PLANNER_NAMES:
            planner = LearnedPlanner(model, kind)
            for r in run_pairs(planner, grid, pairs):
                total[kind] += r.steps
                assert r.collisions == 0
    assert sum(total.values()) >= 10_000, total
    assert all(v > 1000 for v in total.values()), total


@pytest.mark.parametrize(
    "grid",
    [
        load_map("builtin:arena"),
        random_field(40, 25, 0.3, seed=7),
        load_map("builtin:four-rooms"),
    ],
    ids=["arena", "random-40x25", "four-rooms"],
)
def test_maps_the_model_never_saw(model, grid):
    pairs = random_pairs(grid, 15, seed=4)
    for kind in PLANNER_NAMES:
        results = run_pairs(LearnedPlanner(model, kind), grid, pairs)
        assert any(r.success for r in results), kind


# -- construction ----------------------------------------------------------------------------------


def test_planners_refuse_models_without_the_network_they_need(model):
    bare = Model(model.table, model.config)
    with pytest.raises(ArgumentError, match="ANN"):
        LearnedPlanner(bare, "ann")
    with pytest.raises(ArgumentError, match="network"):
        LearnedPlanner(bare, "hybrid")
    with pytest.raises(ArgumentError, match="sarsa"):
        LearnedPlanner(model, "sarsa")
    with pytest.raises(ArgumentError, match="model"):
        make_planner("hybrid", None)
    # The table alone drives qlearning.
    planner = LearnedPlanner(bare, "qlearning")
    r = planner.plan(PAPER, (1, 18), (18, 1))
    check_run(planner, PAPER, (1, 18), (18, 1), 0, r)
    assert make_planner("qlearning", bare).name == "qlearning"


# -- the Gymnasium closed loop --------------------------------------------------------------------


@pytest.mark.parametrize("kind", PLANNER_NAMES)
def test_act_drives_the_gymnasium_env_without_a_collision(model, kind):
    """``act`` in the closed loop of ``qnav/GridNav-v0``: every action allowed, no collision; and
    until the robot first comes back to a pose, the same actions as ``plan`` (which then
    applies its loop rule, which ``act`` has no memory for)."""
    planner = LearnedPlanner(model, kind)
    env = gym.make(ENV_ID, map=PAPER)
    steps = compared = 0
    for episode in range(12):
        obs, info = env.reset(seed=episode)
        (x, y, heading), goal = info["pose"], info["goal"]
        planned = planner.plan(PAPER, (x, y), goal, heading).actions
        seen, prefix, i = {info["pose"]}, True, 0
        while True:
            a = planner.act(obs, info)
            assert a != Action.STOP and info["action_mask"][a] == 1
            obs, _, terminated, truncated, info = env.step(int(a))
            steps += 1
            assert not info["collision"]
            assert PAPER.is_free(info["pose"][:2])
            if prefix and info["pose"] not in seen:
                assert planned[i] == a, (episode, i)
                compared += 1
                seen.add(info["pose"])
            else:
                prefix = False  # here plan() would have steered away from a pose it had entered
            i += 1
            if terminated or truncated:
                assert terminated == info["success"]
                if prefix and terminated:
                    assert planned[i:] == [STOP]
                break
    assert steps > 100 and compared > 40
    env.close()


def test_act_stops_when_nothing_is_allowed(model):
    planner = LearnedPlanner(model, "hybrid")
    info = {"action_mask": np.zeros(7, dtype=np.int8), "state_key": 0, "pose": (0, 0, 0), "goal": (1, 1)}
    assert planner.act(np.zeros(28, dtype=np.int64), info) == Action.STOP


# -- model files ---------------------------------------------------------------------------------


def test_save_and_load_keep_every_planner_identical(model, tmp_path):
    path = save_model(model, tmp_path / "m.npz")
    loaded = load_model(path)
    assert loaded.network is not None and loaded.ann is not None
    grids = [PAPER, load_map("builtin:four-rooms")]
    for kind in PLANNER_NAMES:
        before, after = LearnedPlanner(model, kind), LearnedPlanner(loaded, kind)
        for grid in grids:
            for s, g, h in random_pairs(grid, 10, seed=8):
                a, b = before.plan(grid, s, g, h), after.plan(grid, s, g, h)
                assert a.actions == b.actions and a.poses == b.poses
                assert (a.success, a.length, a.reason, a.fallbacks, a.loops) == (
                    b.success,
                    b.length,
                    b.reason,
                    b.fallbacks,
                    b.loops,
                )
