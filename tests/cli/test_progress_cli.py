"""Progress and logging on the command line: status lines on a stderr that is not a terminal (the
tests' capture is not one), counts that reach their total, -q silent, -v logging, a resumed suite
counting only the jobs left, stdout untouched. No timing."""

from __future__ import annotations

import json
import logging
import re
from collections.abc import Callable
from pathlib import Path

import pytest

from .cli_helpers import Run

TRAIN = ("train", "--map", "builtin:corridor", "--episodes", "150", "--stop-rule", "dq", "--seed", "2")
COUNT = re.compile(r" (\d+)/(\d+) (\w+)")


def status_lines(err: str, prefix: str) -> list[str]:
    return [line for line in err.splitlines() if line.startswith(prefix)]


def test_train_prints_status_lines_whose_count_reaches_the_episodes_run(qnav: Callable[..., Run], tmp_path):
    run = qnav(*TRAIN, "--out", tmp_path / "m.npz")
    assert run.code == 0, run.err
    lines = status_lines(run.err, "train: q-learning ")
    # nothing else on stderr by default but the line naming the file written
    assert [*lines, f"qnav train: wrote {tmp_path / 'm.npz'}"] == run.err.splitlines()
    assert "0/150 episodes (cap; until converged)" in lines[0]
    episodes = int(re.search(r"after (\d+) episodes", run.out)[1])  # type: ignore[index]
    done, total, unit = COUNT.search(lines[-1]).groups()  # type: ignore[union-attr]
    assert (int(done), int(total), unit) == (episodes, 150, "episodes")
    assert lines[-1].endswith("episode cap reached" if episodes == 150 else "converged")
    assert "train:" not in run.out and "\r" not in run.err


def test_quiet_prints_no_progress_before_or_after_the_command(qnav: Callable[..., Run], tmp_path):
    for argv in (("-q", *TRAIN), (*TRAIN, "-q")):
        run = qnav(*argv, "--out", tmp_path / "m.npz", "--force")
        assert run.code == 0 and run.err == "", run.err
        assert "converged" in run.out or "did NOT converge" in run.out


def test_verbose_logs_info_lines_and_json_stays_clean_on_stdout(qnav: Callable[..., Run], tmp_path):
    run = qnav("-v", *TRAIN, "--out", tmp_path / "m.npz", "--json")
    assert run.code == 0, run.err
    summary = json.loads(run.out)  # stdout is the JSON alone
    info = [line for line in run.err.splitlines() if line.startswith("INFO qnav.learn.qlearning: ")]
    assert len(info) == 2 and f"after {summary['episodes']} episodes" in info[1]
    assert not status_lines(run.err, "train: ")  # --json: no progress, as before
    # The handler is the run's: after it, qnav's logger has only the library's NullHandler.
    assert [type(h) for h in logging.getLogger("qnav").handlers] == [logging.NullHandler]


def test_without_verbose_no_info_lines(qnav: Callable[..., Run], tmp_path):
    run = qnav(*TRAIN, "--out", tmp_path / "m.npz")
    assert "INFO" not in run.err


TINY_SUITE = """
name = "tiny"
seeds = [0, 1]
planners = ["qlearning", "astar"]

[[regimes]]
name = "self"
kind = "self"
episodes = 40
start_goal = "random"
cycles = 1
epochs = 5

[[maps]]
random = { size = "10x10", density = 0.1 }
pairs = 2
"""


@pytest.mark.slow
def test_a_resumed_suite_counts_only_the_jobs_left(qnav: Callable[..., Run], tmp_path: Path):
    suite, out = tmp_path / "tiny.toml", tmp_path / "out"
    suite.write_text(TINY_SUITE)
    argv = ("bench", "suite", "--suite", suite, "--out", out, "--backend", "serial")
    first = qnav(*argv)
    assert first.code == 0, first.err
    lines = status_lines(first.err, "bench: ")
    assert "done before" not in first.err
    assert COUNT.search(lines[-1]).groups() == ("2", "2", "jobs")  # type: ignore[union-attr]
    said = {line.removeprefix("qnav bench: wrote ") for line in first.err.splitlines() if "wrote" in line}
    assert {str(out / "results.csv"), str(out / "summary.json")} <= said and len(said) >= 3
    assert all(Path(p).is_file() for p in said)
    for f in (out / "jobs").glob("*__s1-*"):
        f.unlink()
    again = qnav(*argv)
    assert again.code == 0, again.err
    lines = status_lines(again.err, "bench: ")
    assert lines[0] == "bench: suite tiny: 1 done before, 1 to run"
    assert {COUNT.search(line).groups()[1] for line in lines[1:]} == {"1"}  # type: ignore[union-attr]
    assert COUNT.search(lines[-1]).groups() == ("1", "1", "jobs") and lines[-1].endswith("done")  # type: ignore[union-attr]
    assert "1 jobs run, 1 already finished" in again.out
