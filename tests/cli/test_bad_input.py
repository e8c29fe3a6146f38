"""Bad input to the ``qnav`` command: every case gets exit code 2 and ONE line on stderr that
names the file or option and the fault, never a traceback and never a silently wrong result.

The first part covers the faults the project promises to catch; the second part ("beyond the
list") is what a new user tried next, including the malformed-but-harmless files qnav accepts.
"""

from __future__ import annotations

import struct
import subprocess
import sys
import time
import tracemalloc
import zlib
from pathlib import Path

import numpy as np
import pytest
import yaml
from PIL import Image

from qnav.world.load import load_map
from qnav.world.pgm import write_pgm

from .cli_helpers import PNG_SIGNATURE, copy_data, write

GOOD_MAP = "type octile\nheight 3\nwidth 4\nmap\n....\n.@..\n....\n"
ROOM_SCEN_LINE = "0\troom-32-32-4.map\t32\t32\t22\t3\t2\t2\t27.48528137\n"


def _room(tmp_path: Path) -> Path:
    """A copy of the room-32-32-4 map in ``tmp_path`` (its .scen files then find it beside them)."""
    return copy_data("movingai/room-32-32-4.map", tmp_path)


def _image(folder: Path, name: str = "m.pgm") -> Path:
    """A 4x3 8-bit PGM: free (254) everywhere but one occupied pixel (0) at x=1, y=1."""
    samples = np.full((3, 4), 254, dtype=np.uint8)
    samples[1, 1] = 0
    return write_pgm(folder / name, samples)


def _ros_yaml(folder: Path, name: str = "m.yaml", **keys: object) -> Path:
    """A ROS map YAML with the usual keys; a key given as ``None`` is left out."""
    meta: dict[str, object] = {
        "image": "m.pgm",
        "resolution": 0.05,
        "origin": [0.0, 0.0, 0.0],
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
    }
    meta.update(keys)
    return write(folder, name, yaml.safe_dump({k: v for k, v in meta.items() if v is not None}))


def _show(path: Path, tmp_path: Path, *more: object) -> list[object]:
    return ["show", path, "--out", tmp_path / "out.png", *more]


# -- missing and empty files ----------------------------------------------------------------


@pytest.mark.parametrize("name", ["gone.map", "gone.txt", "gone.yaml", "gone.png", "gone"])
def test_missing_map_file(tmp_path, refused, name):
    refused(_show(tmp_path / name, tmp_path), name, "no such file")


def test_missing_scen_file(tmp_path, refused):
    refused(["scen", tmp_path / "gone.scen"], "gone.scen", "no such file")


@pytest.mark.parametrize("name", ["empty.map", "empty.txt", "empty"])
def test_empty_map_file(tmp_path, refused, name):
    refused(_show(write(tmp_path, name, ""), tmp_path), name, "empty")


def test_empty_yaml(tmp_path, refused):
    refused(_show(write(tmp_path, "empty.yaml", ""), tmp_path), "empty.yaml", "empty")


def test_empty_scen(tmp_path, refused):
    refused(["scen", write(tmp_path, "empty.scen", "")], "empty.scen", "empty")


# -- MovingAI .map headers and bodies ---------------------------------------------------------


@pytest.mark.parametrize(
    "text, words",
    [
        ("type hex\nheight 3\nwidth 4\nmap\n....\n....\n....\n", ["'hex'", "octile"]),
        ("type octile\nheight 3\nwidth 4\n....\n....\n....\n", ["header", "'....'"]),
        ("type octile\nheight 3\nwidth 4\n", ["no 'map' line"]),
        ("type octile\nheight three\nwidth 4\nmap\n....\n", ["'three'", "integer"]),
        ("type octile\nheight 3.0\nwidth 4\nmap\n....\n", ["'3.0'", "integer"]),
        ("type octile\nheight 3\nmap\n....\n....\n....\n", ["lacks 'width'"]),
        ("height 3\nwidth 4\nmap\n....\n....\n....\n", ["lacks 'type'"]),
        ("....\n....\n....\n", ["line 1", "header"]),
    ],
    ids=[
        "type-hex",
        "no-map-line",
        "header-only",
        "height-word",
        "height-float",
        "no-width",
        "no-type",
        "no-header",
    ],
)
def test_bad_map_header(tmp_path, refused, text, words):
    refused(_show(write(tmp_path, "bad.map", text), tmp_path), "bad.map", *words)


@pytest.mark.parametrize(
    "rows, words",
    [
        ("....\n....\n....\n....\n", ["height 3", "4 rows"]),
        ("....\n....\n", ["height 3", "2 rows"]),
        ("....\n.....\n....\n", ["row 1", "5 characters", "width 4"]),
        ("....\n...\n....\n", ["row 1", "3 characters", "width 4"]),
        ("....\n\n....\n", ["row 1", "0 characters", "width 4"]),
    ],
    ids=["more-rows", "fewer-rows", "long-row", "short-row", "blank-row-inside"],
)
def test_rows_disagree_with_header(tmp_path, refused, rows, words):
    path = write(tmp_path, "bad.map", "type octile\nheight 3\nwidth 4\nmap\n" + rows)
    refused(_show(path, tmp_path), "bad.map", *words)


@pytest.mark.parametrize("char", ["x", "#", "?", "\x00", "é", " "])
def test_unknown_terrain_character(tmp_path, refused, char):
    path = write(tmp_path, "bad.map", f"type octile\nheight 2\nwidth 3\nmap\n...\n.{char}.\n")
    refused(_show(path, tmp_path), "bad.map", "unknown terrain character", "x=1, y=1")


# -- absurd sizes: refused before anything is allocated -----------------------------------------


def _png_claiming(width: int, height: int) -> bytes:
    """A 65-byte PNG whose header claims ``width`` x ``height`` 8-bit grey pixels."""

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    return PNG_SIGNATURE + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(b"")) + chunk(b"IEND", b"")


@pytest.mark.parametrize(
    "name, content, words",
    [
        ("huge.map", "type octile\nheight 99999999\nwidth 99999999\nmap\n", ["99999999", "limit"]),
        # Within the cell limit (268 M cells), but the file holds one row: the row count is
        # checked before the array is made.
        ("limit.map", "type octile\nheight 16384\nwidth 16384\nmap\n.\n", ["16384", "1 rows"]),
        ("huge.pgm", b"P5\n99999 99999\n255\n", ["99999x99999", "limit"]),
        ("limit.pgm", b"P5\n16384 16384\n255\n\x00", ["truncated"]),
        ("huge.png", _png_claiming(100_000, 100_000), ["absurdly large"]),
        ("limit.png", _png_claiming(16384, 16384), ["absurdly large"]),
    ],
)
def test_absurd_size_refused_quickly_without_allocating(tmp_path, refused, name, content, words):
    path = write(tmp_path, name, content)
    assert path.stat().st_size < 100
    refused(_show(path, tmp_path), name)  # once first, so the imports it makes are not counted
    tracemalloc.start()
    t0 = time.perf_counter()
    try:
        refused(_show(path, tmp_path), name, *words)
    finally:
        seconds = time.perf_counter() - t0
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
    assert seconds < 2.0
    assert peak < 16 * 2**20, f"{peak} bytes allocated to refuse a {path.stat().st_size}-byte file"


# -- .scen files ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "text, words",
    [
        (
            "version 1\n0\troom-32-32-4.map\t33\t32\t22\t3\t2\t2\t27.48528137\n",
            ["line 2", "33x32", "disagrees", "32x32"],
        ),
        ("version 1\n0\troom-32-32-4.map\t32\t32\t22\t3\t2\t2\n", ["line 2", "9", "got 8"]),
        ("version 1\n0\troom-32-32-4.map\t32\t32\n", ["line 2", "got 4"]),
        ("version 1\n0\troom-32-32-4.map\t32\t32\tx\t3\t2\t2\t27.4\n", ["line 2", "numbers"]),
        ("version 1\n0\troom-32-32-4.map\t32\t32\t22\t3\t2\t2\tlong\n", ["line 2", "numbers"]),
        ("version 1\n0\troom-32-32-4.map\t32\t32\t22\t3\t2\t2\tnan\n", ["line 2", "'nan'"]),
        ("version 1\n0\troom-32-32-4.map\t32\t32\t22\t3\t2\t2\t-1\n", ["line 2", "'-1'"]),
        (ROOM_SCEN_LINE, ["line 1", "version 1"]),
        ("version 2\n" + ROOM_SCEN_LINE, ["line 1", "version 1"]),
        ("version 1\n", ["no scenario lines"]),
        ("version 1\n0\troom-32-32-4.map\t32\t32\t0\t0\t2\t2\t3\n", ["line 2", "start", "blocked"]),
        ("version 1\n0\troom-32-32-4.map\t32\t32\t22\t3\t2\t40\t3\n", ["line 2", "goal", "outside"]),
    ],
    ids=[
        "size-disagrees",
        "8-fields",
        "4-fields",
        "start-x-word",
        "length-word",
        "length-nan",
        "length-negative",
        "no-version",
        "version-2",
        "only-version",
        "start-blocked",
        "goal-outside",
    ],
)
def test_bad_scen(tmp_path, refused, text, words):
    _room(tmp_path)
    refused(["scen", write(tmp_path, "bad.scen", text)], "bad.scen", *words)


# -- ROS map YAML -----------------------------------------------------------------------------


@pytest.mark.parametrize(
    "text, words",
    [
        ("- image: m.pgm\n- resolution: 0.05\n", ["mapping", "list"]),
        ("just a sentence\n", ["mapping", "str"]),
        ("42\n", ["mapping", "int"]),
        ("image: [m.pgm\n", ["not valid yaml", "line 2"]),
    ],
    ids=["list", "string", "number", "broken-syntax"],
)
def test_ros_yaml_not_a_mapping(tmp_path, refused, text, words):
    _image(tmp_path)
    refused(_show(write(tmp_path, "m.yaml", text), tmp_path), "m.yaml", *words)


@pytest.mark.parametrize("key", ["image", "resolution", "origin", "occupied_thresh", "free_thresh"])
def test_ros_yaml_lacks_required_key(tmp_path, refused, key):
    _image(tmp_path)
    path = _ros_yaml(tmp_path, **{key: None})
    refused(_show(path, tmp_path), "m.yaml", "missing", f"'{key}'")


@pytest.mark.parametrize("resolution", [0, 0.0, -0.05, "-1e-3"])
def test_ros_yaml_resolution_not_positive(tmp_path, refused, resolution):
    _image(tmp_path)
    path = _ros_yaml(tmp_path, resolution=resolution)
    refused(_show(path, tmp_path), "m.yaml", "'resolution'", "positive")


@pytest.mark.parametrize(
    "origin, words",
    [
        ([0.0, 0.0], ["[x, y, yaw]"]),
        ([0.0, 0.0, 0.0, 0.0], ["[x, y, yaw]"]),
        ("abc", ["[x, y, yaw]", "'abc'"]),
        (["a", "b", "c"], ["finite number", "'a'"]),
        ({"x": 0, "y": 0, "yaw": 0}, ["[x, y, yaw]"]),
        ([0.0, 0.0, True], ["finite number", "True"]),
        ([0.0, float("nan"), 0.0], ["finite number", "nan"]),
    ],
    ids=["two", "four", "string", "words", "mapping", "bool", "nan"],
)
def test_ros_yaml_origin_not_three_numbers(tmp_path, refused, origin, words):
    _image(tmp_path)
    path = _ros_yaml(tmp_path, origin=origin)
    refused(_show(path, tmp_path), "m.yaml", "'origin'", *words)


@pytest.mark.parametrize(
    "keys, words",
    [
        ({"occupied_thresh": 0.1, "free_thresh": 0.6}, ["out of order", "free_thresh 0.6"]),
        ({"occupied_thresh": 1.5}, ["'occupied_thresh'", "[0, 1]"]),
        ({"free_thresh": -0.1}, ["'free_thresh'", "[0, 1]"]),
    ],
    ids=["swapped", "occupied-above-1", "free-below-0"],
)
def test_ros_yaml_thresholds_out_of_order(tmp_path, refused, keys, words):
    _image(tmp_path)
    refused(_show(_ros_yaml(tmp_path, **keys), tmp_path), "m.yaml", *words)


def test_ros_yaml_image_missing(tmp_path, refused):
    path = _ros_yaml(tmp_path, image="nothere.pgm")
    refused(_show(path, tmp_path), "m.yaml", "nothere.pgm", "no such file")


@pytest.mark.parametrize(
    "name, content",
    [
        ("fake.png", "I am a text file, not a picture\n"),
        ("fake.pgm", "P5 but not really\n"),
        ("fake.jpg", b"\xff\xd8\xff\xe0 truncated"),
        ("trunc.png", PNG_SIGNATURE + b"xxxx"),
    ],
)
def test_ros_yaml_image_not_an_image(tmp_path, refused, name, content):
    write(tmp_path, name, content)
    path = _ros_yaml(tmp_path, image=name)
    refused(_show(path, tmp_path), "m.yaml", name)


# -- start and goal ---------------------------------------------------------------------------

ROOM = ["plan", "--map", "builtin:room-32-32-4"]


@pytest.mark.parametrize(
    "endpoints, words",
    [
        (["--start", "32,3", "--goal", "2,2"], ["--start", "(32,3)", "outside", "0..31"]),
        (["--start", "22,3", "--goal", "2,99"], ["--goal", "(2,99)", "outside"]),
        (["--start=-1,3", "--goal", "2,2"], ["--start", "(-1,3)", "outside"]),
        (["--start", "-1,3", "--goal", "2,2"], ["--start", "(-1,3)", "outside"]),
        (["--start", "0,0", "--goal", "2,2"], ["--start", "(0,0)", "blocked"]),
        (["--start", "22,3", "--goal", "0,0"], ["--goal", "(0,0)", "blocked"]),
    ],
    ids=[
        "start-right",
        "goal-below",
        "start-negative",
        "start-negative-spaced",
        "start-blocked",
        "goal-blocked",
    ],
)
def test_endpoint_outside_or_blocked(refused, endpoints, words):
    refused([*ROOM, *endpoints], "room-32-32-4", *words)


@pytest.mark.parametrize("value", ["3", "a,b", "1,2,3", "", "1.5,2", "3,", ",3", "1;2"])
def test_cell_does_not_parse(refused, value):
    refused([*ROOM, f"--start={value}", "--goal", "2,2"], "--start", repr(value), "X,Y")


@pytest.mark.parametrize("value", ["3", "a,b", "1,2,3", "nan,0", "inf,1"])
def test_world_point_does_not_parse(refused, value):
    argv = ["plan", "--map", "builtin:turtlebot3-world", "--world", f"--start={value}"]
    refused(argv, "--start", repr(value))


def test_world_point_outside_or_blocked(refused):
    base = ["plan", "--map", "builtin:turtlebot3-world", "--world"]
    # The map's lower-left corner is at (-10, -10) m; it is 384 cells of 0.05 m = 19.2 m wide.
    refused([*base, "--start", "9.3,0", "--goal", "0,0"], "--start", "(9.3,0) m", "outside", "(-10,-10)")
    refused([*base, "--start", "-10.01,0"], "(-10.01,0) m", "outside")
    # (0, 0) m is cell (200, 183), an obstacle in the middle of the TurtleBot3 world.
    refused([*base, "--start", "0,0", "--goal", "1,1"], "--start", "(0,0) m", "(200,183)", "blocked")


@pytest.mark.parametrize("map_spec", ["builtin:room-32-32-4", "builtin:paper-20x20", "image"])
def test_world_on_map_without_metric_frame(tmp_path, refused, map_spec):
    if map_spec == "image":
        map_spec = str(_image(tmp_path))
    refused(["plan", "--map", map_spec, "--world", "--start", "0,0", "--goal", "1,1"], "--world", "metric")


def test_missing_endpoints_on_map_that_stores_none(refused):
    refused(ROOM, "--start", "--goal", "required", "room-32-32-4")


# -- unknown names and option values ------------------------------------------------------------


@pytest.mark.parametrize(
    "argv, words",
    [
        (["plan", "--map", "builtin:nope", "--start", "1,1", "--goal", "2,2"], ["builtin:nope"]),
        (["show", "builtin:nope"], ["builtin:nope"]),
        (["show", "builtin:"], ["builtin:"]),
        (["scen", "builtin:nope"], ["builtin:nope"]),
        (["scen", "builtin:empty-room"], ["builtin:empty-room", ".scen"]),
        (["bench", "astar", "--maps", "nope"], ["--maps", "nope"]),
    ],
)
def test_unknown_builtin(refused, argv, words):
    refused(argv, *words)


@pytest.mark.parametrize(
    "argv, words",
    [
        (["plan", "--connectivity", "6"], ["--connectivity", "6", "4, 8"]),
        (["plan", "--map", "builtin:arena", "--connectivity", "six"], ["--connectivity", "six"]),
        (["plan", "--map", "builtin:arena", "--planner", "bfs"], ["--planner", "bfs"]),
        (["scen", "builtin:arena", "--limit", "abc"], ["--limit", "abc"]),
        (["plan", "--map", "builtin:arena", "--swamp", "wet"], ["--swamp", "wet"]),
        (["plan", "--map", "builtin:arena", "--bogus"], ["unrecognized", "--bogus"]),
        (["plan"], ["--map", "required"]),
        (["plan", "--map"], ["--map", "expected one argument"]),
        (["frob"], ["frob", "invalid choice"]),
        ([], ["command", "required"]),
        (["bench"], ["bench", "required"]),
    ],
)
def test_argparse_errors_are_one_line(refused, argv, words):
    refused(argv, *words)


@pytest.mark.parametrize("value", ["0", "2", "-0.5", "nan"])
def test_threshold_out_of_range(tmp_path, refused, value):
    argv = ["show", "builtin:arena", f"--threshold={value}", "--out", tmp_path / "x.png"]
    refused(argv, "--threshold", "(0, 1]")


# -- never overwrite without --force ------------------------------------------------------------


@pytest.mark.parametrize(
    "argv, option",
    [
        (["show", "builtin:arena", "--out"], "--out"),
        (["plan", "--map", "builtin:room-32-32-4", "--start", "22,3", "--goal", "2,2", "--plot"], "--plot"),
    ],
    ids=["show-out", "plan-plot"],
)
def test_existing_output_needs_force(tmp_path, qnav, refused, argv, option):
    target = write(tmp_path, "picture.png", b"precious, not a picture")
    refused([*argv, target], option, "picture.png", "exists", "--force")
    assert target.read_bytes() == b"precious, not a picture"
    assert qnav(*argv, target, "--force").code == 0
    assert target.read_bytes().startswith(PNG_SIGNATURE)


# -- the same through a real process --------------------------------------------------------------


def _process(*argv: object, cwd: Path, script: bool = False) -> subprocess.CompletedProcess[str]:
    command = [str(Path(sys.executable).with_name("qnav"))] if script else [sys.executable, "-m", "qnav"]
    return subprocess.run([*command, *map(str, argv)], cwd=cwd, capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize(
    "argv, words",
    [
        (["show", "gone.map"], ["gone.map", "no such file"]),
        (["plan", "--connectivity", "6"], ["--connectivity", "6"]),
        (["plan", "--map", "builtin:room-32-32-4", "--start", "3", "--goal", "2,2"], ["--start", "'3'"]),
        (["show", "huge.map"], ["huge.map", "limit"]),
        (["plan", "--map", "builtin:turtlebot3-world", "--world", "--start", "1e308,0"], ["outside"]),
    ],
    ids=["missing", "argparse", "bad-cell", "huge", "overflow"],
)
def test_bad_input_in_a_real_process(tmp_path, argv, words):
    write(tmp_path, "huge.map", "type octile\nheight 99999999\nwidth 99999999\nmap\n")
    done = _process(*argv, cwd=tmp_path)
    assert "Traceback" not in done.stderr
    assert done.returncode == 2, done.stderr
    assert len(done.stderr.splitlines()) == 1, done.stderr
    for word in words:
        assert word in done.stderr
    assert done.stdout == ""


def test_console_script_refuses_in_one_line(tmp_path):
    if not Path(sys.executable).with_name("qnav").exists():
        pytest.skip("no qnav console script beside this Python")
    done = _process("show", "gone.map", cwd=tmp_path, script=True)
    assert (done.returncode, len(done.stderr.splitlines())) == (2, 1), done.stderr
    assert "gone.map: no such file" in done.stderr


def test_python_dash_m_qnav_runs(tmp_path):
    done = _process("--version", cwd=tmp_path)
    assert done.returncode == 0 and done.stdout.startswith("qnav "), done.stderr


# == beyond the list: what a new user tried next ================================================


def _grid_of(path: Path) -> np.ndarray:
    return np.asarray(load_map(str(path)).free)


GOOD_FREE = np.array([[1, 1, 1, 1], [1, 0, 1, 1], [1, 1, 1, 1]], dtype=bool)


@pytest.mark.parametrize(
    "name, content",
    [
        ("crlf.map", GOOD_MAP.replace("\n", "\r\n")),
        ("cr.map", GOOD_MAP.replace("\n", "\r")),
        ("bom.map", "\ufeff" + GOOD_MAP),
        ("nonewline.map", GOOD_MAP.rstrip("\n")),
        ("trailing.map", GOOD_MAP.replace("....\n.@..\n", "....  \n.@..\t\n") + "   \n\n"),
        ("order.map", GOOD_MAP.replace("height 3\nwidth 4", "width 4\nheight 3")),
        ("case.map", GOOD_MAP.replace("type octile", "Type OCTILE")),
        ("spaced.map", GOOD_MAP.replace("height 3", "  height   3  ")),
        ("bom-noext", "\ufeff" + GOOD_MAP),
    ],
)
def test_harmless_map_variations_are_accepted(tmp_path, qnav, name, content):
    """CRLF/CR endings, a BOM, no final newline, blanks at row ends (never terrain), header keys
    in another order or case: all read as the plain file would be."""
    path = write(tmp_path, name, content)
    assert np.array_equal(_grid_of(path), GOOD_FREE)
    run = qnav("plan", "--map", path, "--start", "0,0", "--goal", "3,2", "--json")
    assert run.code == 0, run.err


@pytest.mark.parametrize(
    "content, words",
    [
        (GOOD_MAP.replace(".@..", ".\t.."), ["terrain character '\\t'", "x=1, y=1"]),
        (GOOD_MAP.replace(".@..", " .@."), ["terrain character ' '", "x=0"]),
        (GOOD_MAP.replace("width 4\n", "width 4\nfoo 3\n"), ["line 4", "'foo 3'"]),
        (GOOD_MAP.replace("width 4\n", "width 4\nheight 3\n"), ["line 4", "repeats 'height'"]),
        (GOOD_MAP.replace("height 3", "height -3"), ["4x-3", "positive"]),
        (GOOD_MAP.replace("height 3", "height 0"), ["4x0", "positive"]),
        (GOOD_MAP.replace("width 4", "width 0"), ["0x3", "positive"]),
        (GOOD_MAP.replace("height 3", "height"), ["line 2", "'height'"]),
        (GOOD_MAP.replace(".@..", ".\u00e9.."), ["terrain character 'é'"]),
        (GOOD_MAP.encode().replace(b".@..", b".\xe9.."), ["utf-8"]),
        (b"\x00\x01\x02\xff\xfe binary junk" * 10, ["not a text file"]),
        (b"\x00" * 300, ["line 1", "header"]),
    ],
    ids=[
        "tab-in-row",
        "leading-space",
        "extra-key",
        "repeated-key",
        "negative-height",
        "height-0",
        "width-0",
        "height-no-value",
        "utf8-letter",
        "latin1-byte",
        "binary",
        "nul-bytes",
    ],
)
def test_malformed_map_variations_are_refused(tmp_path, refused, content, words):
    refused(_show(write(tmp_path, "odd.map", content), tmp_path), "odd.map", *words)


def test_huge_single_line_is_refused_quickly(tmp_path, refused):
    path = write(tmp_path, "long.map", "type octile\nheight 1\nwidth 4\nmap\n" + "." * 5_000_000 + "\n")
    t0 = time.perf_counter()
    refused(_show(path, tmp_path), "long.map", "5000000 characters", "width 4")
    assert time.perf_counter() - t0 < 5.0


def test_huge_single_line_header_is_quoted_short(tmp_path, refused):
    path = write(tmp_path, "long.map", "x" * 1_000_000)
    line = refused(_show(path, tmp_path), "long.map", "header")
    assert len(line) < 300


# -- ASCII .txt maps --


@pytest.mark.parametrize(
    "content, words",
    [
        ("....\n..\n....\n", ["row 1", "2 characters", "first row has 4"]),
        ("....\n....\n.....\n", ["row 2", "5 characters"]),
        ("..\t.\n....\n", ["'\\t'", "x=2, y=0"]),
        (".S..\n.S.G\n", ["more than one 'S'"]),
        ("; only a comment\n\n", ["empty"]),
        ("..x.\n", ["'x'", "x=2"]),
    ],
    ids=["ragged-short", "ragged-long", "tab", "two-starts", "only-comments", "letter"],
)
def test_malformed_ascii_maps_are_refused(tmp_path, refused, content, words):
    refused(_show(write(tmp_path, "odd.txt", content), tmp_path), "odd.txt", *words)


@pytest.mark.parametrize(
    "content",
    [
        "####\n#S.#\n#.G#\n####\n",
        "\ufeff####\r\n#S.#\r\n#.G#\r\n####\r\n",
        "####\r#S.#\r#.G#\r####",
        "; comment\n\n####\n#S.#\n; inside\n#.G#\n####\n\n\n",
    ],
    ids=["plain", "bom-crlf", "old-mac-cr", "comments-blank-lines"],
)
def test_harmless_ascii_variations_are_accepted(tmp_path, qnav, content):
    path = write(tmp_path, "ok.txt", content)
    grid = load_map(str(path))
    assert (grid.width, grid.height, grid.start, grid.goal) == (4, 4, (1, 1), (2, 2))
    assert qnav("plan", "--map", path).code == 0


# -- ROS YAML and images --


def test_yaml_png_that_is_really_text(tmp_path, refused):
    write(tmp_path, "map.png", "this 'image' is a text file\n")
    path = _ros_yaml(tmp_path, image="map.png")
    refused(_show(path, tmp_path), "m.yaml", "map.png", "not a readable image")


def test_yaml_image_is_a_folder(tmp_path, refused):
    (tmp_path / "maps").mkdir()
    path = _ros_yaml(tmp_path, image="maps")
    refused(_show(path, tmp_path), "m.yaml", "maps", "directory")


def test_yaml_image_is_the_yaml_itself(tmp_path, refused):
    path = _ros_yaml(tmp_path, image="m.yaml")
    refused(_show(path, tmp_path), "m.yaml", "not a readable image")


@pytest.mark.parametrize(
    "text, words",
    [
        (
            'image: m.pgm\nresolution: 0.05\norigin: "abc"\noccupied_thresh: 0.65\nfree_thresh: 0.2\n',
            ["'origin'", "'abc'"],
        ),
        (
            "image: m.pgm\nresolution: .inf\norigin: [0, 0, 0]\noccupied_thresh: 0.65\nfree_thresh: 0.2\n",
            ["'resolution'", "finite"],
        ),
        (
            "image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\noccupied_thresh: 0.65\nfree_thresh: 0.2\n"
            "negate: 2\n",
            ["'negate'", "2"],
        ),
        (
            "image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\noccupied_thresh: 0.65\nfree_thresh: 0.2\n"
            "mode: fancy\n",
            ["mode", "'fancy'"],
        ),
        (
            "image: [m.pgm]\nresolution: 0.05\norigin: [0, 0, 0]\noccupied_thresh: 0.65\nfree_thresh: 0.2\n",
            ["'image'", "file name"],
        ),
        (
            'image: ""\nresolution: 0.05\norigin: [0, 0, 0]\noccupied_thresh: 0.65\nfree_thresh: 0.2\n',
            ["'image'", "file name"],
        ),
        ("image: m.pgm\nresolution: 0.05\n---\norigin: [0, 0, 0]\n", ["not valid yaml", "document"]),
        ("\xff\xfe\x00 binary", ["not a text file"]),
    ],
    ids=[
        "origin-string",
        "resolution-inf",
        "negate-2",
        "mode",
        "image-list",
        "image-empty",
        "two-documents",
        "binary",
    ],
)
def test_more_malformed_yaml_is_refused(tmp_path, refused, text, words):
    _image(tmp_path)
    content = text.encode("latin-1") if text.startswith("\xff") else text
    refused(_show(write(tmp_path, "m.yaml", content), tmp_path), "m.yaml", *words)


def test_yaml_with_bom_and_crlf_is_accepted(tmp_path, qnav):
    _image(tmp_path)
    text = _ros_yaml(tmp_path).read_text().replace("\n", "\r\n")
    path = write(tmp_path, "crlf.yaml", "\ufeff" + text)
    grid = load_map(str(path))
    assert (grid.width, grid.height, grid.free_count, grid.resolution) == (4, 3, 11, 0.05)


def test_sixteen_bit_pgm_and_png_are_read_at_full_depth(tmp_path, qnav):
    """16-bit images keep their 16 bits: 65535 is white (free), 0 black; at threshold 0.5 the
    grey 32768 is free and 32767 blocked, which 8 bits could not tell apart."""
    samples = np.full((3, 5), 65535, dtype=np.uint16)
    samples[1, 1] = 0
    samples[1, 3] = 32767  # just below half: blocked
    samples[2, 4] = 32768  # just above half: free
    write_pgm(tmp_path / "deep.pgm", samples)
    Image.fromarray(samples).save(tmp_path / "deep.png")
    expected = samples >= 32768
    for name in ("deep.pgm", "deep.png"):
        assert np.array_equal(_grid_of(tmp_path / name), expected), name
    # As the image of a ROS map: occ = 1 - v/65535, so 0 is occupied and 32767 (occ 0.5) unknown.
    path = _ros_yaml(tmp_path, image="deep.pgm")
    grid = load_map(str(path))
    assert not grid.free[1, 1] and not grid.free[1, 3] and grid.unknown[1, 3] and grid.free[0, 0]
    assert qnav("plan", "--map", path, "--start", "0,0", "--goal", "4,1").code == 0


@pytest.mark.parametrize(
    "name, content, words",
    [
        ("trunc.pgm", b"P5\n4 4\n255\nab", ["truncated"]),
        ("over.pgm", b"P2\n2 2\n255\n0 1 2 300\n", ["300", "maxval 255"]),
        ("text.png", b"hello, I am not a PNG", ["not a readable image"]),
        ("trunc.png", PNG_SIGNATURE + b"\x00\x00", ["not a readable image"]),
        ("empty.png", b"", ["not a readable image"]),
        ("float.tif", None, ["unsupported pixel type"]),
    ],
)
def test_broken_images_are_refused(tmp_path, refused, name, content, words):
    if content is None:
        Image.fromarray(np.zeros((2, 2), dtype=np.float32)).save(tmp_path / name)
    else:
        write(tmp_path, name, content)
    refused(_show(tmp_path / name, tmp_path), name, *words)


# -- .scen files --


def test_scen_pointing_at_a_map_not_beside_it(tmp_path, refused):
    path = write(tmp_path, "x.scen", "version 1\n0\tsomewhere/else.map\t32\t32\t1\t1\t2\t2\t1.41421356\n")
    refused(["scen", path], "x.scen", "else.map", "--map")


def test_scen_naming_a_builtin_of_another_size(tmp_path, refused):
    # arena.map is not beside it, so the built-in arena (49x49) is used and does not fit.
    path = write(tmp_path, "x.scen", "version 1\n" + ROOM_SCEN_LINE.replace("room-32-32-4", "arena"))
    refused(["scen", path], "x.scen", "32x32", "arena (49x49)")


def test_scen_with_lines_for_two_maps(tmp_path, refused):
    _room(tmp_path)
    other = ROOM_SCEN_LINE.replace("room-32-32-4", "empty-32-32")
    path = write(tmp_path, "x.scen", "version 1\n" + ROOM_SCEN_LINE + other)
    refused(["scen", path], "x.scen", "line 3", "empty-32-32.map", "room-32-32-4.map")


def test_scen_run_on_an_explicit_map_of_another_name_is_accepted(tmp_path, qnav):
    """``--map`` overrides the name in the file (renamed copies are common); the sizes, starts
    and goals are still checked, and the lengths compared."""
    copy_data("movingai/room-32-32-4.map", tmp_path, "renamed.map")
    path = write(tmp_path, "x.scen", "version 1\n" + ROOM_SCEN_LINE)
    assert qnav("scen", path, "--map", tmp_path / "renamed.map").code == 0


def test_scen_given_as_a_map_gets_a_hint(tmp_path, refused):
    path = write(tmp_path, "x.scen", "version 1\n" + ROOM_SCEN_LINE)
    refused(["plan", "--map", path], "x.scen", "scenario", "qnav scen")
    noext = write(tmp_path, "queries", "version 1\n" + ROOM_SCEN_LINE)
    refused(["show", noext], "queries", "scenario")


def test_map_given_as_a_scen(tmp_path, refused):
    refused(["scen", _room(tmp_path)], "room-32-32-4.map", "line 1", "version 1", "type octile")


@pytest.mark.parametrize(
    "text",
    [
        "version 1\n" + ROOM_SCEN_LINE.replace("\t", "   "),
        "\ufeffversion 1.0\r\n" + ROOM_SCEN_LINE.replace("\n", "\r\n"),
        "\n\nversion 1\n\n" + ROOM_SCEN_LINE + "\n\n",
        "version 1\n" + ROOM_SCEN_LINE.replace("room-32-32-4.map", "maps/dao/room-32-32-4.map"),
        "version 1\n" + ROOM_SCEN_LINE.replace("room-32-32-4.map", "maps\\room-32-32-4.map"),
    ],
    ids=["spaces", "bom-crlf-1.0", "blank-lines", "posix-folder", "windows-folder"],
)
def test_harmless_scen_variations_are_accepted(tmp_path, qnav, text):
    _room(tmp_path)
    run = qnav("scen", write(tmp_path, "x.scen", text))
    assert run.code == 0, run.err


@pytest.mark.parametrize(
    "more, words",
    [
        (["--limit", "0"], ["--limit", "0", "at least 1"]),
        (["--limit", "-3"], ["--limit", "-3"]),
        (["--last"], ["--last", "--limit"]),
        (["--tolerance", "nan"], ["--tolerance", "nan"]),
        (["--tolerance", "inf"], ["--tolerance", "inf"]),
        (["--tolerance", "-1"], ["--tolerance", "-1"]),
    ],
)
def test_scen_options_out_of_range(refused, more, words):
    refused(["scen", "builtin:room-32-32-4", *more], *words)


# -- odd names, paths and outputs --


def test_empty_map_name(tmp_path, refused):
    refused(["show", "", "--out", tmp_path / "x.png"], "map name is empty")


def test_map_path_is_a_folder(tmp_path, refused):
    (tmp_path / "maps").mkdir()
    refused(["show", tmp_path / "maps"], "maps", "folder")


def test_file_name_with_a_newline_stays_one_line(tmp_path, refused):
    refused(["show", tmp_path / "a\nb.map"], "a\\nb.map", "no such file")


@pytest.mark.parametrize("name", ["picture.jpg", "picture.pdf", "picture"])
def test_picture_name_must_be_png(tmp_path, refused, name):
    refused(["show", "builtin:arena", "--out", tmp_path / name], "--out", name, "png")
    assert not (tmp_path / name).exists()


def test_picture_path_is_a_folder(tmp_path, refused):
    (tmp_path / "pics.png").mkdir()
    refused(["show", "builtin:arena", "--out", tmp_path / "pics.png", "--force"], "--out", "folder")


def test_picture_under_a_file(tmp_path, refused):
    write(tmp_path, "notadir", "x")
    refused(["show", "builtin:arena", "--out", tmp_path / "notadir" / "x.png"], "notadir", "not a folder")


# -- --world coordinates --


def test_world_coordinates_so_far_out_they_overflow(refused):
    base = ["plan", "--map", "builtin:turtlebot3-world", "--world", "--goal", "0,0"]
    refused([*base, "--start", "1e308,0"], "--start", "outside")
    refused([*base, "--start", "-1e308,-1e308"], "--start", "outside")


def test_tiny_resolution_does_not_overflow(tmp_path, refused):
    _image(tmp_path)
    path = _ros_yaml(tmp_path, resolution=1e-320)
    refused(["plan", "--map", path, "--world", "--start", "1,0", "--goal", "0,0"], "--start", "outside")


# -- demo --


def test_demo_on_a_map_without_free_cells(tmp_path, refused):
    path = write(tmp_path, "solid.txt", "####\n####\n")
    refused(["demo", "--map", path, "--out", tmp_path / "out"], "--map", "solid", "no two free cells")
    assert not (tmp_path / "out").exists()


def test_demo_with_a_bad_map_leaves_no_folder(tmp_path, refused):
    refused(["demo", "--map", tmp_path / "gone.map", "--out", tmp_path / "out"], "gone.map")
    assert not (tmp_path / "out").exists()


def test_demo_out_is_a_file(tmp_path, refused):
    path = write(tmp_path, "out", "x")
    refused(["demo", "--out", path], "--out", "not a folder")
    assert path.read_text() == "x"


# -- main() itself --


def test_main_returns_codes_instead_of_exiting(qnav):
    assert qnav("--version").code == 0
    assert qnav("plan", "--help").code == 0
    assert qnav("plan", "--connectivity", "6").code == 2
