"""The suite package's structure: bench draws no figures (no plot import), one row schema, the
planner registry as the one list of names, and regimes and map entries checked by their schema."""

from __future__ import annotations

import subprocess
import sys
from importlib import resources

import pytest

from qnav.bench.suite import (
    DYNAMIC_FIELDS,
    ROW_FIELDS,
    SHIPPED,
    MovingColumns,
    Row,
    csv_text,
    load_suite,
    parse_suite,
    read_rows,
)
from qnav.errors import ArgumentError
from qnav.planners.registry import PLANNERS, PlannerSpec

MAP = "[[maps]]\nmap = 'builtin:arena'\n"


def test_the_shipped_suites_are_the_suite_files_and_the_help_names_each():
    files = sorted(p.name[: -len(".toml")] for p in (resources.files("qnav") / "bench" / "suites").iterdir()
                   if p.name.endswith(".toml"))  # fmt: skip
    assert sorted(SHIPPED) == files
    assert all(load_suite(name).name == name for name in SHIPPED)
    run = subprocess.run(
        [sys.executable, "-m", "qnav", "bench", "suite", "--help"], capture_output=True, text=True
    )
    shown = " ".join(run.stdout.split())
    assert all(name in shown for name in SHIPPED)


def test_the_suite_package_imports_no_plot_module_nor_matplotlib():
    code = (
        "import sys, qnav.bench.suite, qnav.bench.stats\n"
        "bad = sorted(m for m in sys.modules\n"
        "             if m.startswith('qnav.plot') or m.split('.')[0] == 'matplotlib')\n"
        "assert not bad, bad\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr


def test_the_row_schema_is_the_row_dataclass():
    assert ROW_FIELDS[:3] == ("map", "regime", "planner") and ROW_FIELDS[-1] == "reason"
    assert DYNAMIC_FIELDS == ("replans", "waits", "extra_length", "impossible")
    assert len(set(ROW_FIELDS + DYNAMIC_FIELDS)) == len(ROW_FIELDS) + len(DYNAMIC_FIELDS)


def test_rows_read_back_as_written(tmp_path):
    row = Row(
        map="m",
        regime="self",
        planner="hybrid",
        seed=1,
        pair=2,
        start_x=0,
        start_y=1,
        goal_x=5,
        goal_y=6,
        heading=3,
        success=0,
        length=None,
        astar_length=7.5,
        length_ratio=None,
        turns=4,
        steps=9,
        collisions=0,
        seconds=0.25,
        reason="stuck: no move",
    ).as_dict()
    moving = row | vars(MovingColumns(replans=2, waits=1, extra_length=None, impossible=1))
    path = tmp_path / "rows.csv"
    path.write_text(csv_text([row, moving]))
    back = read_rows(path)
    assert back[0] == {**row, "replans": None, "waits": None, "extra_length": None, "impossible": None}
    assert back[1] == moving
    assert isinstance(back[0]["seed"], int) and isinstance(back[0]["astar_length"], float)


def test_every_registered_planner_name_is_accepted_and_no_other():
    static = [n for n, s in PLANNERS.items() if s.static]
    suite = parse_suite(f"planners = {static!r}\n" + MAP, "s.toml")
    assert suite.planners == tuple(static)
    with pytest.raises(ArgumentError, match="planners must be a list of " + ", ".join(PLANNERS)):
        parse_suite("planners = ['nosuch']\n" + MAP, "s.toml")


def test_where_a_planner_runs_follows_its_registry_flags(monkeypatch):
    monkeypatch.setitem(PLANNERS, "robot-x", PlannerSpec("robot-x", None, static=False, dynamic=True))
    text = "planners = ['robot-x', 'astar']\n" + MAP
    with pytest.raises(ArgumentError, match="planner robot-x needs a map with obstacles"):
        parse_suite(text, "s.toml")
    suite = parse_suite(text + "[[maps]]\nmap = 'builtin:empty-room'\nobstacles = { count = 2 }\n", "s.toml")
    bare, moving = suite.maps
    assert bare.planners(suite.planners) == ["astar"] and moving.planners(suite.planners) == ["robot-x"]


@pytest.mark.parametrize(
    ("table", "key"),
    [
        ("[[regimes]]\nname = 'a'\nepisodes = 'many'\n", r"regimes\[0\].*episodes"),
        ("[[regimes]]\nname = 'a'\ndensity = 'thin'\n", r"regimes\[0\].*density"),
        ("[[regimes]]\nname = 'a'\nspeed = 3\n", r"regimes\[0\].*speed"),
    ],
)
def test_regimes_are_checked_against_their_dataclass(table: str, key: str):
    with pytest.raises(ArgumentError, match=key):
        parse_suite(table + MAP, "s.toml")


def test_a_whole_number_density_is_a_float():
    suite = parse_suite("[[regimes]]\nname = 'g'\nkind = 'generated'\ndensity = 0\n" + MAP, "s.toml")
    assert suite.regimes[0].density == 0.0 and isinstance(suite.regimes[0].density, float)


@pytest.mark.parametrize(
    ("entry", "key"),
    [
        ("map = 'builtin:arena'\npairs = 'many'\n", r"maps\[0\].*pairs"),
        ("map = 'builtin:arena'\nmap_pair = 1\n", r"maps\[0\].*map_pair"),
        ("map = 'builtin:arena'\ncolour = 'red'\n", r"maps\[0\].*colour"),
        ("random = { size = '8x8', seed = 3 }\n", r"maps\[0\]: random.*seed"),
        ("random = { size = '8x8', density = 'thin' }\n", r"maps\[0\]: random.*density"),
    ],
)
def test_map_entries_are_checked_against_their_schema(entry: str, key: str):
    with pytest.raises(ArgumentError, match=key):
        parse_suite("[[maps]]\n" + entry, "s.toml")
