"""The map formats' registry: what it holds, and that the readers and the CLI agree with it."""

from __future__ import annotations

import argparse
import inspect
from pathlib import Path

import numpy as np
import pytest

from qnav.cli.args import add_loader_options, loader_kwargs
from qnav.errors import ArgumentError, MapFormatError
from qnav.world.formats import (
    FORMATS,
    cli_options,
    kind_of_head,
    kind_of_suffix,
    loader_options,
    map_format,
    map_suffixes,
    read_as,
)
from qnav.world.grid import Grid
from qnav.world.load import load_map_file, sniff_kind


def test_the_registry_holds_the_five_formats_in_sniffing_order():
    assert list(FORMATS) == ["movingai", "ros", "mcap", "ascii", "image"]
    assert all(f.sniff is not None for f in FORMATS.values())  # no fallback: nothing is guessed
    assert {k for k, f in FORMATS.items() if f.writer is None} == {"image"}


def test_no_two_formats_claim_a_suffix():
    claimed = [s for f in FORMATS.values() for s in f.suffixes]
    assert len(claimed) == len(set(claimed)) == len(map_suffixes())
    assert all(s == s.lower() and s.startswith(".") for s in claimed)


@pytest.mark.parametrize("kind", list(FORMATS))
def test_registered_options_are_the_readers_keyword_options(kind: str):
    fmt = FORMATS[kind]
    reader = inspect.signature(_reader(kind))
    keywords = {p.name: p.default for p in reader.parameters.values() if p.kind is p.KEYWORD_ONLY}
    assert keywords == {o.keyword: o.default for o in fmt.options}
    assert loader_options()[kind] == set(keywords)


def _reader(kind: str):
    import importlib

    module, _, name = FORMATS[kind].reader.partition(":")
    return getattr(importlib.import_module(module), name)


@pytest.mark.parametrize(
    ("suffix", "kind"),
    [
        (".map", "movingai"),
        (".YAML", "ros"),
        (".yml", "ros"),
        (".txt", "ascii"),
        (".PNG", "image"),
        (".MCAP", "mcap"),
        (".x", None),
    ],
)
def test_suffixes_choose_a_kind(suffix: str, kind: str | None):
    assert kind_of_suffix(suffix) == kind


@pytest.mark.parametrize(
    ("head", "kind"),
    [
        (b"type octile\nheight 2", "movingai"),
        (b"\xef\xbb\xbfTYPE octile", "movingai"),
        (b"image: m.pgm\nresolution: 0.05", "ros"),
        (b"mode: trinary\nresolution: 1", "ros"),
        (b"P5\n2 2\n255\n", "image"),
        (b"\x89PNG\r\n", "image"),
        (b"\x89MCAP0\r\n\x01", "mcap"),
        (b"....\n.##.\n", "ascii"),
        (b"; a comment { with anything }\n.S.G\n", "ascii"),
        (b'{"width": 3}', None),
        (b"\x00\x01\x02 octree", None),
        (b"hello, world", None),
    ],
)
def test_sniffers_in_registry_order(head: bytes, kind: str | None):
    assert kind_of_head(head) == kind


def test_a_file_without_suffix_is_sniffed(tmp_path: Path):
    path = tmp_path / "noext"
    path.write_text("type octile\nheight 1\nwidth 2\nmap\n.@\n")
    assert sniff_kind(path) == "movingai"
    assert load_map_file(path).free.tolist() == [[True, False]]


@pytest.mark.parametrize("kind", [k for k, f in FORMATS.items() if f.writer is not None])
def test_each_writer_round_trips_through_its_reader(tmp_path: Path, kind: str):
    grid = Grid(np.array([[True, False, True], [True, True, False]]))
    target = tmp_path / f"m{FORMATS[kind].suffixes[0]}"
    FORMATS[kind].write(grid, target)
    assert np.array_equal(read_as(kind, target, {}).free, grid.free)
    assert np.array_equal(load_map_file(target).free, grid.free)


def test_unknown_kind_option_and_writer_are_one_line_errors(tmp_path: Path):
    with pytest.raises(ArgumentError, match="map kind 'svg' is not one of movingai, ros, mcap, ascii, image"):
        map_format("svg")
    with pytest.raises(ArgumentError, match="unknown map option"):
        read_as("ascii", tmp_path / "m.txt", {"bogus": 1})
    with pytest.raises(ArgumentError, match="does not write image maps"):
        FORMATS["image"].write(Grid(np.ones((2, 2), bool)), tmp_path / "m.png")


def test_cli_flags_come_from_the_registry():
    parser = argparse.ArgumentParser()
    add_loader_options(parser)
    flags = {a.option_strings[0] for a in parser._actions if a.option_strings} - {"-h"}
    assert (
        flags
        == {o.flag for o in cli_options()}
        == {
            "--swamp",
            "--water",
            "--unknown-free",
            "--map-topic",
            "--threshold",
            "--negate",
        }
    )
    defaults = loader_kwargs(parser.parse_args([]))
    every = {o.keyword: o.default for f in FORMATS.values() for o in f.options if o.flag}
    assert defaults == every
    changed = loader_kwargs(parser.parse_args(["--swamp", "blocked", "--water", "free", "--negate"]))
    assert changed["swamp_free"] is False and changed["water_free"] is True and changed["negate"] is True
    with pytest.raises(ArgumentError, match=r"^--threshold: 0.0 must be in \(0, 1\]$"):
        loader_kwargs(parser.parse_args(["--threshold", "0"]))


def test_importing_the_world_pulls_in_no_heavy_dependency():
    import subprocess
    import sys

    # Gymnasium is imported (when installed) to register qnav/GridNav-v0 by name: the
    # environment's module, numba and the rest stay out (tests/env/test_registration.py).
    code = (
        "import sys, qnav.world, qnav.world.formats, qnav.world.obstacle_schedule\n"
        "heavy = ('PIL', 'yaml', 'numba', 'matplotlib',\n"
        "         'qnav.env', 'qnav.learn', 'qnav.planners')\n"
        "print(sorted(m for m in sys.modules if m.startswith(heavy)))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_every_builtin_map_is_of_a_registered_kind_and_suffix():
    from qnav.world.builtin import BUILTINS

    for entry in BUILTINS.values():
        assert entry.kind in FORMATS
        assert kind_of_suffix(Path(entry.file).suffix) == entry.kind


@pytest.mark.parametrize(
    ("name", "content", "said"),
    [
        ("m.json", b'{"map": [[0, 1]]}\n', "no reader recognises a .json file"),
        ("tree.bt", b"# Octomap OcTree binary file\n\x00\x07", "no reader recognises a .bt file"),
        ("notes.txt", b"Shopping: eggs, milk\n", "a .txt file whose text is not an ASCII map"),
        ("noext", b"<svg></svg>", "no reader recognises its content"),
    ],
)
def test_a_file_that_is_no_map_is_an_unsupported_format_naming_the_formats(tmp_path, name, content, said):
    path = tmp_path / name
    path.write_bytes(content)
    with pytest.raises(MapFormatError) as err:
        load_map_file(path)
    text = str(err.value)
    assert text.startswith(f"{path}: unsupported map format ({said}")
    assert all(f"{kind} (" in text for kind in FORMATS) and ".yaml" in text and ".txt" in text


def test_a_txt_map_with_a_typo_past_its_head_still_names_the_character(tmp_path):
    path = tmp_path / "m.txt"
    path.write_text("....\n" * 20 + "..x.\n")
    with pytest.raises(MapFormatError, match="unknown character 'x' at x=2, y=20"):
        load_map_file(path)
