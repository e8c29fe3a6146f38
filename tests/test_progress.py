"""Progress meters (status lines, the terminal bar), the log set-up, and the library's long stages
reporting their own counts: Q-learning episodes, network epochs, hybrid cycles. No timing."""

from __future__ import annotations

import io
import logging
import re
import subprocess
import sys

import numpy as np
import pytest

from qnav.learn.hybrid_config import HybridConfig
from qnav.learn.network import NetworkConfig, fit
from qnav.learn.qlearning import QLearningConfig, TrainConfig, train
from qnav.planners.pipeline import run_pipeline
from qnav.progress import (
    BarMeter,
    LineMeter,
    Meter,
    ProgressHandler,
    Stage,
    format_seconds,
    log_level,
    meter_for,
)
from qnav.world.load import load_map

COUNT = re.compile(r" (\d+)/(\d+) ")


class Terminal(io.StringIO):
    """A stream that says it is a terminal."""

    def isatty(self) -> bool:
        return True


def counts(text: str) -> list[tuple[int, int]]:
    return [(int(m[1]), int(m[2])) for m in (COUNT.search(line) for line in text.splitlines()) if m]


def test_status_lines_start_step_by_a_tenth_and_end_at_the_total():
    out = io.StringIO()
    meter = meter_for(out, prefix="t: ")
    assert isinstance(meter, LineMeter)
    stage = meter.stage("work", 50, "items")
    for i in range(1, 51):
        stage.update(i)
    stage.close()
    lines = out.getvalue().splitlines()
    assert lines[0].startswith("t: work 0/50 items")
    assert lines[-1].startswith("t: work 50/50 items") and lines[-1].endswith("done")
    seen = counts(out.getvalue())
    assert [d for d, _ in seen] == sorted(d for d, _ in seen) and seen[-1] == (50, 50)
    # every tenth of the total, not every update (no time passes here that could add lines)
    assert 6 <= len(lines) <= 12
    assert all("eta " in line for line in lines[1:-1])


def test_a_stage_ended_by_a_rule_says_its_total_is_a_cap_and_how_it_ended():
    out = io.StringIO()
    stage = LineMeter(out).stage("q-learning", 100, "episodes", until="converged")
    stage.update(30, "812 states")
    stage.close()
    first, middle, last = out.getvalue().splitlines()
    assert "0/100 episodes (cap; until converged)" in first
    assert "30/100 episodes (cap; until converged)" in middle and "812 states" in middle
    # when the rule ends it is unknown: no ETA (the time to the cap would be hours off), the rate
    assert "eta" not in middle and re.search(r", [\d,]+ episodes/s,", middle), middle
    assert "30/100 episodes" in last and last.endswith("converged") and "cap" not in last


def test_a_terminal_gets_one_line_redrawn_in_place_and_wiped_at_the_end():
    out = Terminal()
    meter = meter_for(out)
    assert isinstance(meter, BarMeter)
    with meter.stage("fit", 10, "epochs") as stage:
        stage.update(5)
    text = out.getvalue()
    assert "\n" not in text and text.startswith("\r")
    assert "fit [" in text and "0/10 epochs" in text
    assert text.endswith("\r\x1b[K")


def test_a_log_record_wipes_the_bar_first():
    out = Terminal()
    handler = ProgressHandler(out)
    record = logging.LogRecord("qnav.x", logging.WARNING, __file__, 1, "careful", None, None)
    stage = BarMeter(out).stage("fit", 10, "epochs")
    before = len(out.getvalue())
    handler.emit(record)
    assert out.getvalue()[before:] == "\r\x1b[Kcareful\n"
    stage.close()


def test_no_meter_and_the_base_meter_print_nothing():
    out = io.StringIO()
    for meter in (meter_for(out, enabled=False), Meter()):
        with meter.stage("x", 3, "jobs") as stage:
            stage.advance()
            stage.advance()
        meter.say("news")
        assert stage.done == 2 and stage.closed
    assert out.getvalue() == ""


def test_seconds_read_as_people_say_them():
    assert [format_seconds(s) for s in (0.4, 12, 65, 3599, 7620)] == [
        "0 s",
        "12 s",
        "1 min 05 s",
        "59 min 59 s",
        "2 h 07 min",
    ]


def test_verbosity_levels():
    assert log_level(0, False) == logging.WARNING
    assert log_level(1, False) == logging.INFO
    assert log_level(2, False) == logging.DEBUG == log_level(5, False)
    assert log_level(2, True) == logging.WARNING


def test_importing_qnav_adds_no_handler_beyond_a_null_handler():
    code = (
        "import logging, qnav, qnav.learn.hybrid, qnav.bench.suite, qnav.progress, qnav.cli.main\n"
        "print([type(h).__name__ for h in logging.getLogger('qnav').handlers])\n"
        "print(len(logging.getLogger().handlers))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split("\n")[:2] == ["['NullHandler']", "0"]


class Recording(Meter):
    """A meter that keeps its stages, to read their counts afterwards."""

    def __init__(self) -> None:
        super().__init__()
        self.stages: list[Stage] = []

    def stage(self, label: str, total: int | None, unit: str, *, until: str = "", note: str = "") -> Stage:
        s = super().stage(label, total, unit, until=until, note=note)
        self.stages.append(s)
        return s


def test_network_fitting_counts_its_epochs_and_learns_the_same_with_or_without():
    rng = np.random.default_rng(3)
    x, y = rng.random((120, 28)), rng.integers(0, 6, 120)
    cfg = NetworkConfig(epochs=40, patience=1000)
    seen: list[int] = []
    with_progress = fit(x, y, cfg, seed=1, progress=seen.append)
    without = fit(x, y, cfg, seed=1)
    assert seen == list(range(1, 41))
    assert np.array_equal(with_progress.w1, without.w1) and np.array_equal(with_progress.w2, without.w2)


def test_q_learning_counts_reach_the_episodes_run_and_learn_the_same():
    grid = load_map("builtin:corridor")
    config = TrainConfig(learning=QLearningConfig(episodes=120, start_goal="random", stop_rule="dq"))
    seen: list[int] = []
    a = train(grid, config, seed=4, progress=lambda done, _recent: seen.append(done))
    b = train(grid, config, seed=4)
    assert seen and seen == sorted(seen) and seen[-1] == a.episodes
    assert np.array_equal(a.table.export()[1], b.table.export()[1])


@pytest.fixture(scope="module")
def pipeline_stages() -> tuple[list[Stage], object]:
    meter = Recording()
    config = TrainConfig(learning=QLearningConfig(episodes=300, start_goal="random"))
    hybrid = HybridConfig(max_cycles=2, ann_samples=200, network=NetworkConfig(epochs=60))
    result = run_pipeline(load_map("builtin:corridor"), config, hybrid, 0, meter=meter)
    return meter.stages, result


def test_each_pipeline_stage_counts_its_own_unit(pipeline_stages):
    stages, result = pipeline_stages
    assert [(s.label, s.unit, s.total) for s in stages] == [
        ("q-learning", "episodes", 300),
        ("network (paper)", "epochs", 60),
        ("network (backprop)", "epochs", 60),
        ("ANN-only network", "epochs", 60),
        ("hybrid", "cycles", 2),
    ]
    assert all(s.closed for s in stages)
    assert stages[0].done == result.training.episodes and stages[0].until == "converged"
    assert all(0 < s.done <= 60 for s in stages[1:4])
    assert stages[4].done == len(result.cycles) and stages[4].until == "stable"
