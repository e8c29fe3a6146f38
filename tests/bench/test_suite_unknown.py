"""Suites with ``known = "sensed"`` (suite-wide or per map) and ``sense_radius``: keys and
identities of suites without them unchanged, planners that cannot run in a regime skipped and
reported, a ``seen`` column only where a robot sensed the map, and the shipped ``unknown`` suite."""

from __future__ import annotations

import csv
import json

import pytest

from qnav.bench.stats import format_summary
from qnav.bench.suite import load_suite, parse_suite, run_suite
from qnav.bench.suite.manifest import suite_identity
from qnav.bench.suite.rows import ROW_FIELDS
from qnav.errors import ArgumentError
from qnav.world.builtin import builtin_names
from qnav.world.generators.registry import kind_names

#: The suites' identities before known/sense_radius existed: adding them changes none.
IDENTITIES = {
    "smoke": "9b2064b9f7d2",
    "paper": "147d5d0cdd1a",
    "movingai": "230e72054000",
    "moving": "b8ecb4983e71",
    "large": "098c06bd8df1",
    "generalise": "2a5e651bb55e",
}

TINY = """
name = "tiny-unknown"
seeds = [0]
planners = ["astar", "dstar-lite", "astar-replan", "rule", "dijkstra", "astar-once"]
known = "sensed"

[[regimes]]
name = "general"
kind = "model"
model = "builtin:general"

[[maps]]
map = "builtin:four-rooms"
pairs = 3

[[maps]]
map = "builtin:four-rooms"
known = "full"
pairs = 2

[[maps]]
map = "builtin:empty-room"
label = "room-moving"
pairs = 2
obstacles = { count = 4, period = 2, kind = "walk" }
"""


def test_suites_without_the_settings_keep_their_identity():
    assert {name: suite_identity(load_suite(name))["digest"] for name in IDENTITIES} == IDENTITIES


def test_known_is_taken_from_the_suite_or_the_map_entry():
    suite = parse_suite(TINY, "tiny.toml")
    sensed, full, moving = suite.maps
    assert (sensed.label, sensed.knowledge) == ("four-rooms-sensed", ("sensed", 2))
    assert (full.label, full.knowledge) == ("four-rooms", ("full", 2))
    assert moving.knowledge == ("sensed", 2)
    assert sensed.planners(suite.planners) == ["astar", "dstar-lite", "astar-replan", "rule"]
    assert set(sensed.skipped(suite.planners)) == {"dijkstra", "astar-once"}
    assert "dijkstra" in full.planners(suite.planners)
    assert moving.planners(suite.planners) == ["astar-replan", "rule"]
    wide = parse_suite(TINY.replace('known = "sensed"\n', 'known = "sensed"\nsense_radius = 3\n', 1), "w")
    assert wide.maps[0].knowledge == ("sensed", 3)
    assert wide.maps[0].skipped(["rule"])["rule"].startswith("--sense-radius 3")


@pytest.mark.parametrize(
    ("change", "fault"),
    [
        (('known = "sensed"\n', 'known = "partly"\n'), "known must be one of full, sensed"),
        (('known = "sensed"\n', "sense_radius = 3\n"), "sense_radius applies only with known"),
        (('known = "sensed"\n', 'known = "sensed"\nsense_radius = 0\n'), "sense_radius must be"),
        (('known = "full"\n', 'known = "full"\nsense_radius = 2\n'), "sense_radius applies only"),
    ],
)
def test_bad_sensing_settings_are_refused(change, fault):
    with pytest.raises(ArgumentError, match=fault):
        parse_suite(TINY.replace(*change, 1), "tiny.toml")


@pytest.mark.slow  # runs three small jobs with the shipped model: some seconds
def test_a_sensed_suite_skips_what_cannot_run_and_reports_what_the_robots_saw(tmp_path):
    suite = parse_suite(TINY, str(tmp_path / "tiny.toml"))
    out = tmp_path / "out"
    run = run_suite(suite, out, backend="serial")
    assert not run.failed and len(run.ran) == 3
    with (out / "results.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    sensed = [r for r in rows if r["map"] == "four-rooms-sensed"]
    assert {r["planner"] for r in sensed} == {"astar", "dstar-lite", "astar-replan", "rule"}
    for r in sensed:
        if r["planner"] == "astar":  # the yardstick, on the true map
            assert r["seen"] == "" and float(r["length_ratio"]) == 1.0
        else:
            assert 0 < float(r["seen"]) < 1
    assert all(r["success"] == "1" for r in sensed if r["planner"] in ("dstar-lite", "astar-replan"))
    full_csv = next(p for p in (out / "jobs").glob("four-rooms__*.csv"))
    assert "seen" not in full_csv.read_text().splitlines()[0].split(",")
    moving = [r for r in rows if r["map"] == "room-moving"]
    assert {r["planner"] for r in moving} == {"astar-replan", "rule"}
    assert all(r["seen"] != "" and r["waits"] != "" for r in moving)
    summary = json.loads((out / "summary.json").read_text())
    skipped = {(k["planner"], tuple(k["maps"])) for k in summary["skipped"]}
    assert ("dijkstra", ("four-rooms-sensed", "room-moving")) not in skipped  # two reasons
    assert ("dijkstra", ("four-rooms-sensed",)) in skipped and ("astar", ("room-moving",)) in skipped
    text = format_summary(summary)
    assert "skipped dijkstra on 1 map(s) (four-rooms-sensed): planner dijkstra cannot run" in text
    assert " seen" in text.splitlines()[1]
    entries = {(e["map"], e["planner"]): e for e in summary["entries"]}
    assert 0 < entries[("four-rooms-sensed", "dstar-lite")]["seen_mean"] < 1
    assert "seen_mean" not in entries[("four-rooms", "dstar-lite")]
    assert tuple(ROW_FIELDS) == tuple(list(rows[0])[: len(ROW_FIELDS)])


def test_the_unknown_suite_covers_every_kind_and_shipped_map_in_four_regimes():
    suite = load_suite("unknown")
    generated = {m.generate.split(":")[0] for m in suite.maps if m.generate}
    shipped = {m.map.removeprefix("builtin:") for m in suite.maps if m.map}
    assert generated == set(kind_names()) and shipped == set(builtin_names())
    regimes = {(m.knowledge[0], m.obstacles is not None) for m in suite.maps}
    assert regimes == {("full", False), ("sensed", False), ("full", True), ("sensed", True)}
    assert len(suite.maps) == 4 * (len(generated) + len(shipped))
    assert suite.regimes[0].model == "builtin:general"
    assert suite.planners == ("astar", "dstar-lite", "astar-replan", "hybrid", "global-local", "global-rule")
