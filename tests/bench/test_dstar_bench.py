"""``qnav bench dstar``: every contender drives the same pairs; ratios are to dstar-lite's times in
the same run; the pure-Python peer is skipped on large maps and says why."""

from __future__ import annotations

import json
import math
import sys

import pytest

import qnav.bench.dstar
from qnav.bench.dstar import bench_map, format_dstar
from qnav.cli.main import main


@pytest.mark.slow
def test_the_contenders_drive_the_same_pairs_and_ratios_are_to_dstar_lite():
    result = bench_map("room-32-32-4", pairs=3, seed=1, rounds=1)
    by_name = {c.name: c for c in result.contenders}
    assert list(by_name) == ["dstar-lite", "astar-scratch", "pmp-dstar-lite"]
    ours = by_name["dstar-lite"]
    assert ours.ratio_plan_median == ours.ratio_drive_mean == 1.0 and ours.same_length == 3
    for c in result.contenders:
        assert c.pairs == c.successes == 3  # every joined goal reached
        assert c.length_ratio_median >= 1.0 and c.plan_median_ms <= c.drive_median_ms
        assert math.isclose(c.ratio_plan_median, c.plan_median_ms / ours.plan_median_ms)
    table = format_dstar([result])
    assert "pmp-dstar-lite" in table and "x D* Lite" in table
    # The peer opens a pyplot figure when made; the bench leaves none open behind it.
    assert "matplotlib.pyplot" in sys.modules and sys.modules["matplotlib.pyplot"].get_fignums() == []


def test_the_peer_is_skipped_on_a_large_map_with_the_reason(capsys, monkeypatch):
    monkeypatch.setattr(qnav.bench.dstar, "PEER_MAX_CELLS", 1000)  # room-32-32-4 has 1024 cells
    assert main(["bench", "dstar", "--maps", "room-32-32-4", "--pairs", "1", "--rounds", "1", "--json"]) == 0
    (entry,) = json.loads(capsys.readouterr().out)
    assert [c["name"] for c in entry["contenders"]] == ["dstar-lite", "astar-scratch", "pmp-dstar-lite"]
    peer = entry["contenders"][-1]
    assert entry["size"] == "32x32" and peer["pairs"] == 0 and peer["plan_median_ms"] is None
    assert "more than 1000 cells" in peer["note"]
    assert entry["contenders"][0]["successes"] == entry["contenders"][1]["successes"] == 1
