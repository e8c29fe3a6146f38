"""``qnav plan`` and ``qnav evaluate`` among moving obstacles (``--obstacles N --motion KIND
--period P``, seeded by ``--seed``) and ``qnav evaluate --known sensed``: the same schedules as
the suites build, JSON ``collisions``, the bag's ``/obstacles``, and one-line refusals."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from mcap.reader import make_reader

from qnav.evaluate.moving import pair_schedule, run_dynamic
from qnav.world.load import load_map
from qnav.world.obstacle_schedule import ObstacleSpec

ROOM = ["--map", "builtin:room-32-32-4"]
QUERY = ["plan", *ROOM, "--start", "22,3", "--goal", "2,2"]
WALK = ["--obstacles", "10", "--motion", "walk", "--period", "3"]


def test_plan_among_walking_obstacles_is_the_suites_schedule_run(qnav):
    run = qnav(*QUERY, "--planner", "astar-replan", *WALK, "--seed", "5", "--json")
    assert run.code == 0, run.err
    out = json.loads(run.out)
    assert out["obstacles"] == {"count": 10, "period": 3, "kind": "walk", "size": 1, "placement": "path"}
    assert out["seed"] == 5 and out["collisions"] == 0 and out["success"]
    grid = load_map("builtin:room-32-32-4")
    schedule = pair_schedule(ObstacleSpec(count=10, period=3, kind="walk"), grid, (22, 3), (2, 2), 5)
    same = run_dynamic("astar-replan", schedule, 0)
    assert out["poses"] == [list(p) for p in same.poses] and out["length"] == pytest.approx(same.length)
    assert out["astar_length"] == pytest.approx(same.astar_length) and "seen" not in out


def test_plan_among_obstacles_with_a_sensed_map_reports_what_it_saw(qnav):
    out = json.loads(qnav(*QUERY, "--planner", "astar-replan", *WALK, "--known", "sensed", "--json").out)
    assert out["known"] == "sensed" and 0 < out["seen"] < 1 and out["collisions"] == 0
    text = qnav(*QUERY, "--planner", "astar-once", "--obstacles", "4").out
    assert "astar-once on room-32-32-4 among moving obstacles" in text and "collisions" in text


def test_plan_export_writes_the_obstacles_into_the_bag(qnav, tmp_path: Path):
    bag = tmp_path / "run.mcap"
    run = qnav(*QUERY, "--planner", "astar-replan", *WALK, "--export", bag)
    assert run.code == 0, run.err
    with bag.open("rb") as fh:
        topics = {c.topic for c in make_reader(fh).get_summary().channels.values()}
    assert topics == {"/map", "/plan", "/robot/pose", "/obstacles"}


@pytest.mark.parametrize(
    ("extra", "words"),
    [
        (["--planner", "dstar-lite", *WALK], ("planner dstar-lite", "moving obstacles", "astar-replan")),
        (["--planner", "astar", "--obstacles", "3"], ("planner astar", "planners that can", "hybrid")),
        (
            ["--planner", "astar-once", "--obstacles", "3", "--known", "sensed"],
            ("astar-once", "--known sensed"),
        ),
        (["--planner", "astar-once"], ("astar-once", "only among moving obstacles")),
        (["--motion", "walk"], ("--motion", "--obstacles")),
        (["--period", "3"], ("--period", "--obstacles")),
        (["--seed", "3"], ("--seed", "--obstacles")),
        (["--obstacles", "0"], ("--obstacles", "at least 1")),
        (["--obstacles", "2", "--motion", "fly"], ("--motion", "fly")),
        (["--planner", "hybrid", "--obstacles", "2"], ("--model", "hybrid")),
        (["--planner", "astar-replan", "--obstacles", "2", "--connectivity", "4"], ("--connectivity",)),
        (
            ["--planner", "astar-replan", "--obstacles", "2", "--known", "sensed", "--sense-radius", "3"],
            ("--sense-radius 3", "5x5"),
        ),
    ],
)
def test_plan_refuses_what_cannot_run_among_obstacles(refused, extra, words):
    refused([*QUERY, *extra], *words)


def test_evaluate_among_obstacles_gives_collisions_per_planner(qnav):
    run = qnav("evaluate", *ROOM, "--pairs", "3", *WALK, "--planners", "astar-replan", "astar-once", "--json")
    assert run.code == 0, run.err
    out = json.loads(run.out)
    assert out["obstacles"]["kind"] == "walk" and set(out["planners"]) == {"astar-replan", "astar-once"}
    replan, once = out["planners"]["astar-replan"], out["planners"]["astar-once"]
    assert replan["runs"] == 3 and replan["collisions"] == 0 and replan["success_rate"] == 1.0
    assert once["collisions"] >= 0 and "seen_mean" not in replan
    assert out["impossible_pairs"] == [] and replan["success_rate_possible"] == 1.0


def test_a_pair_no_robot_can_do_is_named_so(qnav):
    # Walkers in the one-cell corridor of builtin:corridor: the one on the route shuts it for ever.
    shut = ["plan", "--map", "builtin:corridor", "--start", "2,5", "--goal", "27,3", *WALK]
    out = json.loads(qnav(*shut, "--planner", "astar-replan", "--json").out)
    assert not out["success"] and out["collisions"] == 0 and isinstance(out["impossible"], int)
    text = qnav(*shut, "--planner", "astar-replan").out
    assert f"no robot can: obstacle {out['impossible']} alone blocks the only way for ever" in text
    ok = json.loads(qnav(*QUERY, "--planner", "astar-replan", *WALK, "--seed", "5", "--json").out)
    assert ok["impossible"] is None
    table = qnav("evaluate", "--map", "builtin:corridor", "--pairs", "8", *WALK, "--planners", "astar-replan")
    assert "pairs proven impossible" in table.out and "possible" in table.out.splitlines()[1]


def test_evaluate_sensed_skips_default_planners_that_cannot_and_refuses_named_ones(qnav, refused):
    run = qnav("evaluate", *ROOM, "--pairs", "3", "--known", "sensed", "--model", "builtin:general", "--json")
    assert run.code == 0, run.err
    out = json.loads(run.out)
    assert "skipping" not in run.err  # every default planner runs sensed
    names = list(out["planners"])
    assert names == [
        "hybrid", "qlearning", "ann", "global-local", "rule", "astar", "dstar-lite", "astar-replan"
    ]
    assert out["known"] == "sensed" and out["sense_radius"] == 2 and out["yardstick"] == ["astar"]
    astar = out["planners"]["astar"]
    assert astar["length_ratio_median"] == 1.0 and astar["seen_mean"] is None
    for name in ("dstar-lite", "astar-replan", "hybrid"):
        assert 0 < out["planners"][name]["seen_mean"] < 1
    assert out["planners"]["dstar-lite"]["success_rate"] == 1.0
    assert out["planners"]["dstar-lite"]["length_ratio_median"] >= 1.0
    text = qnav("evaluate", *ROOM, "--pairs", "2", "--known", "sensed", "--planners", "astar", "dstar-lite")
    assert "replans" in text.out and "astar: the yardstick, planned on the true map" in text.out
    refused(
        ["evaluate", *ROOM, "--known", "sensed", "--planners", "dijkstra"],
        "planner dijkstra",
        "--known sensed",
    )
    refused(
        ["evaluate", *ROOM, "--planners", "astar", "--obstacles", "2"], "planner astar", "moving obstacles"
    )
