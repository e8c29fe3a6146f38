"""The general policy from the command line: builtin:general plans with no training, and the
small CLI fixes that came with it (a negative --yaw in exponent form, scen's planner choices)."""

from __future__ import annotations

import json

from qnav.cli.main import main


def test_global_local_plans_with_the_shipped_model(capsys) -> None:
    code = main(
        [
            "plan",
            "--model",
            "builtin:general",
            "--planner",
            "global-local",
            "--map",
            "builtin:room-32-32-4",
            "--start",
            "22,3",
            "--goal",
            "2,2",
            "--json",
        ]
    )
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["success"] and out["collisions"] == 0
    assert out["policy_share"] > 0.5  # the learned policy drove most of the way


def test_rule_needs_no_model_and_evaluate_runs_it_beside_the_learned_ones(capsys) -> None:
    code = main(
        [
            "evaluate",
            "--model",
            "builtin:general",
            "--map",
            "builtin:random-32-32-10",
            "--pairs",
            "5",
            "--json",
        ]
    )
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    assert {"hybrid", "global-local", "rule", "astar"} <= set(out["planners"])


def test_a_negative_yaw_in_exponent_form_is_read_as_a_value(capsys) -> None:
    code = main(
        [
            "plan",
            "--map",
            "builtin:turtlebot3-world",
            "--world",
            "--start=-2.0,-0.5",
            "--goal=1.5,0.5",
            "--yaw",
            "-1e-3",
            "--json",
        ]
    )
    assert code == 0 and json.loads(capsys.readouterr().out)["success"]


def test_scen_offers_only_the_search_planners(capsys) -> None:
    assert main(["scen", "builtin:arena", "--planner", "rule"]) == 2
    assert "choose from 'astar', 'dijkstra'" in capsys.readouterr().err
