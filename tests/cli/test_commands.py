"""What each ``qnav`` command does on the shipped maps: listings, pictures, paths and scenario
runs (the demo's tests are in ``test_demo.py``)."""

from __future__ import annotations

import json
import math

import pytest
from PIL import Image

from qnav.world.builtin import BUILTINS, load_builtin

from .cli_helpers import PNG_SIGNATURE, copy_data, write

ROOM_QUERY = ["--map", "builtin:room-32-32-4", "--start", "22,3", "--goal", "2,2"]


def _json(run) -> dict:  # type: ignore[no-untyped-def]
    assert run.err == "", run.err
    return json.loads(run.out)


# -- qnav maps --------------------------------------------------------------------------------


def test_maps_lists_every_builtin_with_its_size(qnav):
    run = qnav("maps")
    assert run.code == 0 and run.err == ""
    rows = {line.split()[0]: line.split() for line in run.out.splitlines()[1:]}
    assert set(rows) == {f"builtin:{name}" for name in BUILTINS}
    for name, kind, size in [
        ("maze512-32-9", "movingai", "512x512"),
        ("turtlebot3-world", "ros", "384x384"),
        ("depot", "ros", "604x307"),
        ("room-32-32-4", "movingai", "32x32"),
        ("warehouse-10-20-10-2-1", "movingai", "161x63"),
        ("paper-20x20", "ascii", "20x20"),
        ("ten-by-ten", "ros", "10x10"),
    ]:
        assert rows[f"builtin:{name}"][1:3] == [kind, size], rows[f"builtin:{name}"]


def test_maps_json(qnav):
    rows = _json(qnav("maps", "--json"))
    by_name = {r["name"]: r for r in rows}
    assert len(rows) == len(BUILTINS)
    assert (by_name["builtin:depot"]["width"], by_name["builtin:depot"]["height"]) == (604, 307)
    assert by_name["builtin:room-32-32-4"]["scen"] is True
    assert by_name["builtin:turtlebot3-world"]["scen"] is False
    assert by_name["builtin:room-32-32-4"]["free"] == load_builtin("room-32-32-4").free_count


# -- qnav show --------------------------------------------------------------------------------


def test_show_writes_a_real_png(tmp_path, qnav):
    out = tmp_path / "x.png"
    run = qnav("show", "builtin:arena", "--out", out)
    assert run.code == 0, run.err
    assert "arena: 49x49" in run.out
    assert out.read_bytes()[:8] == PNG_SIGNATURE
    with Image.open(out) as image:
        image.load()
        width, height = image.size
    assert image.format == "PNG"
    assert 300 <= width <= 1500 and abs(width - height) <= 0.1 * width  # a square map, square-ish


def test_show_wide_map_gives_a_wide_picture(tmp_path, qnav):
    out = tmp_path / "depot.png"
    assert qnav("show", "builtin:depot", "--out", out).code == 0
    with Image.open(out) as image:
        width, height = image.size
    assert width > 1.5 * height


def test_show_default_name_and_endpoints(tmp_path, qnav, monkeypatch):
    monkeypatch.chdir(tmp_path)
    run = qnav("show", "builtin:room-32-32-4", "--start", "22,3", "--goal", "2,2")
    assert run.code == 0, run.err
    assert (tmp_path / "room-32-32-4.png").read_bytes()[:8] == PNG_SIGNATURE


# -- qnav plan --------------------------------------------------------------------------------


def test_plan_astar_json(qnav):
    run = qnav("plan", "--planner", "astar", *ROOM_QUERY, "--json")
    assert run.code == 0
    result = _json(run)
    assert result["success"] is True
    assert result["length"] == pytest.approx(27.48528137, abs=1e-6)
    assert result["path"][0] == [22, 3] and result["path"][-1] == [2, 2]
    assert result["expansions"] > 0 and result["seconds"] >= 0
    assert (result["map"], result["start"], result["goal"]) == ("room-32-32-4", [22, 3], [2, 2])
    steps = zip(result["path"], result["path"][1:], strict=False)
    assert sum(math.dist(a, b) for a, b in steps) == pytest.approx(result["length"])


@pytest.mark.parametrize(
    "more, length",
    [([], 27.48528137), (["--connectivity", "4"], 31.0), (["--corner-cutting"], 25.14213562)],
)
@pytest.mark.parametrize("planner", ["astar", "dijkstra"])
def test_plan_lengths_by_move_rules(qnav, planner, more, length):
    result = _json(qnav("plan", "--planner", planner, *ROOM_QUERY, *more, "--json"))
    assert result["success"] is True
    assert result["length"] == pytest.approx(length, abs=1e-6)


def test_plan_text_output(qnav):
    run = qnav("plan", *ROOM_QUERY)
    assert run.code == 0 and run.err == ""
    assert "length 27.485281" in run.out


def test_plan_uses_the_start_and_goal_an_ascii_map_stores(qnav):
    result = _json(qnav("plan", "--map", "builtin:paper-20x20", "--json"))
    assert (result["start"], result["goal"], result["success"]) == ([1, 18], [18, 1], True)


def test_plan_without_a_path_exits_1(tmp_path, qnav):
    path = write(tmp_path, "split.txt", "S#.\n.#G\n")
    run = qnav("plan", "--map", path, "--json")
    assert run.code == 1 and run.err == ""
    result = json.loads(run.out)
    assert result["success"] is False and result["length"] is None and result["path"] == []


def test_plan_plot(tmp_path, qnav):
    out = tmp_path / "path.png"
    assert qnav("plan", *ROOM_QUERY, "--plot", out).code == 0
    assert out.read_bytes()[:8] == PNG_SIGNATURE


@pytest.mark.parametrize("name", ["turtlebot3-world", "depot", "ten-by-ten"])
def test_plan_world_coordinates_resolve_to_the_right_cells(qnav, name):
    grid = load_builtin(name)
    cells = grid.free_cells()
    start = (int(cells[0][0]), int(cells[0][1]))
    goal = (int(cells[-1][0]), int(cells[-1][1]))
    by_cells = _json(
        qnav(
            "plan",
            "--map",
            f"builtin:{name}",
            "--start",
            "{},{}".format(*start),
            "--goal",
            "{},{}".format(*goal),
            "--json",
        )
    )
    # Cell centres, and points well inside the cells but off-centre: all resolve the same.
    res = grid.resolution
    assert res is not None
    for shift in (0.0, 0.45 * res, -0.45 * res):
        sx, sy = grid.cell_to_world(start)
        gx, gy = grid.cell_to_world(goal)
        # Space-separated values, negative ones included (TurtleBot3's frame starts at -10 m).
        argv = ["--start", f"{sx + shift},{sy - shift}", "--goal", f"{gx - shift},{gy + shift}"]
        result = _json(qnav("plan", "--map", f"builtin:{name}", "--world", *argv, "--json"))
        assert (result["start"], result["goal"]) == ([*start], [*goal])
        assert result["length"] == by_cells["length"]


def test_plan_world_point_known_cell(qnav):
    # TurtleBot3 world: lower-left corner at (-10, -10) m, 0.05 m cells, 384 rows. The point
    # (-0.72, 2.57) m is column floor(9.28 / 0.05) = 185, row 383 - floor(12.57 / 0.05) = 132.
    result = _json(
        qnav(
            "plan",
            "--map",
            "builtin:turtlebot3-world",
            "--world",
            "--start",
            "-0.72,2.57",
            "--goal",
            "-0.72,2.57",
            "--json",
        )
    )
    assert result["start"] == [185, 132] and result["success"] is True


# -- qnav scen --------------------------------------------------------------------------------


def test_scen_builtin_passes(qnav):
    run = qnav("scen", "builtin:room-32-32-4")
    assert run.code == 0, run.err
    assert "130 lines, 0 mismatches" in run.out


def test_scen_builtin_json(qnav):
    report = _json(qnav("scen", "builtin:room-32-32-4", "--json"))
    assert report["lines"] == 130 and report["mismatches"] == 0
    assert 0 <= report["max_abs_error"] < 1e-6
    assert report["seconds"] >= 0
    assert report["map"] == "room-32-32-4"


@pytest.mark.parametrize("name", ["arena", "maze-32-32-2"])
def test_scen_other_builtins_pass(qnav, name):
    # arena's file prints 6 significant digits: its own, coarser tolerance applies.
    assert qnav("scen", f"builtin:{name}", "--limit", "60").code == 0


def test_scen_copied_files(tmp_path, qnav):
    copy_data("movingai/room-32-32-4.map", tmp_path)
    scen = copy_data("movingai/room-32-32-4-even-10.scen", tmp_path)
    report = _json(qnav("scen", scen, "--json"))
    assert (report["lines"], report["mismatches"]) == (130, 0)
    assert report["max_abs_error"] < 1e-6 and report["seconds"] >= 0
    assert report["map"] == "room-32-32-4" and report["scen"] == str(scen)
    assert _json(qnav("scen", scen, "--json", "--limit", "7"))["lines"] == 7
    assert _json(qnav("scen", scen, "--json", "--limit", "7", "--last"))["lines"] == 7
    assert _json(qnav("scen", scen, "--json", "--limit", "1000"))["lines"] == 130


def test_scen_with_a_wrong_optimal_length_exits_1_and_names_the_line(tmp_path, qnav):
    copy_data("movingai/room-32-32-4.map", tmp_path)
    good = "0\troom-32-32-4.map\t32\t32\t1\t29\t5\t25\t8.00000000\n"
    wrong = "6\troom-32-32-4.map\t32\t32\t22\t3\t2\t2\t27.00000000\n"
    scen = write(tmp_path, "wrong.scen", "version 1\n" + good + good + wrong + good)
    run = qnav("scen", scen)
    # stderr (not a terminal here) has the status lines of the count alone, ending at 4 of 4
    said = run.err.splitlines()
    assert run.code == 1 and all(line.startswith("scen: wrong.scen on room-32-32-4 ") for line in said)
    assert said[-1].startswith("scen: wrong.scen on room-32-32-4 4/4 lines") and said[-1].endswith("done")
    assert "1 mismatches" in run.out
    assert "line 4: [22, 3] -> [2, 2]: expected 27.0, got 27.48528" in run.out
    report = _json(qnav("scen", scen, "--json"))
    assert (report["lines"], report["mismatches"]) == (4, 1)
    assert report["failures"][0]["line"] == 4
    assert report["failures"][0]["got"] == pytest.approx(27.48528137, abs=1e-6)


def test_scen_tolerance_option(tmp_path, qnav):
    copy_data("movingai/room-32-32-4.map", tmp_path)
    scen = write(tmp_path, "r.scen", "version 1\n0\troom-32-32-4.map\t32\t32\t22\t3\t2\t2\t27.4853\n")
    assert qnav("scen", scen).code == 0  # 4 decimals printed: half a unit in the last one allowed
    assert qnav("scen", scen, "--tolerance", "1e-9").code == 1
    assert qnav("scen", scen, "--tolerance", "0.001").code == 0
