"""The paper's learner: state encoders, SCP, reward, tabular Q-learning, the network and the hybrid cycle."""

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
