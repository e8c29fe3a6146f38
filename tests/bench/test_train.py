"""``qnav bench train``: the loops it times and what it prints (no speed is asserted here: the
targets live in the benchmark itself, the machines are shared)."""

from __future__ import annotations

import json

import pytest

from qnav.cli.main import main


def test_bench_train_times_every_loop_and_reports_json(capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["bench", "train", "--steps", "3000", "--env-steps", "200", "--rounds", "2"]
    argv += ["--small", "builtin:empty-room", "--large", "builtin:u-trap", "--json"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    names = [r["name"] for r in out["rates"]]
    assert names[0] == "MiniGrid-Empty-16x16-v0" and names[1] == "qnav/GridNav-v0 (Python env)"
    assert "empty-room" in names[2] and "u-trap" in names[3]
    for rate in out["rates"]:
        assert rate["steps"] > 0 and rate["seconds"] > 0 and rate["steps_per_second"] > 0
        assert rate["peak_mb"] >= 0
    assert out["rates"][1]["steps"] == 200
    # The training runs are calibrated to about the requested number of steps.
    for rate in out["rates"][2:]:
        assert 1000 <= rate["steps"] <= 12000
    assert out["process_peak_mb"] > 0


@pytest.mark.parametrize("flag", [["--rounds", "0"], ["--steps", "10"], ["--env-steps", "5"]])
def test_bench_train_refuses_bad_counts(flag: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "train", *flag]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and flag[0] in err[0]
