"""The paper's learner: state encoders, SCP, reward, tabular Q-learning, the network and the hybrid cycle."""

from __future__ import annotations

from qnav._lazy import lazy_exports

# Imported on first use: the command line reads the presets and stop rules without the learner.
_WHERE = {
    "Encoder": "state",
    "QLearningConfig": "qlearning",
    "QTable": "table",
    "RewardConfig": "reward",
    "StateConfig": "state",
    "TrainConfig": "qlearning",
    "TrainResult": "qlearning",
    "describe": "state",
    "features": "state",
    "train": "qlearning",
}
__all__ = sorted(_WHERE)
__getattr__, __dir__ = lazy_exports(__name__, _WHERE)
