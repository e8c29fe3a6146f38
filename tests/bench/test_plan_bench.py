"""``qnav bench plan``: every planner timed on the same far-apart pairs; the ratios are each
planner's time over A*'s in the same run (no timing is asserted: a shared machine's times
vary)."""

from __future__ import annotations

import json
import math

import pytest

from qnav.bench.plan import BENCH_PLANNERS, MIN_APART, bench_plan, far_pairs, format_plan_bench
from qnav.cli.main import main
from qnav.errors import ArgumentError
from qnav.learn.model import save_model
from qnav.world.ascii import parse_ascii
from qnav.world.generators.random_field import random_field

FIELD = random_field(40, 40, 0.2, seed=2, single_component=True)


def test_far_pairs_are_joined_seeded_and_apart():
    pairs = far_pairs(FIELD, 20, seed=3)
    assert pairs == far_pairs(FIELD, 20, seed=3) and pairs != far_pairs(FIELD, 20, seed=4)
    assert all(math.dist(s, g) >= MIN_APART * 40 for s, g, _ in pairs)
    assert all(FIELD.free[s[1], s[0]] and FIELD.free[g[1], g[0]] for s, g, _ in pairs)


def test_far_pairs_refuse_a_map_without_enough_of_them():
    # Two rooms apart: no free cell is joined to one a quarter of the map away.
    with pytest.raises(ArgumentError, match="apart"):
        far_pairs(parse_ascii("..#####..\n..#####.."), 5, seed=0)


def test_bench_times_every_planner_and_its_ratio_is_to_astar(paper_model):
    bench = bench_plan(FIELD, paper_model, far_pairs(FIELD, 6, seed=1), seed=1, rounds=2)
    d = bench.to_dict()
    assert list(d["planners"]) == list(BENCH_PLANNERS) and d["pairs"] == 6 and d["size"] == "40x40"
    assert d["rounds"] == 2 and d["seed"] == 1
    astar = d["planners"]["astar"]
    assert astar["successes"] == 6 and astar["ratio_median"] == 1.0 and astar["ratio_mean"] == 1.0
    for name, t in d["planners"].items():
        assert t["plans"] == 6 and 0 <= t["successes"] <= 6, name
        assert t["median_ms"] > 0 and t["mean_ms"] > 0
        assert t["ratio_median"] == pytest.approx(t["median_ms"] / astar["median_ms"])
        assert t["ratio_mean"] == pytest.approx(t["mean_ms"] / astar["mean_ms"])
    table = format_plan_bench(bench)
    assert all(name in table for name in BENCH_PLANNERS)


def test_the_cli_prints_json_and_a_table(paper_model, tmp_path, capsys):
    model = save_model(paper_model, tmp_path / "m.npz")
    common = ["bench", "plan", "--model", str(model), "--map", "builtin:paper-20x20", "--pairs", "4"]
    common += ["--rounds", "1"]
    assert main([*common, "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["map"] == "paper-20x20" and d["pairs"] == 4 and set(d["planners"]) == set(BENCH_PLANNERS)
    for t in d["planners"].values():
        assert t["ratio_mean"] == pytest.approx(t["mean_ms"] / d["planners"]["astar"]["mean_ms"])
    assert main(common) == 0
    out = capsys.readouterr().out
    assert "x A* median" in out and "global-local" in out


def test_the_cli_needs_a_model(capsys):
    assert main(["bench", "plan", "--map", "builtin:paper-20x20"]) == 2
    assert "--model" in capsys.readouterr().err
