"""docs/cli.md's table of ``qnav train``'s defaults is the code's: every table and key of the
configuration ``qnav train`` starts from, with its value, and nothing else."""

from __future__ import annotations

import json

from qnav.learn.config import config_to_dict
from qnav.learn.qlearning import QLearningConfig
from qnav.learn.settings import DEFAULT_STOP_RULE, TrainSettings, build_run_config

from .doc_tables import CLI_DOC, section, table_rows


def test_the_documented_train_defaults_are_the_code_s():
    documented = {
        (t.strip("[]"), k): json.loads(v)
        for t, k, v in table_rows(section(CLI_DOC, "`qnav train`'s defaults"))
    }
    code = config_to_dict(build_run_config(TrainSettings()))
    expected = {(table, key): value for table, values in code.items() for key, value in values.items()}
    assert documented == expected


def test_only_the_stop_rule_differs_from_the_library_s_defaults():
    run = build_run_config(TrainSettings())
    assert run.train.learning.stop_rule == DEFAULT_STOP_RULE != QLearningConfig().stop_rule
    assert (
        config_to_dict(run)["learning"] | {"stop_rule": QLearningConfig().stop_rule}
        == config_to_dict(run.train.__class__())["learning"]
    )
