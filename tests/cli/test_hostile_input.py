"""Hostile input (issue 13, the input side): every class bounded when read, no file that is
not a file, no traceback, nothing accepted that would be wrong."""

from __future__ import annotations

import io
import json
import os
import signal
import subprocess
import sys
import time
import tracemalloc
import zipfile
from pathlib import Path

import numpy as np
import pytest

import qnav.cli.maps
import qnav.world.grid
import qnav.world.movingai
from qnav.bench.suite.schema import parse_suite
from qnav.cli.main import main
from qnav.errors import MapFormatError, ModelFileError, QnavError, ScenarioError
from qnav.evaluate.compare import MAX_PAIRS
from qnav.fileio.reading import MAX_YAML_BYTES, check_regular, load_yaml, read_bytes
from qnav.learn.model import Model, check_model_fits, load_model, save_model
from qnav.learn.qlearning import TrainConfig
from qnav.learn.state import StateConfig
from qnav.learn.table import QTable
from qnav.world.grid import Grid, check_size
from qnav.world.movingai import parse_scen
from qnav.world.ros import read_ros

LAUGHS = "\n".join(
    ['a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]']
    + [f"{chr(98 + i)}: &{chr(98 + i)} [{','.join(['*' + chr(97 + i)] * 9)}]" for i in range(8)]
)


# -- YAML: aliases refused, size capped ------------------------------------------------------


@pytest.mark.parametrize("key", ["image", "resolution", "origin", "mode"])
def test_billion_laughs_in_a_ros_yaml_is_refused_at_once(tmp_path: Path, key: str) -> None:
    yaml_file = tmp_path / "bomb.yaml"
    yaml_file.write_text(
        LAUGHS.replace("i: &i", "i: &i") + f"\n{key}: *i\nresolution: 1\norigin: [0, 0, 0]\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.2\nimage: x.pgm\n"
    )
    started = time.monotonic()
    with pytest.raises(MapFormatError, match="anchors and aliases are not allowed"):
        read_ros(yaml_file)
    assert time.monotonic() - started < 2


def test_plain_yaml_and_lone_anchor_still_read() -> None:
    assert load_yaml("a: [1, 2]\nb: {c: 3}\n", "t") == {"a": [1, 2], "b": {"c": 3}}
    assert load_yaml("a: &x 1\n", "t") == {"a": 1}  # an anchor nobody refers to repeats nothing
    assert load_yaml("", "t") is None
    with pytest.raises(MapFormatError, match="aliases"):
        load_yaml("a: &x [1]\nb: *x\n", "t")
    with pytest.raises(MapFormatError, match=str(MAX_YAML_BYTES)):
        load_yaml("a: 1\n" * (MAX_YAML_BYTES // 4), "t")
    with pytest.raises(MapFormatError, match="not valid YAML"):
        load_yaml("\x00", "t")
    with pytest.raises(MapFormatError, match="limit of"):
        load_yaml("[" * 5000, "t")


# -- files that are not files ----------------------------------------------------------------


@pytest.fixture
def fifo(tmp_path: Path) -> Path:
    path = tmp_path / "pipe"
    os.mkfifo(path)
    return path


def _within(seconds: int, call, *args):  # type: ignore[no-untyped-def]
    def fire(signum, frame):  # type: ignore[no-untyped-def]
        raise TimeoutError("hung on a FIFO")

    old = signal.signal(signal.SIGALRM, fire)
    signal.alarm(seconds)
    try:
        return call(*args)
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


@pytest.mark.parametrize(
    "name", ["m.map", "m.yaml", "m.pgm", "m.png", "m.txt", "m.scen", "nosuffix", "m.npz"]
)
def test_a_fifo_is_refused_by_every_reader(tmp_path: Path, name: str) -> None:
    path = tmp_path / name
    os.mkfifo(path)
    from qnav.world.load import load_map

    reader = {"m.scen": qnav.world.movingai.read_scen, "m.npz": load_model}.get(name, load_map)
    with pytest.raises(QnavError, match="FIFO"):
        _within(5, reader, path)


def test_a_fifo_named_by_a_yaml_image_is_refused(tmp_path: Path, fifo: Path) -> None:
    yaml_file = tmp_path / "m.yaml"
    yaml_file.write_text(
        f"image: {fifo.name}\nresolution: 1\norigin: [0,0,0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.2\n"
    )
    with pytest.raises(MapFormatError, match="FIFO"):
        _within(5, read_ros, yaml_file)


def test_fifo_config_and_suite_toml_are_refused(refused, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    from qnav.bench.suite.schema import load_suite
    from qnav.learn.config import load_run_config

    toml = tmp_path / "pipe.toml"
    os.mkfifo(toml)
    for reader in (load_run_config, load_suite):
        with pytest.raises(QnavError, match="FIFO"):
            _within(5, reader, str(toml))
    refused(["show", str(toml), "--out", tmp_path / "x.png"], "FIFO")


def test_check_regular_names_what_the_path_is(tmp_path: Path) -> None:
    with pytest.raises(MapFormatError, match="folder"):
        check_regular(tmp_path)
    with pytest.raises(MapFormatError, match="device"):
        check_regular("/dev/zero")
    with pytest.raises(MapFormatError, match="no such file"):
        read_bytes(tmp_path / "nope")
    (tmp_path / "big").write_bytes(b"x" * 100)
    with pytest.raises(MapFormatError, match="limit of 10"):
        read_bytes(tmp_path / "big", limit=10)


# -- models: headers checked before allocating; values validated ------------------------------


def _member(header_shape: tuple[int, ...], payload: bytes, dtype: str = "<f8") -> bytes:
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, {"descr": dtype, "fortran_order": False, "shape": header_shape})
    return buf.getvalue() + payload


def _model_file(tmp_path: Path, **arrays: np.ndarray) -> Path:
    keys = np.array([3, 17, 40], dtype=np.int64)
    table = QTable.from_arrays(keys, np.zeros((3, 7)), np.ones((3, 7), dtype=np.int64))
    path = save_model(Model(table, TrainConfig()), tmp_path / "good.npz", force=True)
    if not arrays:
        return path
    with np.load(path) as archive:
        members = {name: archive[name] for name in archive.files}
    members.update(arrays)
    bad = tmp_path / "bad.npz"
    np.savez(bad, **members)
    return bad


def test_a_member_claiming_a_huge_shape_is_refused_without_allocating(tmp_path: Path) -> None:
    good = _model_file(tmp_path)
    bad = tmp_path / "huge.npz"
    with zipfile.ZipFile(good) as src, zipfile.ZipFile(bad, "w") as dst:
        for info in src.infolist():
            data = src.read(info)
            if info.filename == "q_values.npy":
                data = _member((10**9, 7), b"\x00" * 64)
            dst.writestr(info.filename, data)
    tracemalloc.start()
    try:
        with pytest.raises(ModelFileError, match=r"claims shape \(1000000000, 7\)"):
            load_model(bad)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 16 * 2**20


@pytest.mark.parametrize(
    ("arrays", "words"),
    [
        ({"q_values": np.full((3, 7), np.nan)}, "finite"),
        ({"q_values": np.full((3, 7), np.inf)}, "finite"),
        ({"q_keys": np.array([3, 3, 40], dtype=np.int64)}, "same state key twice"),
        ({"q_keys": np.array([-1, 3, 40], dtype=np.int64)}, "outside the paper encoder's range"),
        ({"q_keys": np.array([3, 17, 1 << 40], dtype=np.int64)}, "outside the paper encoder's range"),
        ({"q_visits": -np.ones((3, 7), dtype=np.int64)}, "visit counts"),
    ],
)
def test_models_that_would_plan_wrongly_are_refused(tmp_path: Path, arrays, words: str) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(ModelFileError, match=words):
        load_model(_model_file(tmp_path, **arrays))
    assert load_model(_model_file(tmp_path)).table is not None


def test_a_full_encoder_model_is_refused_on_a_map_of_another_size() -> None:
    table = QTable.from_arrays(np.array([1], dtype=np.int64), np.zeros((1, 7)), np.ones((1, 7), np.int64))
    model = Model(
        table,
        TrainConfig(state=StateConfig(encoder="full")),
        {"maps": [{"name": "a", "width": 5, "height": 3}]},
    )
    check_model_fits(model, Grid(np.ones((3, 5), dtype=bool)))
    with pytest.raises(ModelFileError, match=r"5x3 map.*4x4"):
        check_model_fits(model, Grid(np.ones((4, 4), dtype=bool), name="other"))
    paper = Model(table, TrainConfig(), {"maps": [{"width": 5, "height": 3}]})
    check_model_fits(paper, Grid(np.ones((4, 4), dtype=bool)))  # paper keys are map-free


# -- counts against stated maxima --------------------------------------------------------------


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["--seed", "-1"], ["--seed", "-1", "at least 0"]),
        (["--seed", str(2**70)], ["--seed", "limit"]),
        (["--seed", "nan"], ["--seed", "not an integer"]),
        (["--seed", ""], ["--seed", "not an integer"]),
        (["--pairs", "10000000000"], ["--pairs", str(MAX_PAIRS)]),
        (["--pairs", "0"], ["--pairs", "at least 1"]),
        (["--pairs", "inf"], ["--pairs"]),
        (["--limit", "5"], ["--limit", "--scen"]),
        (["--planners", "astar", "astar"], ["--planners", "astar", "more than once"]),
        (["--spacing", "99999999999"], ["--spacing", "limit"]),
    ],
)
def test_evaluate_refuses_hostile_counts(refused, tmp_path: Path, argv, words) -> None:  # type: ignore[no-untyped-def]
    refused(["evaluate", "--model", tmp_path / "none.npz", "--map", "builtin:arena", *argv], *words)


def test_scen_limit_is_bounded(refused) -> None:  # type: ignore[no-untyped-def]
    refused(["scen", "builtin:room-32-32-4", "--limit", "99999999999"], "--limit", "limit")


def test_scen_line_count_is_bounded(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(qnav.world.movingai, "MAX_SCEN_LINES", 2)
    line = "0\tm.map\t4\t4\t0\t0\t1\t1\t1.4\n"
    assert len(parse_scen("version 1\n" + line * 2)) == 2
    with pytest.raises(ScenarioError, match="limit of 2"):
        parse_scen("version 1\n" + line * 3)


def test_suite_pairs_are_bounded() -> None:
    text = (
        'name = "t"\nseeds = [0]\nplanners = ["astar"]\n[[regimes]]\nname = "r"\n'
        '[[maps]]\nmap = "builtin:arena"\npairs = 10000000000\n'
    )
    with pytest.raises(QnavError, match=f"pairs must be in 1..{MAX_PAIRS}"):
        parse_suite(text)


def test_a_map_beyond_free_memory_is_refused_before_allocating(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(qnav.world.grid, "available_memory", lambda: 1 << 20)
    with pytest.raises(MapFormatError, match=r"needs about .* MiB .* free"):
        check_size(1000, 1000, "big.map")
    check_size(10, 10, "small.map")


# -- one line, never a traceback -------------------------------------------------------------


def test_a_memory_error_anywhere_is_one_line(monkeypatch: pytest.MonkeyPatch, capsys) -> None:  # type: ignore[no-untyped-def]
    def boom(args):  # type: ignore[no-untyped-def]
        raise MemoryError("Unable to allocate 6.5 TiB")

    monkeypatch.setattr(qnav.cli.maps, "run", boom)
    code = main(["maps"])
    err = capsys.readouterr().err
    assert code == 2 and len(err.splitlines()) == 1 and err.startswith("qnav: out of memory")


@pytest.mark.parametrize("argv", [["maps"], ["maps", "--json"], ["--help"]])
def test_a_closed_pipe_ends_quietly(argv: list[str]) -> None:
    read_end, write_end = os.pipe()
    os.close(read_end)
    env = {**os.environ, "PYTHONPATH": str(Path(qnav.cli.maps.__file__).parents[2])}
    try:
        done = subprocess.run(
            [sys.executable, "-m", "qnav", *argv],
            stdout=write_end,
            stderr=subprocess.PIPE,
            env=env,
            timeout=60,
        )
    finally:
        os.close(write_end)
    assert b"Traceback" not in done.stderr and done.stderr == b"", done.stderr
    assert done.returncode in (0, 141)


def test_directories_and_empty_names_are_one_line(refused, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    refused(["show", str(tmp_path), "--out", tmp_path / "x.png"], "folder")
    refused(
        [
            "plan",
            "--map",
            "builtin:empty-16-16",
            "--model",
            str(tmp_path),
            "--planner",
            "qlearning",
            "--start",
            "1,1",
            "--goal",
            "2,2",
        ],
        "folder",
    )
    refused(["scen", str(tmp_path)], "folder")
    refused(["evaluate", "--model", "m.npz", "--map", "builtin:arena", "--seed", "½"], "--seed")


def test_metadata_json_is_not_required_to_be_sane(tmp_path: Path) -> None:
    path = _model_file(tmp_path, metadata=np.array(json.dumps([1, 2])))
    with pytest.raises(ModelFileError):
        load_model(path)


def test_random_pairs_bound_count_and_seed_in_the_library_too() -> None:
    from qnav.evaluate.compare import random_pairs
    from qnav.world.builtin import load_builtin

    grid = load_builtin("builtin:empty-16-16")
    with pytest.raises(QnavError, match=f"limit of {MAX_PAIRS}"):
        random_pairs(grid, MAX_PAIRS + 1)
    with pytest.raises(QnavError, match="--seed"):
        random_pairs(grid, 3, seed=-1)


@pytest.mark.parametrize(
    "argv",
    [
        ["scen", ""],
        ["evaluate", "--model", "m.npz", "--map", "builtin:arena", "--scen", ""],
        ["plan", "--model", "", "--map", "builtin:arena"],
    ],
)
def test_empty_file_names_are_refused_not_read_as_the_current_folder(refused, argv) -> None:  # type: ignore[no-untyped-def]
    refused(argv, "file name is empty")


@pytest.mark.parametrize("bad", ["nan", "shape0d"])
def test_network_weights_are_validated(tmp_path: Path, bad: str) -> None:
    good = _model_file(tmp_path)
    with np.load(good) as archive:
        members = {name: archive[name] for name in archive.files}
    meta = json.loads(str(members["metadata"]))
    meta["network_rule"] = "paper"
    members["metadata"] = np.array(json.dumps(meta))
    hidden = 4
    members.update(
        net_w1=np.zeros((hidden, 28)),
        net_b1=np.zeros(hidden),
        net_w2=np.zeros((7, hidden)),
        net_b2=np.zeros(7),
    )
    np.savez(tmp_path / "net.npz", **members)
    assert load_model(tmp_path / "net.npz").network is not None
    members["net_w2"] = np.full((7, hidden), np.nan) if bad == "nan" else np.array(1.0)
    np.savez(tmp_path / "net.npz", **members)
    with pytest.raises(ModelFileError, match="network weights"):
        load_model(tmp_path / "net.npz")


@pytest.mark.parametrize("text", ["a = " + "[" * 100_000 + "]" * 100_000 + "\n", "x = [\n" * 50_000])
def test_toml_nested_too_deeply_is_one_error(tmp_path: Path, text: str, refused) -> None:  # type: ignore[no-untyped-def]
    from qnav.bench.suite.schema import load_suite
    from qnav.learn.config import load_run_config

    path = tmp_path / "deep.toml"
    path.write_text(text)
    for reader in (load_run_config, load_suite):
        with pytest.raises(QnavError, match="not valid TOML"):
            reader(str(path))
