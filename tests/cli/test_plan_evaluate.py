"""``qnav plan`` with the learned planners and ``qnav evaluate``, on a model with both networks
(built once by the pipeline) and on one ``qnav train`` wrote without them."""

from __future__ import annotations

import json
import math

import pytest

from qnav.learn.model import load_model, save_model
from qnav.planners.learned import LearnedPlanner
from qnav.robot import path_length, validate_path
from qnav.world.builtin import data_path
from qnav.world.load import load_map

PAPER = load_map("builtin:paper-20x20")
QUERY = ["--map", "builtin:paper-20x20", "--start", "1,18", "--goal", "18,1"]
PLAN_FIELDS = ("success", "length", "path", "expansions", "seconds", "turns", "steps", "collisions")
SUMMARY_FIELDS = (
    "success_rate",
    "length_ratio_mean",
    "length_ratio_median",
    "turns_mean",
    "steps_mean",
    "collisions",
    "seconds_per_plan",
)
ROOM_SCEN = data_path("movingai/room-32-32-4-even-10.scen")


@pytest.fixture(scope="module")
def model_file(tmp_path_factory, paper_model):
    """A model with the table, the hybrid's network and the ANN-only network."""
    return save_model(paper_model, tmp_path_factory.mktemp("model") / "m.npz")


def _json(run) -> dict:  # type: ignore[no-untyped-def]
    assert run.err == "", run.err
    return json.loads(run.out)


# -- qnav plan ----------------------------------------------------------------------------------


@pytest.mark.parametrize("planner", ["hybrid", "ann", "qlearning"])
def test_plan_with_a_learned_planner_json(qnav, model_file, planner):
    run = qnav("plan", "--model", model_file, "--planner", planner, *QUERY, "--json")
    result = _json(run)
    for field in PLAN_FIELDS:
        assert field in result, field
    assert sum(result["decision_steps"].values()) == result["steps"]
    assert result["shield_vetoes"]["count"] <= result["steps"]
    assert result["planner"] == planner and result["map"] == "paper-20x20"
    assert result["start"] == [1, 18] and result["goal"] == [18, 1] and result["heading"] == 0
    assert result["collisions"] == 0 and result["expansions"] == 0 and result["seconds"] >= 0
    assert result["success"] is True and run.code == 0
    path = [tuple(c) for c in result["path"]]
    assert path[0] == (1, 18) and path[-1] == (18, 1)
    assert validate_path(PAPER, path) is None
    assert result["length"] == pytest.approx(path_length(path))
    assert result["length"] >= 17 * math.sqrt(2) - 1e-9  # A*'s optimum is at least the diagonal
    assert result["steps"] == len(result["actions"]) - 1 and result["actions"][-1] == 6
    assert result["turns"] == sum(a != 0 for a in result["actions"][:-1])
    # The command runs the same planner as the library on the same model file.
    same = LearnedPlanner(load_model(model_file), planner).plan(PAPER, (1, 18), (18, 1), 0)
    assert result["actions"] == same.actions and result["length"] == pytest.approx(same.length)


def test_plan_text_output_of_a_learned_planner(qnav, model_file):
    run = qnav("plan", "--model", model_file, "--planner", "hybrid", *QUERY)
    assert run.code == 0 and run.err == ""
    line = run.out.strip()
    assert line.startswith("hybrid on paper-20x20: (1, 18) -> (18, 1): length ")
    assert "0 collisions" in line and len(run.out.splitlines()) == 1


def test_a_failed_learned_plan_exits_1_with_its_reason(qnav, model_file, tmp_path):
    walled = tmp_path / "walled.txt"
    walled.write_text(".#.\n##.\n...\n")
    argv = [
        "plan",
        "--model",
        model_file,
        "--planner",
        "ann",
        "--map",
        walled,
        "--start",
        "0,0",
        "--goal",
        "2,0",
    ]
    run = qnav(*argv)
    assert run.code == 1 and run.err == ""
    assert "FAILED: loop" in run.out
    result = _json(qnav(*argv, "--json"))
    assert result["success"] is False and result["length"] is None
    assert result["reason"].startswith("loop") and result["collisions"] == 0


@pytest.mark.parametrize("planner", ["hybrid", "ann", "qlearning"])
def test_a_learned_planner_without_a_model_is_refused(refused, planner):
    refused(["plan", "--planner", planner, *QUERY], planner, "--model")


def test_a_model_without_networks_is_refused_by_hybrid_and_ann(qnav, refused, table_only_file):
    assert load_model(table_only_file).network is None
    refused(["plan", "--model", table_only_file, "--planner", "hybrid", *QUERY], "network")
    refused(["plan", "--model", table_only_file, "--planner", "ann", "--json", *QUERY], "ANN")
    # Its table alone still drives qlearning.
    run = qnav("plan", "--model", table_only_file, "--planner", "qlearning", *QUERY, "--json")
    result = _json(run)
    assert run.code == (0 if result["success"] else 1)
    assert result["collisions"] == 0 and result["planner"] == "qlearning"
    # evaluate runs the default planners the table serves, and says which it skipped
    run = qnav("evaluate", "--model", table_only_file, "--map", "builtin:paper-20x20", "--pairs", "2")
    assert run.code == 0 and "skipped hybrid, global-local" in run.err and "skipped ann" in run.err


@pytest.mark.parametrize(("text", "heading"), [("ne", 1), ("NW", 3), ("south", 6), ("7", 7)])
def test_plan_heading(qnav, model_file, text, heading):
    result = _json(
        qnav("plan", "--model", model_file, "--planner", "hybrid", *QUERY, "--heading", text, "--json")
    )
    assert result["heading"] == heading
    assert result["poses"][0] == [1, 18, heading]


@pytest.mark.parametrize("text", ["9", "-1", "up", "1.5"])
def test_plan_bad_heading_is_refused(refused, model_file, text):
    refused(
        ["plan", "--model", model_file, "--planner", "hybrid", *QUERY, f"--heading={text}"], "--heading", text
    )


# -- qnav evaluate ------------------------------------------------------------------------------


def test_evaluate_json_is_keyed_by_planner(qnav, model_file):
    run = qnav("evaluate", "--model", model_file, "--map", "builtin:room-32-32-4", "--pairs", "10", "--json")
    assert run.code == 0
    d = _json(run)
    assert d["map"] == "room-32-32-4" and d["pairs"] == 10
    assert list(d["planners"]) == ["hybrid", "qlearning", "ann", "global-local", "rule", "astar"]
    assert d["resolution"] is None
    for name, s in d["planners"].items():
        assert s["seconds_per_plan"] > 0 and s["length_m"] is None, name
        for field in SUMMARY_FIELDS:
            assert field in s, (name, field)
        assert s["planner"] == name and s["pairs"] == 10
        assert 0.0 <= s["success_rate"] <= 1.0 and s["collisions"] == 0
        assert sum(s["failures"].values()) == 10 - s["successes"]
        if s["length_ratio_mean"] is not None:
            assert s["length_ratio_mean"] >= 1 - 1e-9 and s["length_ratio_median"] >= 1 - 1e-9
    astar = d["planners"]["astar"]
    assert astar["success_rate"] == 1.0 and astar["length_ratio_mean"] == 1.0
    # Who decided every learned planner's steps, and how often its shield refused its first choice.
    for name in ("hybrid", "qlearning", "ann", "rule"):
        s = d["planners"][name]
        assert set(s["decisions"]) == {"table", "network", "rule", "escape"}
        assert math.isclose(sum(s["decisions"].values()), 1.0)
        assert s["shield_vetoes"]["count"] >= 0 and 0.0 <= s["shield_vetoes"]["share"] <= 1.0
    ann = d["planners"]["ann"]["decisions"]
    assert math.isclose(ann["network"] + ann["escape"], 1.0)  # its network ranks every step
    assert d["planners"]["hybrid"]["decisions"]["network"] > 0  # the model never saw this map
    rule = d["planners"]["rule"]["decisions"]
    assert math.isclose(rule["rule"] + rule["escape"], 1.0)  # no learning: the rule ranks every step
    assert set(d["planners"]["global-local"]["decisions"]) >= {"table", "network", "route"}
    assert "decisions" not in astar and "shield_vetoes" not in astar
    # The same seed draws the same pairs: the same figures again.
    again = _json(
        qnav("evaluate", "--model", model_file, "--map", "builtin:room-32-32-4", "--pairs", "10", "--json")
    )
    for name in d["planners"]:
        a, b = d["planners"][name], again["planners"][name]
        assert (a["successes"], a["length_ratio_mean"], a["steps_mean"]) == (
            b["successes"],
            b["length_ratio_mean"],
            b["steps_mean"],
        )


def test_evaluate_help_says_when_global_local_runs(qnav):
    run = qnav("evaluate", "--help")
    text = " ".join(run.out.split()).replace("- ", "-")  # argparse may wrap a line after a hyphen
    assert "global-local only when the model has a network" in text


def test_evaluate_rule_and_astar_need_no_model_and_a_ros_map_reports_metres(qnav):
    ros = ["--map", "builtin:ten-by-ten", "--pairs", "8", "--planners", "rule", "astar"]
    d = _json(qnav("evaluate", *ros, "--json"))
    assert d["resolution"] == 1.0 or d["resolution"] > 0
    for name, s in d["planners"].items():
        assert s["seconds_per_plan"] > 0, name
        if s["successes"]:
            assert s["length_m"] == pytest.approx(s["length_median"] * d["resolution"])
            assert s["astar_length_m"] <= s["length_m"] + 1e-9
    table = qnav("evaluate", *ros).out
    assert "median m" in table and "A* m" in table and "m per cell" in table


def test_evaluate_some_planners_on_a_scen_file_with_a_limit(qnav, model_file):
    scen = ["--scen", ROOM_SCEN, "--limit", "10", "--planners", "hybrid", "astar"]
    d = _json(qnav("evaluate", "--model", model_file, "--map", "builtin:room-32-32-4", *scen, "--json"))
    assert d["pairs"] == 10
    assert list(d["planners"]) == ["hybrid", "astar"]
    assert d["planners"]["astar"]["success_rate"] == 1.0
    assert d["planners"]["hybrid"]["collisions"] == 0


def test_evaluate_text_output_is_a_table(qnav, model_file):
    run = qnav("evaluate", "--model", model_file, "--map", "builtin:room-32-32-4", "--pairs", "5")
    assert run.code == 0
    lines = run.out.splitlines()
    assert lines[0] == "room-32-32-4: 5 start/goal pairs"
    assert lines[1].split()[:2] == ["planner", "success"] and "collisions" in lines[1]
    names = ["hybrid", "qlearning", "ann", "global-local", "rule", "astar"]
    assert [line.split()[0] for line in lines[2:]] == names
    assert lines[-1].split()[1:4] == ["5/5", "1.000", "1.000"]  # A* against itself


@pytest.mark.parametrize(
    ("extra", "words"),
    [
        (["--scen", ROOM_SCEN, "--limit", "0"], ["--limit", "at least 1"]),
        (["--pairs", "0"], ["--pairs", "at least 1"]),
        (["--scen", ROOM_SCEN, "--pairs", "3"], ["not allowed with"]),
        (["--planners", "bfs"], ["--planners", "bfs"]),
    ],
    ids=["limit-0", "pairs-0", "scen-and-pairs", "bad-planner"],
)
def test_evaluate_refusals(refused, model_file, extra, words):
    refused(["evaluate", "--model", model_file, "--map", "builtin:room-32-32-4", *extra], *words)


def test_evaluate_needs_a_model(refused):
    refused(["evaluate", "--map", "builtin:room-32-32-4", "--pairs", "2"], "--model")
