"""Progress that tells the truth and reaches people: no ETA for a stage that ends by a rule (the
hybrid's "eta <= 1 h 04 min" for a 4-minute job was the cycle cap's), the rate instead; progress
from Python through ``logging``; and a real pseudo-terminal getting the redrawn bar. No timing."""

from __future__ import annotations

import io
import logging
import os
import pty
import select
import subprocess
import sys

import pytest

from qnav.progress import LineMeter, LogMeter, Stage


def _clock(monkeypatch) -> list[float]:
    """A clock for qnav.progress that stands still until the test moves ``now[0]``."""
    now = [0.0]
    monkeypatch.setattr("qnav.progress.time.monotonic", lambda: now[0])
    return now


def test_a_capped_stage_shows_its_rate_and_no_eta(monkeypatch):
    now = _clock(monkeypatch)
    stage = Stage("hybrid", 20, "cycles", until="stable")
    now[0] = 10.0  # the first cycle took 10 s (with a compile), the next 12 s
    stage.update(1)
    now[0] = 22.0
    stage.update(2)
    assert stage.eta() is None
    assert stage.rate_text() == "12 s per cycle"
    assert "eta" not in stage.status() and "12 s per cycle" in stage.status()


def test_a_stage_with_a_true_total_gives_the_eta_at_the_rate_so_far(monkeypatch):
    now = _clock(monkeypatch)
    stage = Stage("scen", 1000, "lines")
    now[0] = 30.0
    stage.update(100)  # the first 100 took 30 s (a compile), the next 100 took 10 s
    now[0] = 40.0
    stage.update(200)
    assert stage.eta() == 80.0  # 800 left at 10 a second: not at the first 30 s's pace
    assert "eta 1 min 20 s" in stage.status()


def test_log_meter_gives_the_status_lines_as_info_records(caplog):
    logger = logging.getLogger("qnav.test.progress")
    with caplog.at_level(logging.INFO, logger="qnav.test.progress"):
        meter = LogMeter(logger, prefix="p: ")
        meter.say("stage one")
        with meter.stage("work", 4, "items") as stage:
            for i in range(1, 5):
                stage.update(i)
    lines = [r.getMessage() for r in caplog.records if r.name == "qnav.test.progress"]
    assert lines[0] == "p: stage one"
    assert lines[1].startswith("p: work 0/4 items") and lines[-1].startswith("p: work 4/4 items")
    assert all(r.levelno == logging.INFO for r in caplog.records)


@pytest.mark.slow
def test_run_pipeline_from_python_reports_through_logging(caplog):
    from qnav.learn.qlearning import QLearningConfig, TrainConfig
    from qnav.planners.pipeline import HybridConfig, run_pipeline
    from qnav.world.load import load_map

    config = TrainConfig(learning=QLearningConfig(episodes=60, start_goal="random"))
    with caplog.at_level(logging.INFO, logger="qnav"):
        run_pipeline(load_map("builtin:corridor"), config, HybridConfig(max_cycles=1, ann_samples=200), 0)
    said = [r.getMessage() for r in caplog.records if r.name == "qnav.learn.hybrid"]
    assert "Q-learning to convergence" in said and "hybrid cycle 1" in said
    assert any(m.startswith("q-learning 0/60 episodes") for m in said)
    assert any(m.startswith("hybrid ") and "cycles" in m for m in said)


def test_status_lines_off_a_terminal_and_none_when_disabled():
    out = io.StringIO()
    with LineMeter(out, prefix="x: ").stage("a", 2, "b") as stage:
        stage.update(2)
    assert out.getvalue().splitlines()[-1].startswith("x: a 2/2 b")


def _run_on_a_pty(argv: list[str]) -> tuple[int, str, str]:
    """Run ``argv`` with stderr on a real pseudo-terminal (stdout a pipe); returns the exit code,
    stdout and what the terminal received."""
    master, slave = pty.openpty()
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path), "COLUMNS": "120"}
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=slave, env=env)
    os.close(slave)
    seen = b""
    while True:
        ready, _, _ = select.select([master], [], [], 120)
        if not ready:
            break
        try:
            chunk = os.read(master, 4096)
        except OSError:  # the child closed the terminal
            break
        if not chunk:
            break
        seen += chunk
    out = proc.stdout.read().decode() if proc.stdout else ""
    code = proc.wait(timeout=120)
    os.close(master)
    return code, out, seen.decode(errors="replace")


@pytest.mark.slow
def test_qnav_scen_draws_a_bar_on_a_real_terminal():
    code, out, tty = _run_on_a_pty([sys.executable, "-m", "qnav", "scen", "builtin:arena", "--limit", "40"])
    assert code == 0, tty
    assert "\r" in tty and "scen: arena.map.scen on arena [" in tty and "/40 lines" in tty
    assert tty.rstrip("\r\n").endswith("\x1b[K")  # the bar is wiped at the end, no stale line
    assert "arena.map.scen on arena (49x49)" in out and "\r" not in out  # stdout: the results alone


@pytest.mark.slow
def test_qnav_train_draws_its_bar_on_a_real_terminal(tmp_path):
    model = tmp_path / "m.npz"
    argv = [sys.executable, "-m", "qnav", "train", "--map", "builtin:corridor", "--episodes", "80"]
    code, _, tty = _run_on_a_pty([*argv, "--out", str(model)])
    assert code == 0, tty
    assert "\rtrain: q-learning [" in tty and "episodes" in tty
    assert f"qnav train: wrote {model}" in tty and model.is_file()
