"""The paper's learner: state encoding, SCP, reward, tabular Q-learning (and later the network)."""

from __future__ import annotations

from qnav.learn.qlearning import QLearningConfig, TrainConfig, TrainResult, train
from qnav.learn.reward import RewardConfig
from qnav.learn.state import Encoder, StateConfig, describe, features
from qnav.learn.table import QTable

__all__ = [
    "Encoder",
    "QLearningConfig",
    "QTable",
    "RewardConfig",
    "StateConfig",
    "TrainConfig",
    "TrainResult",
    "describe",
    "features",
    "train",
]
