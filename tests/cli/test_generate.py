"""``qnav generate``: the .map it writes loads back as the same map, and bad requests are one line."""

from __future__ import annotations

import json

import numpy as np
import pytest

from qnav.world.generators.registry import MAP_KINDS, generate
from qnav.world.load import load_map


@pytest.mark.parametrize("kind", sorted(MAP_KINDS))
def test_generate_writes_a_map_that_loads_back_identical(tmp_path, qnav, kind):
    out = tmp_path / f"{kind}.map"
    run = qnav("generate", kind, "--size", "40x24", "--seed", "3", "--out", out)
    assert run.code == 0 and run.err == f"qnav generate: wrote {out}\n", run.err
    assert f"{kind}-40x24-s3" in run.out and str(out) in run.out
    loaded = load_map(out)
    assert loaded.shape == (24, 40)
    assert np.array_equal(loaded.free, generate(kind, 40, 24, 3).free)


def test_spec_and_params_give_the_named_map_and_json(tmp_path, qnav):
    out = tmp_path / "m.map"
    run = qnav(
        "generate", "maze:48x40:corridor=2", "--param", "loops=0.2", "--seed", "1", "--out", out, "--json"
    )
    assert run.code == 0, run.err
    info = json.loads(run.out)
    assert info["name"] == "maze-48x40-corridor2-loops0.2-s1" and info["out"] == str(out)
    expected = generate("maze", 48, 40, 1, corridor=2, loops=0.2)
    assert info["free"] == expected.free_count
    assert np.array_equal(load_map(out).free, expected.free)


def test_default_out_is_the_maps_name(tmp_path, qnav, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert qnav("generate", "hall", "--size", "20x20").code == 0
    assert (tmp_path / "hall-20x20-s0.map").is_file()


def test_an_existing_file_is_kept_without_force(tmp_path, qnav, refused):
    out = tmp_path / "r.map"
    out.write_text("keep me")
    refused(["generate", "rooms", "--size", "32x32", "--out", out], "--out", "exists", "--force")
    assert out.read_text() == "keep me"
    assert qnav("generate", "rooms", "--size", "32x32", "--out", out, "--force").code == 0
    assert load_map(out).shape == (32, 32)


def test_list_names_every_kind(qnav):
    run = qnav("generate", "--list")
    assert run.code == 0
    for kind in MAP_KINDS.values():
        assert kind.name in run.out and kind.description in run.out
    assert "corridor=auto" in run.out


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["generate", "castle", "--size", "32x32"], ["castle", "random, rooms, maze, corridors, hall"]),
        (["generate", "rooms"], ["--size"]),
        (["generate"], ["KIND", "--list"]),
        (["generate", "rooms", "--size", "32"], ["--size", "WIDTHxHEIGHT"]),
        (["generate", "rooms", "--size", "8x8"], ["rooms", "8x8", "too small"]),
        (["generate", "rooms:32x32", "--size", "32x32"], ["--size", "rooms:32x32"]),
        (["generate", "maze", "--size", "32x32", "--param", "corridor=7"], ["--param", "corridor", "1..4"]),
        (["generate", "maze", "--size", "32x32", "--param", "corridor"], ["--param", "NAME=VALUE"]),
        (["generate", "maze", "--size", "32x32", "--param", "walls=2"], ["walls", "corridor, loops"]),
        (["generate", "maze:32x32:corridor=2", "--param", "corridor=1"], ["corridor", "twice"]),
        (["generate", "hall", "--size", "32x32", "--out", "x.png"], ["--out", ".map"]),
        (["generate", "hall", "--size", "32x32", "--seed", "-1"], ["--seed"]),
    ],
)
def test_bad_requests_are_one_line_refusals(refused, argv, words):
    refused(argv, *words)
