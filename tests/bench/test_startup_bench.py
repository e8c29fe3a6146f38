"""``qnav bench startup``: each command timed in a fresh interpreter against the peer."""

from __future__ import annotations

import json

import pytest

from qnav.bench.startup import bench_startup
from qnav.cli.main import main
from qnav.errors import QnavError


def test_ratios_are_each_commands_fastest_round_over_the_peers() -> None:
    rounds: list[int] = []
    peer, times = bench_startup([("--help",), ("maps", "--json")], rounds=2, progress=rounds.append)
    assert rounds == [1, 2]
    assert [t.command for t in times] == ["qnav --help", "qnav maps --json"]
    assert peer > 0
    for t in times:
        assert t.seconds > 0 and t.ratio == pytest.approx(t.seconds / peer)


def test_a_failing_command_is_not_timed_as_if_it_answered() -> None:
    with pytest.raises(QnavError, match=r"^bench startup: qnav nosuch exited 2: .*invalid choice"):
        bench_startup([("nosuch",)], rounds=1)


def test_the_cli_prints_json_and_refuses_zero_rounds(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "startup", "--rounds", "0"]) == 2
    assert "--rounds: 0 must be at least 1" in capsys.readouterr().err
    assert main(["bench", "startup", "--rounds", "1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["peer"] == "python -c 'import numpy'" and out["peer_seconds"] > 0
    assert {row["command"] for row in out["commands"]} >= {"qnav --help", "qnav maps", "qnav plan --help"}
