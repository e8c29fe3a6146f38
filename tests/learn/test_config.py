"""Training configurations in TOML files and plain dictionaries, checked by a schema."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import pytest
from hypothesis import given
from hypothesis import strategies as st

from qnav.errors import ArgumentError
from qnav.learn.config import (
    SECTIONS,
    RunConfig,
    config_from_dict,
    config_to_dict,
    load_config,
    load_run_config,
    run_config_from_dict,
    validate_section,
)
from qnav.learn.hybrid_config import HybridConfig
from qnav.learn.network import NetworkConfig
from qnav.learn.qlearning import QLearningConfig, TrainConfig
from qnav.learn.reward import RewardConfig
from qnav.learn.state import StateConfig


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "train.toml"
    path.write_text(text)
    return path


def test_toml_sections_and_keys(tmp_path: Path):
    path = write(
        tmp_path,
        """
[state]
encoder = "paper-heading"
distance_edges = [1.5, 3, 6, 12, 30]

[reward]
turn_cost = 0.5
shaping = "difference"
goal_bonus = 20

[learning]
episodes = 3000
epsilon = 0.25
scp = false
max_steps = 120
""",
    )
    config = load_config(path)
    assert config.state == StateConfig(encoder="paper-heading", distance_edges=(1.5, 3.0, 6.0, 12.0, 30.0))
    assert config.reward == RewardConfig(turn_cost=0.5, shaping="difference", goal_bonus=20.0)
    assert config.learning == QLearningConfig(episodes=3000, epsilon=0.25, scp=False, max_steps=120)
    assert isinstance(config.reward.goal_bonus, float)
    assert isinstance(config.state.distance_edges, tuple)


def test_sections_are_optional_and_a_base_is_kept(tmp_path: Path):
    assert load_config(write(tmp_path, "")) == TrainConfig()
    base = TrainConfig(learning=QLearningConfig(episodes=77, gamma=0.9))
    config = load_config(write(tmp_path, "[learning]\nepsilon = 0.5\n"), base=base)
    assert config.learning == QLearningConfig(episodes=77, gamma=0.9, epsilon=0.5)
    assert config.state == StateConfig() and config.reward == RewardConfig()


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("[networks]\nhidden = 3\n", ["unknown section", "networks", "known: state, reward"]),
        ("[learning]\nepisode = 3\n", ["[learning]", "unknown key", "episode"]),
        ("[reward]\nturn = 0.5\n", ["[reward]", "turn"]),
        ('[learning]\nepisodes = "many"\n', ["[learning] episodes", "integer"]),
        ("[learning]\nepisodes = 2.5\n", ["[learning] episodes", "integer"]),
        ("[learning]\nmax_steps = 2.5\n", ["[learning] max_steps", "integer"]),
        ("[learning]\nscp = 1\n", ["[learning] scp", "true or false"]),
        ("[learning]\ngamma = true\n", ["[learning] gamma", "number"]),
        ('[reward]\nturn_cost = "high"\n', ["[reward] turn_cost", "number"]),
        ("[state]\nencoder = 3\n", ["[state] encoder", "string"]),
        ('[state]\ndistance_edges = [1, "a", 3, 4, 5]\n', ["[state] distance_edges", "list of numbers"]),
        ("[state]\ndistance_edges = 3\n", ["[state] distance_edges", "list of numbers"]),
        ("learning = 3\n", ["[learning]", "table"]),
        # Right types, wrong values: the dataclasses' own checks, still naming the setting.
        ("[learning]\ngamma = 2\n", ["gamma"]),
        ('[state]\nencoder = "bogus"\n', ["bogus"]),
        ("[state]\nangle_edges = [10, 20, 30, 40, 200]\n", ["angle_edges"]),
        ("[reward]\nmove_cost = -1\n", ["move_cost"]),
        ("[learning\nepisodes = 3\n", ["not valid TOML"]),
        # [network] and [hybrid]: unknown keys, wrong types, wrong values.
        ("[network]\nlayers = 2\n", ["[network]", "unknown key", "layers"]),
        ('[network]\nhidden = "ten"\n', ["[network] hidden", "integer"]),
        ("[network]\nlearning_rate = false\n", ["[network] learning_rate", "number"]),
        ("[network]\nrule = 1\n", ["[network] rule", "string"]),
        ("[network]\nholdout = 1.5\n", ["network config", "holdout"]),
        ("[hybrid]\ncycles = 3\n", ["[hybrid]", "unknown key", "cycles"]),
        ("[hybrid]\nnetwork = 3\n", ["[hybrid]", "unknown key", "network"]),
        ("[hybrid]\nmax_cycles = 2.5\n", ["[hybrid] max_cycles", "integer"]),
        ('[hybrid]\ncycle_epsilon = "none"\n', ["[hybrid] cycle_epsilon", "number"]),
        ("[hybrid]\ncycle_epsilon = 2\n", ["hybrid config", "cycle_epsilon"]),
        ("hybrid = [1]\n", ["[hybrid]", "table"]),
    ],
)
def test_bad_files_name_the_fault(tmp_path: Path, text: str, words: list[str]):
    path = write(tmp_path, text)
    with pytest.raises(ArgumentError) as info:
        load_config(path)
    message = str(info.value)
    assert message.startswith(str(path)) and "\n" not in message
    for word in words:
        assert word in message, (word, message)


def test_missing_and_non_text_files(tmp_path: Path):
    with pytest.raises(ArgumentError, match="no such file"):
        load_config(tmp_path / "absent.toml")
    binary = tmp_path / "x.toml"
    binary.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(ArgumentError, match="not a text file"):
        load_config(binary)


def test_config_from_dict_rejects_a_non_table():
    with pytest.raises(ArgumentError, match="expected a table"):
        config_from_dict([1, 2])  # type: ignore[arg-type]


CUSTOM = TrainConfig(
    state=StateConfig(encoder="full", distance_edges=(1, 2, 4, 8, 16), angle_edges=(5, 30, 60, 120, 170)),
    reward=RewardConfig(shaping="none", w_distance=2, step_cost=0.1, collision_penalty=50),
    learning=QLearningConfig(
        episodes=10,
        gamma=0.95,
        alpha="constant",
        alpha_constant=0.5,
        max_steps=7,
        start_goal="random",
        q_init=-1,
    ),
)


@pytest.mark.parametrize("config", [TrainConfig(), CUSTOM], ids=["defaults", "custom"])
def test_dict_round_trip(config: TrainConfig):
    data = config_to_dict(config)
    assert set(data) == {"state", "reward", "learning"}
    assert config_from_dict(data) == config
    # The dictionary is plain JSON (the model files store it so).
    assert config_from_dict(json.loads(json.dumps(data))) == config


@given(
    st.sampled_from(["paper", "paper-heading", "full"]),
    st.sampled_from(["potential", "difference", "none"]),
    st.floats(0, 100),
    st.integers(1, 10**6),
    st.floats(0.01, 1),
    st.floats(0, 1),
    st.one_of(st.none(), st.integers(1, 10**5)),
    st.booleans(),
)
def test_dict_round_trip_of_any_config(encoder, shaping, turn_cost, episodes, gamma, epsilon, max_steps, scp):
    config = TrainConfig(
        state=StateConfig(encoder=encoder),
        reward=RewardConfig(shaping=shaping, turn_cost=turn_cost),
        learning=QLearningConfig(
            episodes=episodes, gamma=gamma, epsilon=epsilon, max_steps=max_steps, scp=scp
        ),
    )
    assert config_from_dict(json.loads(json.dumps(config_to_dict(config)))) == config


def test_network_and_hybrid_tables(tmp_path: Path):
    path = write(
        tmp_path,
        """
[learning]
episodes = 50

[network]
rule = "backprop"
hidden = 12
learning_rate = 1

[hybrid]
max_cycles = 4
cycle_epsilon = 0
""",
    )
    run = load_run_config(path)
    assert run.train.learning == QLearningConfig(episodes=50)
    assert run.hybrid == HybridConfig(
        network=NetworkConfig(rule="backprop", hidden=12, learning_rate=1.0), max_cycles=4
    )
    assert isinstance(run.hybrid.network.learning_rate, float) and isinstance(run.hybrid.cycle_epsilon, float)
    # The Q-learning tables alone, as before.
    assert load_config(path) == run.train


def test_absent_tables_keep_the_base():
    base = RunConfig(hybrid=HybridConfig(max_cycles=7, network=NetworkConfig(epochs=9)))
    run = run_config_from_dict({"network": {"hidden": 4}}, base=base)
    assert run.hybrid == HybridConfig(max_cycles=7, network=NetworkConfig(epochs=9, hidden=4))
    assert run_config_from_dict({}) == RunConfig()


def test_run_config_round_trip():
    run = RunConfig(
        CUSTOM, HybridConfig(network=NetworkConfig(rule="backprop", learning_rate=0.3), ann_samples=100)
    )
    data = config_to_dict(run)
    assert list(data) == list(SECTIONS)
    assert "network" not in data["hybrid"]
    assert run_config_from_dict(json.loads(json.dumps(data))) == run


def test_validate_section_converts_and_names_the_key():
    out = validate_section(StateConfig, {"distance_edges": [1, 2, 4, 8, 16]}, "f.toml: [state]")
    assert out == {"distance_edges": (1.0, 2.0, 4.0, 8.0, 16.0)}
    assert validate_section(NetworkConfig, {"learning_rate": None}, "w") == {"learning_rate": None}
    assert validate_section(NetworkConfig, {"kohonen_rate": 1}, "w")["kohonen_rate"] == 1.0
    with pytest.raises(ArgumentError, match=r"^f\.toml: \[x\] epochs must be an integer, got True$"):
        validate_section(NetworkConfig, {"epochs": True}, "f.toml: [x]")
    with pytest.raises(ArgumentError, match=r"^w has unknown key\(s\) bogus; known: rule, hidden"):
        validate_section(NetworkConfig, {"bogus": 1}, "w")
    with pytest.raises(ArgumentError, match=r"^w must be a table$"):
        validate_section(NetworkConfig, [1], "w")  # type: ignore[arg-type]


@dataclass
class Sample:
    """A table with the types the training configs do not use (yet), for the schema alone."""

    mode: Literal["a", "b"] = "a"
    sizes: tuple[int, ...] = ()


def test_validate_section_reads_literal_and_int_tuples():
    assert validate_section(Sample, {"mode": "b", "sizes": [1, 2]}, "w") == {"mode": "b", "sizes": (1, 2)}
    with pytest.raises(ArgumentError, match=r"w mode must be one of 'a', 'b', got 'c'"):
        validate_section(Sample, {"mode": "c"}, "w")
    with pytest.raises(ArgumentError, match=r"w sizes must be a list of integers"):
        validate_section(Sample, {"sizes": [1.5]}, "w")
