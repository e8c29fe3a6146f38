"""Suites with moving obstacles: parsing, job keys (unchanged for suites without obstacles), and a
small real run with the three robots on the same schedules."""

from __future__ import annotations

import csv
import json
import math

import pytest

from qnav.bench.stats import format_summary
from qnav.bench.suite import (
    DYNAMIC_FIELDS,
    ROW_FIELDS,
    csv_text,
    job_key,
    load_suite,
    parse_suite,
    run_job,
    run_suite,
    suite_keys,
)
from qnav.bench.suite.rows import DECISION_FIELDS
from qnav.errors import ArgumentError
from qnav.report.suite import draw_suite_figures
from qnav.world.obstacle_schedule import ObstacleSpec

GIF = b"GIF89a"
#: The columns a learned planner's rows add (who decided its steps; no route follower here).
LEARNED_FIELDS = tuple(f for f in DECISION_FIELDS if f != "decided_route")

#: The keys before moving obstacles existed: adding them must not change a single one.
SMOKE_KEYS = [
    "empty-room__self__s0-8075084c",
    "empty-room__self__s1-fd099eae",
    "random-12x12-0.2__self__s0-88ee8b8e",
    "random-12x12-0.2__self__s1-ef1c061d",
    "empty-room__generated__s0-d6e3fc27",
    "empty-room__generated__s1-7eecf480",
    "random-12x12-0.2__generated__s0-d09d349b",
    "random-12x12-0.2__generated__s1-28968ef1",
]
# The paper suite's regime has trained with ``preset = "paper"`` since issue 11, so its keys are new
# (a folder of the old training is not resumed as if it were the new one).
PAPER_KEYS = [
    f"paper-20x20__self__s{i}-{d}"
    for i, d in enumerate(["a93bd965", "9e736aed", "a911dc57", "32f0f1d0", "ff26c392"])
]

TINY = """
name = "tiny-moving"
seeds = [0]
planners = ["hybrid", "astar-replan", "astar-once", "astar"]

[[regimes]]
name = "self"
episodes = 200
start_goal = "random"
cycles = 1
epochs = 10

[[maps]]
map = "builtin:paper-20x20"
pairs = 3
obstacles = { count = 5, period = 2, kind = "mixed", size = 2 }

[[maps]]
map = "builtin:empty-room"
pairs = 2
"""


def test_the_keys_of_suites_without_obstacles_are_unchanged():
    assert suite_keys(load_suite("smoke")) == SMOKE_KEYS
    assert suite_keys(load_suite("paper")) == PAPER_KEYS
    assert all(m.obstacles is None for m in load_suite("movingai").maps)


def test_the_moving_suite_parses():
    suite = load_suite("moving")
    assert suite.name == "moving" and suite.planners == ("hybrid", "astar-replan", "astar-once")
    assert [m.map for m in suite.maps] == ["builtin:random-32-32-10", "builtin:arena", "builtin:empty-32-32"]
    assert all(isinstance(m.obstacles, ObstacleSpec) and m.obstacles.kind == "mixed" for m in suite.maps)
    assert suite.maps[0].obstacles == ObstacleSpec(count=8, period=3, kind="mixed", size=2)
    keys = suite_keys(suite)
    assert len(set(keys)) == len(keys) == len(suite.maps) * len(suite.seeds)
    import dataclasses

    spec, regime, seed = suite.jobs()[0]
    bare = dataclasses.replace(spec, obstacles=None)
    busier = dataclasses.replace(spec, obstacles=dataclasses.replace(spec.obstacles, count=9))
    assert len({job_key(spec, regime, seed), job_key(bare, regime, seed), job_key(busier, regime, seed)}) == 3
    assert spec.planners(["hybrid", "astar", "astar-once"]) == ["hybrid", "astar-once"]
    assert bare.planners(["hybrid", "astar", "astar-once"]) == ["hybrid", "astar"]


BASE = 'planners = ["hybrid", "astar-once"]\n[[maps]]\nmap = "builtin:empty-room"\n'


@pytest.mark.parametrize(
    ("text", "fault"),
    [
        (BASE + "obstacles = 3\n", "obstacles must be a table"),
        (BASE + "obstacles = { count = 2, speed = 3 }\n", "unknown key.* speed"),
        (BASE + 'obstacles = { kind = "swarm" }\n', "maps\\[0\\]: obstacles: kind 'swarm'"),
        (BASE + "obstacles = { period = 0 }\n", "obstacles: period 0 must be >= 1"),
        (BASE, "planner astar-once needs a map with obstacles"),
        (
            'planners = ["astar"]\n[[maps]]\nmap = "builtin:empty-room"\nobstacles = { count = 2 }\n',
            "planner astar needs a map without obstacles",
        ),
        ('planners = ["astar-sometimes"]\n[[maps]]\nmap = "builtin:empty-room"\n', "planners must be"),
    ],
)
def test_bad_obstacle_entries(text: str, fault: str):
    with pytest.raises(ArgumentError, match=fault):
        parse_suite(text, "bad.toml")


def test_a_static_job_has_no_moving_columns():
    suite = parse_suite(TINY, "tiny.toml")
    record = run_job(suite.maps[1], suite.regimes[0], 0, ["astar"])
    assert "moving" not in record and all(set(r) == set(ROW_FIELDS) for r in record["rows"])


@pytest.mark.slow
def test_a_suite_with_moving_obstacles_runs_every_robot_on_the_same_schedules(tmp_path):
    suite = parse_suite(TINY, str(tmp_path / "tiny.toml"))
    out = tmp_path / "out"
    run = run_suite(suite, out, backend="serial")
    assert not run.failed and len(run.ran) == 2
    with (out / "results.csv").open() as fh:
        reader = csv.DictReader(fh)
        rows = list(reader)
    assert tuple(reader.fieldnames) == ROW_FIELDS + DYNAMIC_FIELDS + LEARNED_FIELDS
    by_map = {m: {r["planner"] for r in rows if r["map"] == m} for m in ("paper-20x20", "empty-room")}
    assert by_map == {
        "paper-20x20": {"hybrid", "astar-replan", "astar-once"},
        "empty-room": {"hybrid", "astar", "astar-replan"},  # astar-replan drives a still map too
    }
    moving = [r for r in rows if r["map"] == "paper-20x20"]
    assert len(moving) == 3 * 3 and all(r["replans"] != "" for r in moving)
    assert all(int(r["collisions"]) == 0 for r in moving if r["planner"] != "astar-once")
    for r in moving:
        if r["success"] == "1":
            assert float(r["extra_length"]) == pytest.approx(float(r["length"]) - float(r["astar_length"]))
    still = [r for r in rows if r["map"] == "empty-room"]
    assert all((r["replans"] == "") == (r["planner"] != "astar-replan") for r in still)
    static_csv = next(p for p in (out / "jobs").glob("empty-room*.csv"))
    # no waits, extra length or seen on a still map it knows: only astar-replan's replans
    assert static_csv.read_text().splitlines()[0] == ",".join((*ROW_FIELDS, "replans", *LEARNED_FIELDS))
    summary = json.loads((out / "summary.json").read_text())
    entries = {(e["map"], e["planner"]): e for e in summary["entries"]}
    assert entries[("paper-20x20", "astar-replan")]["moving"] is True
    assert "replans_mean" in entries[("paper-20x20", "hybrid")]
    assert "moving" not in entries[("empty-room", "astar")]
    hybrid = entries[("paper-20x20", "hybrid")]
    assert math.isclose(sum(hybrid["decisions"].values()), 1.0) and "shield_vetoes" in hybrid
    assert "decisions" not in entries[("paper-20x20", "astar-replan")]
    text = format_summary(summary)
    assert "moving obstacles" in text and "astar-once" in text and "replans" in text and "vetoes" in text
    assert not (out / "moving.gif").exists()  # bench writes tables; the figures are drawn above it
    assert draw_suite_figures(run)[-1] == out / "moving.gif"
    assert (out / "moving.gif").read_bytes()[:6] == GIF
    record = json.loads(next((out / "jobs").glob("paper-20x20*.json")).read_text())
    refs = {int(r["pair"]): float(r["astar_length"]) for r in moving}
    assert record["moving"]["pair"] == max(refs, key=refs.get)  # the longest static A* path
    assert record["moving"]["poses"].keys() == {"hybrid", "astar-replan", "astar-once"}
    again = run_suite(suite, out, backend="serial")  # resumes: nothing to redo
    assert len(again.skipped) == 2 and not again.ran


def test_each_extra_column_is_written_only_when_some_row_has_it():
    base = dict.fromkeys(ROW_FIELDS, 1)
    static_gl = {**base, "planner": "global-local", "replans": 3}
    moving = {**base, "replans": 0, "waits": 2, "extra_length": None, "impossible": 0}
    header = {
        name: csv_text(rows).splitlines()[0].split(",")
        for name, rows in {
            "plain": [base],
            "global-local": [base, static_gl],
            "moving": [moving],
            "both": [static_gl, moving],
        }.items()
    }
    assert header["plain"] == list(ROW_FIELDS)
    assert header["global-local"] == [*ROW_FIELDS, "replans"]  # no empty waits / extra_length
    assert header["moving"] == header["both"] == [*ROW_FIELDS, *DYNAMIC_FIELDS]
    assert csv_text([moving]).splitlines()[1].endswith(",0,2,,0")  # None as an empty cell
