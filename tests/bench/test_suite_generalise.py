"""The generalise suite's parts: regimes that load a trained model, generated test maps, and the
tables with intervals and targets (qnav.report.generalise)."""

from __future__ import annotations

import pytest

from qnav.bench.suite import load_suite, parse_suite, run_suite
from qnav.bench.suite.rows import read_rows
from qnav.errors import ArgumentError
from qnav.report.generalise import Figure, beats, draw_kinds, figure, map_kind, tables
from qnav.world.generators.registry import generate

SUITE = """
name = "g"
seeds = [0, 1]
planners = ["hybrid", "global-local", "rule", "astar"]
report = "generalise"
[[regimes]]
name = "general"
kind = "model"
model = "builtin:general"
[[maps]]
map = "builtin:four-rooms"
pairs = 6
[[maps]]
generate = "rooms:24x24"
pairs = 6
"""


def test_the_shipped_generalise_suite_parses_with_its_model_and_generated_maps() -> None:
    suite = load_suite("generalise")
    assert suite.report == "generalise"
    assert [r.kind for r in suite.regimes] == ["model"] and suite.regimes[0].model == "builtin:general"
    kinds = {m.generate.split(":")[0] for m in suite.maps if m.generate}
    assert kinds == {"random", "rooms", "maze", "corridors", "hall"}
    assert {"rule", "global-local", "hybrid"} <= set(suite.planners)


@pytest.mark.parametrize(
    ("text", "fault"),
    [
        ("[[regimes]]\nname = 'a'\nkind = 'model'\n[[maps]]\nmap = 'builtin:arena'", "model = "),
        ("[[regimes]]\nname = 'a'\nmodel = 'x.npz'\n[[maps]]\nmap = 'builtin:arena'", "model = "),
        ("[[maps]]\ngenerate = 'rooms:24x24'\nmap = 'builtin:arena'", "exactly one"),
        ("[[maps]]\ngenerate = 'towers:24x24'", "towers"),
        ("report = 'other'\n[[maps]]\nmap = 'builtin:arena'", "report"),
    ],
)
def test_bad_generalise_entries(text: str, fault: str) -> None:
    with pytest.raises(ArgumentError, match=fault):
        parse_suite(text, "bad.toml")


def test_a_model_regime_runs_on_generated_maps_and_writes_its_tables(tmp_path) -> None:
    run = run_suite(parse_suite(SUITE, "g.toml"), tmp_path / "out", backend="serial")
    assert not run.failed
    rows = read_rows(tmp_path / "out" / "results.csv")
    maps = {r["map"] for r in rows}
    assert maps == {"four-rooms", "rooms-24x24"}
    # each seed draws its own rooms map: the A* lengths of seed 0 and 1 differ
    by_seed = {
        s: [r["astar_length"] for r in rows if r["map"] == "rooms-24x24" and r["seed"] == s] for s in (0, 1)
    }
    assert by_seed[0] and by_seed[0] != by_seed[1]
    assert generate("rooms", 24, 24, 17).width == 24
    text = tables(rows)
    assert "| four-rooms | rooms |" in text and "hybrid against the rule" in text
    assert "global-local" in text.splitlines()[2]
    png = draw_kinds(rows, tmp_path / "kinds.png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000


def _fig(rate, lo, hi, ratio, rlo, rhi) -> Figure:
    return Figure(100, rate, lo, hi, ratio, rlo, rhi, 0)


def test_beats_needs_the_margin_and_separated_intervals() -> None:
    rule = _fig(0.5, 0.4, 0.6, 1.6, 1.5, 1.7)
    assert beats(_fig(0.75, 0.66, 0.83, 1.6, 1.5, 1.7), rule) == "yes"  # +25 points, apart
    assert beats(_fig(0.65, 0.55, 0.74, 1.6, 1.5, 1.7), rule) == "open"  # +15, intervals overlap
    assert beats(_fig(0.5, 0.4, 0.6, 1.3, 1.25, 1.35), rule) == "yes"  # 0.3 shorter, apart
    assert beats(_fig(0.58, 0.61, 0.7, 1.6, 1.5, 1.7), rule) == "below the margin"  # +8, apart
    assert beats(_fig(0.2, 0.12, 0.3, 1.6, 1.5, 1.7), rule) == "no"  # worse, apart


def test_figure_pools_plans_with_wilson_and_bootstrap_intervals() -> None:
    rows = [{"success": 1, "length_ratio": 1 + i / 100, "collisions": 0} for i in range(40)]
    rows += [{"success": 0, "length_ratio": None, "collisions": 0} for _ in range(10)]
    f = figure(rows)
    assert f.plans == 50 and f.rate == 0.8 and f.lo < 0.8 < f.hi
    assert f.ratio == pytest.approx(1.195) and f.ratio_lo <= f.ratio <= f.ratio_hi
    assert map_kind("maze-64x64") == "maze" and map_kind("depot") == "ros" and map_kind("x") == "other"
