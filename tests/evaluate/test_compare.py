"""Every planner on many start/goal pairs against A*: the pairs, the summaries, the table, JSON."""

from __future__ import annotations

import copy
import json
import math
import statistics
from collections import Counter

import numpy as np
import pytest

from qnav.errors import ArgumentError
from qnav.evaluate.compare import Evaluation, evaluate, format_table, random_pairs
from qnav.planners.astar import AStar
from qnav.planners.learned import PLANNER_NAMES, LearnedPlanner
from qnav.planners.registry import SearchPlanner
from qnav.robot import path_turns
from qnav.world.ascii import parse_ascii
from qnav.world.generators.random_field import random_field
from qnav.world.load import load_map

PAPER = load_map("builtin:paper-20x20")
ROOMS = load_map("builtin:room-32-32-4")


@pytest.fixture(scope="module")
def model(paper_model):
    return copy.deepcopy(paper_model)


@pytest.fixture(scope="module")
def learned_evaluation(model) -> Evaluation:
    planners = [*(LearnedPlanner(model, k) for k in PLANNER_NAMES), SearchPlanner("astar")]
    return evaluate(ROOMS, planners, random_pairs(ROOMS, 25, seed=3))


# -- random_pairs ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "grid",
    [PAPER, ROOMS, random_field(20, 15, 0.35, seed=4)],  # the last has several regions
    ids=["paper", "rooms", "random-35%"],
)
def test_random_pairs_are_seeded_distinct_and_joined(grid):
    pairs = random_pairs(grid, 60, seed=7)
    assert len(pairs) == 60
    assert pairs == random_pairs(grid, 60, seed=7)
    assert pairs != random_pairs(grid, 60, seed=8)
    assert random_pairs(grid, 10, seed=7) == pairs[:10]  # a prefix of a longer draw
    search = AStar(grid)
    for start, goal, heading in pairs:
        assert start != goal
        assert grid.is_free(start) and grid.is_free(goal)
        assert isinstance(heading, int) and 0 <= heading < 8
        assert search.plan(start, goal).success, (start, goal)
    assert len({p[:2] for p in pairs}) > 50
    assert len({p[2] for p in pairs}) == 8


def test_random_pairs_join_diagonally_only_with_corner_cutting():
    grid = parse_ascii(".#.\n#.#", name="diagonals")
    with pytest.raises(ArgumentError, match="joined"):
        random_pairs(grid, 3, seed=0)
    pairs = random_pairs(grid, 20, seed=0, corner_cutting=True)
    assert {c for p in pairs for c in p[:2]} == {(0, 0), (2, 0), (1, 1)}  # one diagonal region
    search = AStar(grid, corner_cutting=True)
    assert all(search.plan(s, g).success for s, g, _ in pairs)


@pytest.mark.parametrize("n", [0, -3])
def test_random_pairs_refuses_a_count_below_one(n):
    with pytest.raises(ArgumentError, match="at least 1"):
        random_pairs(PAPER, n)


def test_random_pairs_refuses_a_map_with_no_joined_cells():
    with pytest.raises(ArgumentError, match="no two free cells"):
        random_pairs(parse_ascii(".#\n##"), 1)


# -- search planners ---------------------------------------------------------------------------


def test_astar_and_dijkstra_solve_every_pair_optimally():
    pairs = random_pairs(ROOMS, 40, seed=1)
    seen = []
    ev = evaluate(ROOMS, [SearchPlanner("astar"), SearchPlanner("dijkstra")], pairs, progress=seen.append)
    assert seen == list(range(1, 41))
    assert ev.map == ROOMS.name and ev.pairs == pairs
    assert [r.success for r in ev.reference] == [True] * 40
    for name in ("astar", "dijkstra"):
        s = ev.summaries[name]
        assert s.pairs == 40 and s.successes == 40 and s.success_rate == 1.0
        assert s.failures == {} and s.collisions == 0
        turns = [path_turns(r.path, h) for r, (_, _, h) in zip(ev.results[name], pairs, strict=True)]
        assert s.turns_mean == pytest.approx(np.mean(turns))
        steps = [len(r.path) - 1 + t for r, t in zip(ev.results[name], turns, strict=True)]
        assert s.steps_mean == pytest.approx(np.mean(steps))
    # A* against A* is exactly 1; Dijkstra finds the same optimal lengths, summed in another
    # order, so its ratios are 1 to the last bits.
    assert ev.summaries["astar"].length_ratio_mean == 1.0
    assert ev.summaries["astar"].length_ratio_median == 1.0
    for r, ref in zip(ev.results["dijkstra"], ev.reference, strict=True):
        assert r.length == pytest.approx(ref.length, rel=1e-12)
    assert ev.summaries["dijkstra"].length_ratio_mean == pytest.approx(1.0, abs=1e-12)
    assert ev.summaries["dijkstra"].length_ratio_median == pytest.approx(1.0, abs=1e-12)


# -- learned planners --------------------------------------------------------------------------


def test_learned_summaries_match_the_per_pair_results(learned_evaluation):
    ev = learned_evaluation
    assert set(ev.summaries) == {*PLANNER_NAMES, "astar"}
    for name, results in ev.results.items():
        s = ev.summaries[name]
        assert len(results) == s.pairs == len(ev.pairs) == 25
        for r, (start, goal, heading) in zip(results, ev.pairs, strict=True):
            assert r.path[0] == start and r.success == (r.path[-1] == goal)
            if r.poses:
                assert r.poses[0] == (start[0], start[1], heading)
        wins = [r for r in results if r.success]
        assert s.successes == len(wins) and s.success_rate == len(wins) / 25
        fails = Counter(r.reason.split(":")[0] for r in results if not r.success)
        assert s.failures == dict(fails)
        assert sum(s.failures.values()) == s.pairs - s.successes
        assert set(s.failures) <= {"loop", "step budget"}
        assert s.collisions == 0 == sum(r.collisions for r in results)
        # The wall time around each plan() call, which holds the planner's own timing.
        assert s.seconds_per_plan == pytest.approx(sum(ev.seconds[name]) / 25)
        assert all(t >= r.seconds for t, r in zip(ev.seconds[name], results, strict=True))
        ratios = [r.length / ref.length for r, ref in zip(results, ev.reference, strict=True) if r.success]
        assert all(x >= 1 - 1e-9 for x in ratios), name  # no planner beats A*
        if ratios:
            assert s.length_ratio_mean == pytest.approx(np.mean(ratios))
            assert s.length_ratio_median == pytest.approx(statistics.median(ratios))
            assert s.length_ratio_mean >= 1 - 1e-9 and s.length_ratio_median >= 1 - 1e-9
            assert s.turns_mean == pytest.approx(np.mean([r.turns for r in wins]))
            assert s.steps_mean == pytest.approx(np.mean([r.steps for r in wins]))
        else:
            assert s.length_ratio_mean is None and s.turns_mean is None
    assert ev.summaries["astar"].successes == 25
    assert all(ev.summaries[k].successes > 0 for k in PLANNER_NAMES)


def test_a_planner_that_never_arrives_is_summarised_as_failures(model):
    """A step budget of 1 on pairs at least 2 apart: nothing arrives, every failure is counted."""

    class OneStep(LearnedPlanner):
        def plan(self, grid, start, goal, heading=0):  # type: ignore[override]
            return super().plan(grid, start, goal, heading, max_steps=1)

    pairs = [
        p
        for p in random_pairs(PAPER, 30, seed=2)
        if max(abs(a - b) for a, b in zip(*p[:2], strict=True)) >= 2
    ]
    ev = evaluate(PAPER, [OneStep(model, "hybrid")], pairs)
    s = ev.summaries["hybrid"]
    assert s.successes == 0 and s.failures == {"step budget": len(pairs)}
    assert s.length_ratio_mean is None and s.length_ratio_median is None
    assert s.turns_mean is None and s.steps_mean is None
    line = next(x for x in format_table(ev).splitlines() if x.startswith("hybrid"))
    assert f"0/{len(pairs)}" in line and f"step budget {len(pairs)}" in line and " - " in line


def test_format_table_has_a_row_per_planner(learned_evaluation):
    ev = learned_evaluation
    text = format_table(ev)
    lines = text.splitlines()
    assert lines[0] == f"{ROOMS.name}: 25 start/goal pairs"
    assert lines[1].split()[:2] == ["planner", "success"]
    assert len(lines) == 2 + len(ev.summaries)
    for line, (name, s) in zip(lines[2:], ev.summaries.items(), strict=True):
        assert line.split()[0] == name
        assert f"{s.successes}/{s.pairs}" in line.replace(" ", "")
    for name in (*PLANNER_NAMES, "astar"):
        assert name in text


def test_to_dict_is_json(learned_evaluation):
    ev = learned_evaluation
    d = json.loads(json.dumps(ev.to_dict(), allow_nan=False))
    assert d["map"] == ROOMS.name and d["pairs"] == 25
    assert set(d["planners"]) == {*PLANNER_NAMES, "astar"}
    for name, p in d["planners"].items():
        s = ev.summaries[name]
        assert p["planner"] == name and p["successes"] == s.successes
        assert p["success_rate"] == s.success_rate and p["failures"] == s.failures
        for key in ("length_ratio_mean", "length_ratio_median", "turns_mean", "steps_mean"):
            assert p[key] is None or (isinstance(p[key], float) and math.isfinite(p[key]))
        assert p["collisions"] == 0


def test_who_decided_is_pooled_over_every_pair_for_each_learned_planner(learned_evaluation):
    ev = learned_evaluation
    for name in PLANNER_NAMES:
        s, results = ev.summaries[name], ev.results[name]
        d = s.to_dict()
        assert math.isclose(sum(d["decisions"].values()), 1.0), name
        steps = sum(r.steps for r in results)  # solved or not
        assert sum(d["decision_steps"].values()) == steps
        assert d["shield_vetoes"]["count"] == sum(r.decisions.vetoes for r in results)
        assert d["shield_vetoes"]["share"] == pytest.approx(d["shield_vetoes"]["count"] / steps)
        assert d["decision_steps"]["escape"] == sum(r.loops for r in results)
    assert "decisions" not in ev.summaries["astar"].to_dict()
    head, *rows = format_table(ev).splitlines()[1:]
    assert head.split()[8:14] == ["vetoes", "table", "net", "rule", "escape", "route"]
    astar = next(r for r in rows if r.startswith("astar"))
    assert astar.split()[7:13] == ["-"] * 6
    hybrid = ev.summaries["hybrid"].to_dict()
    line = next(r for r in rows if r.startswith("hybrid"))
    assert f"{100 * hybrid['shield_vetoes']['share']:.1f}%" == line.split()[7]


def test_each_planner_plans_once_on_the_warm_up_map_before_its_timed_plans():
    """The first plan of a process loads (or compiles) a planner's kernels: evaluate makes that
    plan on the small warm-up map, untimed, so the timed plans are all alike."""
    grid = load_map("builtin:arena")
    seen: list[str] = []

    class Counting(SearchPlanner):
        def plan(self, g, start, goal, heading=0):  # type: ignore[no-untyped-def]
            seen.append(g.name)
            return super().plan(g, start, goal, heading)

    pairs = random_pairs(grid, 4, seed=3)
    ev = evaluate(grid, [Counting("astar")], pairs)
    assert seen == ["warm-up"] + [grid.name] * 4 and len(ev.seconds["astar"]) == 4
