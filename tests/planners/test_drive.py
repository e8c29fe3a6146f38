"""The compiled drive of the learned planners equals a straightforward Python drive (the shared
rules called one by one, numpy's network scores, Python's sort), on a static map and among
moving obstacles; and a seeded run among obstacles ends where it did before the drive was
compiled."""

from __future__ import annotations

import copy
import hashlib
import json
import math
from collections import Counter

import numpy as np
import pytest

from qnav.evaluate.compare import random_pairs
from qnav.evaluate.moving import evaluate_dynamic
from qnav.learn.encoders import features, network_key
from qnav.learn.scp import seek_goal
from qnav.learn.transition import allowed, sense
from qnav.planners.astar import AStar
from qnav.planners.drive import Status
from qnav.planners.learned import PLANNER_NAMES, LearnedPlanner
from qnav.robot.kinematics import step_geometry
from qnav.robot.map_arrays import MapSet
from qnav.robot.moving_map_arrays import LiveMaps
from qnav.robot.sensing import goal_direction, goal_distance
from qnav.world.generators.random_field import random_field
from qnav.world.load import load_map
from qnav.world.obstacle_schedule import ObstacleSpec

PAPER = load_map("builtin:paper-20x20")
FIELD = random_field(24, 24, 0.2, seed=5, single_component=True)
SPEC = ObstacleSpec(count=6, period=2, kind="mixed", size=2)


@pytest.fixture(scope="module")
def model(paper_model):
    return copy.deepcopy(paper_model)


def reference_drive(planner, view, pose, goal, max_steps, stall_budget=None, advance=None):
    """The drive written out step by step: ``(poses, actions, reason tag, fallbacks, loops,
    length)``; ``advance(cell)`` moves the obstacles after each step of a live run."""
    model, rules, table = planner.model, planner.rules(), planner.model.table
    net = {"hybrid": model.network, "ann": model.ann, "qlearning": None}[planner.name]
    (x, y, h), (gx, gy) = pose, goal

    def window(cx, cy):
        return int(view.windows[cy * view.width + cx])

    def move(a):
        out = step_geometry(
            view, x, y, h, a, gx, gy, goal_direction(x, y, gx, gy), goal_distance(x, y, gx, gy)
        )
        return int(out[0]), int(out[1]), int(out[2]), float(out[3])

    visits = Counter({(x, y, h, window(x, y)): 1})
    worn, since_new = Counter({(x, y): 1}), 0  # the cell memory; steps since a new cell
    # The cell memory and the hopeless window: on a static map only.
    stale = planner.stale_steps(view.width, view.height) if advance is None else None
    memory = planner.cell_memory and advance is None
    poses, actions, fallbacks, loops, length = [(x, y, h)], [], 0, 0, 0.0
    best, since = goal_distance(x, y, gx, gy), 0
    while True:
        if (x, y) == (gx, gy):
            return poses, actions, "arrived", fallbacks, loops, length
        if len(actions) >= max_steps:
            return poses, actions, "step budget", fallbacks, loops, length
        key, rel, _phi = sense(view, rules, x, y, h, gx, gy)
        mask = int(allowed(view, x, y, h, rel, True))
        moving = [a for a in range(6) if (mask >> a) & 1]
        scores, fell = None, planner.name != "ann"
        row = table.row(int(key)) if planner.name != "ann" else -1
        if row >= 0 and any(table.visits[row, a] > 0 for a in moving):
            scores = {a: table.q[row, a] if table.visits[row, a] > 0 else -math.inf for a in moving}
            fell = False
        elif net is not None:
            paper = network_key(rules, view, key, x, y, h, gx, gy, rel, goal_distance(x, y, gx, gy))
            s = net.scores(features(int(paper))[None, :].astype(np.float64))[0]
            scores = {a: s[a] for a in moving}
        if scores is None:
            first = int(seek_goal(mask, rel))
            ranked = [first, *(a for a in moving if a != first)]
        else:
            ranked = sorted(moving, key=lambda a: (-scores[a], a))
        fallbacks += fell
        outs = [(a, move(a)) for a in ranked]
        seen = [visits[(x2, y2, h2, window(x2, y2))] for _a, (x2, y2, h2, _m) in outs]
        i = seen.index(0) if 0 in seen else seen.index(min(seen))
        if memory and i != 0 and seen[i] == 0:  # an escape: to the least-worn cell
            new = [j for j in range(len(outs)) if seen[j] == 0]
            i = min(new, key=lambda j: (worn[outs[j][1][:2]], j))
        loops += i != 0
        a, (x, y, h, moved) = outs[i]
        actions.append(a)
        length += moved
        poses.append((x, y, h))
        state = (x, y, h, window(x, y))
        if advance is not None:
            advance((x, y))
        visits[state] += 1
        since_new += 1
        if moved > 0:
            worn[(x, y)] += 1
            since_new = 0 if worn[(x, y)] == 1 else since_new
        if visits[state] > planner.max_revisits:
            return poses, actions, "loop", fallbacks, loops, length
        if stale is not None and since_new >= stale and (x, y) != (gx, gy):
            return poses, actions, "hopeless", fallbacks, loops, length
        if stall_budget is not None:
            d = goal_distance(x, y, gx, gy)
            best, since = (d, 0) if d < best - 1e-9 else (best, since + 1)
            if since >= stall_budget and (x, y) != (gx, gy):
                return poses, actions, "stall", fallbacks, loops, length


@pytest.mark.parametrize("memory", [True, False])
@pytest.mark.parametrize("kind", PLANNER_NAMES)
def test_the_compiled_drive_equals_the_reference_on_static_maps(model, kind, memory):
    planner = LearnedPlanner(model, kind, cell_memory=memory, stale_sides=1.0 if memory else None)
    tags = Counter()
    for grid in (PAPER, FIELD):
        view = MapSet.build([grid], model.config.learning.corner_cutting).view()
        for i, (s, g, h) in enumerate(random_pairs(grid, 12, seed=21)):
            stall = (None, 3, 6)[i % 3]
            budget = 4 * (grid.width + grid.height)
            run = planner.drive(grid, (*s, h), g, budget, stall)
            poses, actions, tag, fallbacks, loops, length = reference_drive(
                planner, view, (*s, h), g, budget, stall
            )
            assert run.poses == poses and run.actions == actions, (grid.name, i)
            assert (run.reason.split(":")[0] or "arrived") == tag
            assert (run.fallbacks, run.loops, run.turns) == (fallbacks, loops, sum(a != 0 for a in actions))
            assert run.length == length  # summed in the same order: equal, not close
            tags[tag] += 1
    assert tags["arrived"] >= 5 and len(tags) >= 2  # arrivals and at least one other ending


@pytest.mark.parametrize("kind", PLANNER_NAMES)
def test_the_compiled_drive_equals_the_reference_among_moving_obstacles(model, kind):
    planner = LearnedPlanner(model, kind)
    cc = model.config.learning.corner_cutting
    differ = 0
    for i, (s, g, h) in enumerate(random_pairs(PAPER, 10, seed=4)):
        schedule = SPEC.schedule(PAPER, s, g, 100 + i, route=AStar(PAPER).plan(s, g).path)
        budget = 4 * (PAPER.width + PAPER.height)
        live = LiveMaps(MapSet.build([PAPER], cc), schedule, cc)
        poses, actions, tag, *_ = reference_drive(
            planner, live.view, (*s, h), g, budget, advance=live.advance
        )
        run = planner.run(schedule, h, max_steps=budget)
        assert run.poses == poses and run.steps == len(actions), i
        assert (run.reason.split(":")[0] or "arrived") == tag and run.collisions == 0
        assert run.turns == sum(a != 0 for a in actions)
        differ += run.poses != planner.plan(PAPER, s, g, h).poses
    assert differ >= 1  # the obstacles changed some drive


def test_a_drive_runs_step_by_step_as_in_one_call(model):
    planner = LearnedPlanner(model, "hybrid")
    view = MapSet.build([PAPER], False).view()
    for s, g, h in random_pairs(PAPER, 6, seed=9):
        whole = planner._run(view, (*s, h), g, 160, 4)
        whole.step()
        stepped = planner._run(view, (*s, h), g, 160, 4)
        while stepped.step(1) == Status.RUNNING:
            pass
        assert stepped.status == whole.status and stepped.poses() == whole.poses()
        assert stepped.actions() == whole.actions() and stepped.length == whole.length


#: A regression pin: per run of the seeded evaluation below, its steps, last pose, reason tag and
#: the first 12 hex digits of the SHA-1 of its poses as JSON. First recorded before the drive was
#: compiled (the Python loops of planners/learned.py and evaluate/moving.py); re-recorded from
#: the code as of the trained-network change (the paper rule and backprop trained to
#: convergence, the tests' model fitting its networks to early stopping), which changed every
#: run that goes through a network: the hybrid arrives in 4 of 6 (36, 13, 21 and 36 steps),
#: the ANN alone in 3, and the table's last run in 118 steps instead of 128. Re-recorded when
#: the networks' default fitting became mini-batches (issue 20): the table's runs (``qlearning``)
#: are unchanged; of the hybrid's, the 3 that the network decides somewhere changed (the fourth
#: arrives in 20 steps instead of 36), and 5 of the ANN's 6.
BEFORE = {
    "hybrid": [
        [36, [3, 2, 6], "", "1226146d9308"],
        [13, [19, 11, 6], "", "e328bae14ff2"],
        [21, [9, 0, 2], "", "26669e0fb6b4"],
        [20, [19, 7, 6], "", "b23659c4da77"],
        [160, [6, 3, 6], "step budget", "aca3a36d485b"],
        [160, [6, 15, 2], "step budget", "6b524b005cc2"],
    ],
    "qlearning": [
        [18, [3, 2, 6], "", "0e273ba0d692"],
        [13, [19, 11, 6], "", "e328bae14ff2"],
        [26, [9, 0, 2], "", "5fa0f8214c3c"],
        [76, [19, 7, 6], "", "ba3d8344fc77"],
        [160, [6, 3, 4], "step budget", "12a570c635b5"],
        [118, [7, 15, 4], "", "07e4ccc481e8"],
    ],
    "ann": [
        [22, [3, 2, 6], "", "21c763280712"],
        [8, [19, 11, 6], "", "0edb62590fba"],
        [160, [12, 9, 1], "step budget", "84cbbdf717e1"],
        [65, [19, 7, 6], "", "71e1be757667"],
        [160, [6, 3, 3], "step budget", "8257eaa3aebb"],
        [160, [11, 7, 6], "step budget", "9cd8eb92f18a"],
    ],
}


def test_a_seeded_run_among_moving_obstacles_ends_as_before(model):
    pairs = random_pairs(PAPER, 6, seed=11)
    # The budget these were pinned with (4 * (width + height)); the evaluator's default is now
    # larger (drive_budget), which lets some of these runs go on.
    budget = 4 * (PAPER.width + PAPER.height)
    ev = evaluate_dynamic(PAPER, list(PLANNER_NAMES), pairs, SPEC, model=model, seed=3, max_steps=budget)
    for name, runs in ev.results.items():
        got = [
            [
                r.steps,
                list(r.poses[-1]),
                r.reason.split(":")[0],
                hashlib.sha1(json.dumps([list(p) for p in r.poses]).encode()).hexdigest()[:12],
            ]
            for r in runs
        ]
        assert got == BEFORE[name], name
