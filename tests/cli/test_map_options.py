"""The map on the command line: ``show --map`` as its help says, and loader flags refused where
the map's format does not read them (they used to be ignored silently)."""

from __future__ import annotations

from qnav.world.builtin import data_path

from .cli_helpers import PNG_SIGNATURE, copy_data


def test_show_takes_the_map_as_an_option_too(tmp_path, qnav):
    out = tmp_path / "arena.png"
    run = qnav("show", "--map", "builtin:arena", "--out", out)
    assert run.code == 0, run.err
    assert out.read_bytes()[:8] == PNG_SIGNATURE and "arena: 49x49" in run.out


def test_show_refuses_the_map_given_twice(tmp_path, refused):
    refused(["show", "builtin:arena", "--map", "builtin:empty-16-16", "--out", tmp_path / "x.png"], "once")
    refused(["show", "--out", tmp_path / "x.png"], "MAP")
    assert not (tmp_path / "x.png").exists()


def test_a_loader_flag_for_another_format_is_refused_naming_it(tmp_path, refused):
    arena = copy_data("movingai/arena.map", tmp_path)
    refused(["show", arena, "--negate", "--out", tmp_path / "a.png"], "--negate", "movingai")
    refused(["show", "builtin:arena", "--unknown-free", "--out", tmp_path / "a.png"], "--unknown-free")
    depot = ["show", "builtin:depot", "--threshold", "0.4", "--out", tmp_path / "d.png"]
    refused(depot, "--threshold", "ros")
    refused(["plan", "--map", "builtin:paper-20x20", "--swamp", "blocked", "--start", "1,1", "--goal", "2,2"],
            "--swamp", "ascii")  # fmt: skip
    assert not list(tmp_path.glob("*.png"))


def test_a_loader_flag_its_format_reads_still_acts(tmp_path, qnav):
    pgm = data_path("ros/TenByTen.pgm")
    plain = qnav("show", pgm, "--out", tmp_path / "p.png")
    negated = qnav("show", pgm, "--negate", "--out", tmp_path / "n.png")
    assert plain.code == negated.code == 0, plain.err + negated.err
    free = [int(r.out.split(",")[1].split()[0]) for r in (plain, negated)]
    assert free[0] != free[1]  # the image flag changed which cells are free
    tb3 = qnav("show", "builtin:turtlebot3-world", "--unknown-free", "--out", tmp_path / "t.png")
    assert tb3.code == 0, tb3.err
