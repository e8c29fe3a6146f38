"""One library function merges a run's settings: preset over config file, single choices over
both, ``qnav train``'s stopping rule where none is named, and one-line errors naming the flag or
the file and key."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from qnav.errors import ArgumentError
from qnav.learn.network import WIDE
from qnav.learn.presets import PRESETS
from qnav.learn.settings import DEFAULT_STOP_RULE, MAX_EPISODES, TrainSettings, build_run_config


def _toml(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "run.toml"
    path.write_text(text)
    return path


def test_no_rule_named_anywhere_gives_the_command_s_rule_and_a_named_one_is_kept(tmp_path):
    assert build_run_config(TrainSettings()).train.learning.stop_rule == DEFAULT_STOP_RULE
    named = _toml(tmp_path, '[learning]\nstop_rule = "dq"\n')
    assert build_run_config(TrainSettings(config=named)).train.learning.stop_rule == "dq"
    assert build_run_config(TrainSettings(preset="general")).train.learning.stop_rule == "dq"


def test_the_preset_overrides_the_file_and_a_flag_overrides_the_preset(tmp_path):
    config = _toml(tmp_path, "[learning]\nepsilon = 0.5\nepisodes = 700\n[hybrid]\nmax_cycles = 9\n")
    run = build_run_config(TrainSettings(config=config, preset="paper"))
    assert run.train.learning.epsilon == PRESETS["paper"].learning["epsilon"]
    assert run.train.learning.episodes == 700  # the paper preset leaves the cap to the file
    assert run.hybrid.max_cycles == 9 and run.hybrid.episodes_per_cycle == 15
    flags = TrainSettings(config=config, preset="paper", episodes=40, patience=7, encoder="full")
    run = build_run_config(flags)
    assert (run.train.learning.episodes, run.train.learning.patience) == (40, 7)
    assert run.train.state.encoder == "full"


def test_cycles_and_the_wide_network_apply_to_the_pipeline_only():
    assert build_run_config(TrainSettings(cycles=5)).hybrid.max_cycles == 20  # no pipeline: ignored
    run = build_run_config(TrainSettings(hybrid=True, cycles=5, network="wide"))
    assert run.hybrid.max_cycles == 5 and run.hybrid.network == WIDE
    assert TrainSettings(preset="general").pipeline and not TrainSettings(preset="paper").pipeline


@pytest.mark.parametrize(
    ("settings", "words"),
    [
        (TrainSettings(episodes=0), "--episodes: 0 must be at least 1"),
        (TrainSettings(episodes=MAX_EPISODES + 1), "--episodes: 10000001 is more than the maximum"),
        (TrainSettings(patience=0), "--patience: 0 must be at least 1"),
        (TrainSettings(hybrid=True, cycles=0), "--cycles: 0 must be at least 1"),
        (TrainSettings(hybrid=True, cycles=10**9), "--cycles: 1000000000 is more than the maximum"),
        (TrainSettings(preset="nope"), "unknown preset 'nope'"),
    ],
)
def test_a_bad_choice_is_one_line_naming_its_flag(settings, words):
    with pytest.raises(ArgumentError) as err:
        build_run_config(settings)
    assert words in str(err.value) and "\n" not in str(err.value)


def test_a_bad_file_names_the_file_and_the_key(tmp_path):
    huge = _toml(tmp_path, f"[learning]\nepisodes = {MAX_EPISODES + 1}\n")
    with pytest.raises(ArgumentError, match=rf"^{re.escape(str(huge))}: \[learning\] episodes: .* maximum"):
        build_run_config(TrainSettings(config=huge))
    with pytest.raises(ArgumentError, match=r"\[learning\] has unknown key\(s\) epsilom"):
        build_run_config(TrainSettings(config=_toml(tmp_path, "[learning]\nepsilom = 1\n")))
    with pytest.raises(ArgumentError, match=r"missing\.toml"):
        build_run_config(TrainSettings(config=tmp_path / "missing.toml"))
