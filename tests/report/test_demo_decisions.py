"""The demo's map its table never saw: a seeded random field of the demo map's size, on which the
hybrid's network decides steps (on the demo map itself its table decides them all)."""

from __future__ import annotations

import copy
import math

import numpy as np

from qnav.evaluate.compare import evaluate, random_pairs
from qnav.planners.learned import PLANNER_NAMES, LearnedPlanner
from qnav.report.demo import unseen_map
from qnav.world.load import load_map

PAPER = load_map("builtin:paper-20x20")


def test_the_unseen_map_is_seeded_of_the_demo_maps_size_and_obstacle_share():
    a, b, c = unseen_map(PAPER, 0), unseen_map(PAPER, 0), unseen_map(PAPER, 1)
    assert (a.width, a.height) == (PAPER.width, PAPER.height)
    assert np.array_equal(a.free, b.free) and not np.array_equal(a.free, c.free)
    assert not np.array_equal(a.free, PAPER.free)
    assert abs(a.free.mean() - PAPER.free.mean()) < 0.05


def test_on_the_unseen_map_the_hybrid_network_decides_steps(paper_model):
    model = copy.deepcopy(paper_model)  # trained on the demo's map
    grid = unseen_map(PAPER, 0)
    ev = evaluate(grid, [LearnedPlanner(model, k) for k in PLANNER_NAMES], random_pairs(grid, 10, seed=1))
    for name in PLANNER_NAMES:
        d = ev.to_dict()["planners"][name]
        assert math.isclose(sum(d["decisions"].values()), 1.0)
    assert ev.to_dict()["planners"]["hybrid"]["decisions"]["network"] > 0
