"""``qnav plan --known full|sensed --sense-radius R``: dstar-lite learns the map as it drives,
astar stays the yardstick on the true map, and planners that read the whole map say so."""

from __future__ import annotations

import json

import pytest

from qnav.planners.astar import AStar
from qnav.robot import path_length, validate_path
from qnav.world.load import load_map

MAZE = load_map("builtin:maze-32-32-2")
QUERY = ["plan", "--map", "builtin:maze-32-32-2", "--start", "1,1", "--goal", "31,31"]
OPTIMUM = AStar(MAZE).plan((1, 1), (31, 31)).length


def test_dstar_lite_sensed_json_judges_its_drive_by_the_true_optimum(qnav):
    run = qnav(*QUERY, "--planner", "dstar-lite", "--known", "sensed", "--json")
    assert run.code == 0, run.err
    out = json.loads(run.out)
    assert (out["known"], out["sense_radius"], out["yardstick"]) == ("sensed", 2, False)
    path = [tuple(c) for c in out["path"]]
    assert validate_path(MAZE, path) is None and path[0] == (1, 1) and path[-1] == (31, 31)
    assert out["length"] == pytest.approx(path_length(path))
    assert out["astar_length"] == pytest.approx(OPTIMUM)
    assert out["length_ratio"] == pytest.approx(out["length"] / OPTIMUM) and out["length_ratio"] > 1.2
    assert 0 < out["seen"] < 1 and out["replans"] > 0 and out["collisions"] == 0


def test_a_window_over_the_whole_maze_sees_it_all_and_drives_the_optimum(qnav):
    narrow = json.loads(qnav(*QUERY, "--planner", "dstar-lite", "--known", "sensed", "--json").out)
    wide = json.loads(
        qnav(*QUERY, "--planner", "dstar-lite", "--known", "sensed", "--sense-radius", "40", "--json").out
    )
    assert wide["sense_radius"] == 40 and wide["seen"] == 1.0
    assert wide["length"] == pytest.approx(OPTIMUM)
    assert wide["length"] < narrow["length"]


def test_dstar_lite_on_the_known_map_is_astar_s_length(qnav):
    run = qnav(*QUERY, "--planner", "dstar-lite")
    assert run.code == 0, run.err
    assert f"length {OPTIMUM:.6f}" in run.out and "0 replans, saw 100.0% of the free cells" in run.out


def test_astar_with_known_sensed_is_the_yardstick_on_the_true_map(qnav):
    out = json.loads(qnav(*QUERY, "--planner", "astar", "--known", "sensed", "--json").out)
    assert (out["known"], out["sense_radius"], out["yardstick"]) == ("full", None, True)
    assert out["length"] == pytest.approx(OPTIMUM)
    text = qnav(*QUERY, "--planner", "astar", "--known", "sensed").out
    assert "the yardstick: planned on the true map, not --known sensed" in text


@pytest.mark.parametrize(
    ("extra", "words"),
    [
        (
            ["--planner", "dijkstra", "--known", "sensed"],
            ("planner dijkstra", "--known sensed", "dstar-lite"),
        ),
        (
            ["--planner", "rule", "--known", "sensed", "--sense-radius", "3"],
            ("planner rule", "only the paper's 5x5 window"),
        ),
        (["--planner", "dijkstra", "--known", "sensed"], ("planner dijkstra", "whole map")),
        (["--planner", "dstar-lite", "--sense-radius", "3"], ("--sense-radius", "--known sensed")),
        (
            ["--planner", "dstar-lite", "--known", "sensed", "--sense-radius", "0"],
            ("--sense-radius", "least 1"),
        ),
        (["--planner", "dstar-lite", "--known", "partly"], ("--known", "partly")),
    ],
)
def test_what_cannot_run_is_refused_in_one_line(refused, extra, words):
    refused([*QUERY, *extra], *words)
