"""Errors that name their fix (issue 21): a file that is no map lists the formats; metres
without ``--world`` say to add it; a learned planner without ``--model`` names
``builtin:general``; ``evaluate`` with a Q-table-only model runs what it can and says what it
skipped; ``builtin:NAME`` works wherever a ``.scen`` is taken; and the next natural mistakes
(a goal in a wall, a folder for a map, a negative seed)."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from qnav.learn.model import load_model, save_model

from .cli_helpers import write

FORMATS_LISTED = ("movingai (.map)", "ros (.yaml", "ascii (.txt", "image (.png")


@pytest.mark.parametrize(
    ("name", "content"),
    [
        ("m.json", '{"width": 4, "cells": [0, 1]}'),
        ("tree.bt", b"# Octomap OcTree binary file\n\x00\x01\x02"),
        ("notes.txt", "Map of the lab, drawn later\n"),
    ],
)
def test_a_file_that_is_no_map_lists_the_formats(tmp_path, refused, name, content):
    path = write(tmp_path, name, content)
    line = refused(
        ["plan", "--map", path, "--start", "0,0", "--goal", "1,0"], str(path), "unsupported map format"
    )
    assert all(f in line for f in FORMATS_LISTED), line
    assert "unknown character" not in line


@pytest.mark.parametrize("value", ["0.25,0.30", "-0.5,1.5"])
def test_metres_on_a_ros_map_without_world_say_add_world(refused, value):
    line = refused(["plan", "--map", "builtin:ten-by-ten", "--start", value, "--goal", "5,5"], "--start")
    assert line.endswith("for metres in the map frame of ten-by-ten, add --world"), line


def test_cells_outside_a_ros_map_suggest_world_too(refused):
    line = refused(["plan", "--map", "builtin:ten-by-ten", "--start", "-1,3", "--goal", "5,5"], "outside")
    assert line.endswith("add --world")


def test_metres_on_a_map_without_a_frame_say_give_cells(refused):
    refused(
        ["plan", "--map", "builtin:arena", "--start", "2.5,2", "--goal", "5,5"],
        "--start",
        "no metric frame, so give cells",
    )


@pytest.mark.parametrize(
    "command", [["plan", "--start", "2,2", "--goal", "20,20"], ["evaluate", "--pairs", "2"]]
)
def test_a_learned_planner_without_a_model_names_the_shipped_one(refused, command):
    planner = ["--planner", "hybrid"] if command[0] == "plan" else []
    refused([*command, "--map", "builtin:arena", *planner], "hybrid", "--model builtin:general")


def test_a_goal_in_a_wall_names_the_nearest_free_cell(refused):
    refused(
        ["plan", "--map", "builtin:arena", "--start", "2,2", "--goal", "0,0"],
        "--goal (0,0) is on a blocked cell",
        "nearest free cell is 2,2",
    )


def test_a_folder_for_a_map_and_a_negative_seed_are_one_line(tmp_path, refused):
    refused(["plan", "--map", tmp_path, "--start", "0,0", "--goal", "1,0"], str(tmp_path), "folder")
    refused(["evaluate", "--map", "builtin:arena", "--seed", "-3"], "--seed", "at least 0")


@pytest.fixture(scope="module")
def table_only(tmp_path_factory) -> Path:
    """The shipped model without its networks: what ``qnav train`` without --hybrid writes."""
    model = load_model("builtin:general")
    path = tmp_path_factory.mktemp("model") / "table.npz"
    save_model(dataclasses.replace(model, network=None, ann=None), path)
    return path


@pytest.mark.slow
def test_evaluate_with_a_table_only_model_runs_what_it_can_and_says_what_it_skipped(qnav, table_only):
    run = qnav("evaluate", "--map", "builtin:empty-16-16", "--model", table_only, "--pairs", "2", "--json")
    assert run.code == 0, run.err
    ran = json.loads(run.out)["planners"]
    assert set(ran) == {"qlearning", "rule", "astar"}
    notes = [line for line in run.err.splitlines() if "skipped" in line]
    assert len(notes) == 2, run.err
    assert "skipped hybrid, global-local" in notes[0] and "qnav train --hybrid" in notes[0]
    assert "skipped ann" in notes[1] and str(table_only) in notes[1]


def test_evaluate_refuses_an_asked_for_planner_the_model_cannot_serve(refused, table_only):
    refused(
        ["evaluate", "--map", "builtin:empty-16-16", "--model", table_only, "--planners", "hybrid"],
        "planner hybrid",
        "no network trained on its Q-table",
    )


def test_evaluate_takes_a_builtin_scen_and_its_map(qnav):
    run = qnav("evaluate", "--scen", "builtin:arena", "--limit", "3", "--planners", "astar", "--json")
    assert run.code == 0, run.err
    out = json.loads(run.out)
    assert out["map"] == "arena" and out["planners"]["astar"]["pairs"] == 3


def test_builtin_scen_without_one_lists_those_with_one(refused):
    refused(
        ["evaluate", "--scen", "builtin:four-rooms", "--planners", "astar"], "no .scen file", "builtin:arena"
    )
    refused(["scen", "builtin:four-rooms"], "no .scen file", "builtin:arena")


def test_evaluate_without_map_or_builtin_scen_says_what_to_give(refused):
    refused(["evaluate", "--planners", "astar"], "--map", "--scen builtin:NAME")
