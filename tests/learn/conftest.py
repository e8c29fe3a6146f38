"""Fixtures of the learning tests."""

from __future__ import annotations

import numpy as np
import pytest

from qnav.learn.hybrid import table_dataset
from qnav.learn.network import split
from qnav.learn.qlearning import TrainConfig, train
from qnav.world.load import load_map


@pytest.fixture(scope="session")
def paper_table_data() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A converged table of the paper map (fixed start and goal, seed 0) as a network's data:
    features, labels, the fitted indices and the held-out ones (an 80/20 split, seed 0). Trained
    once per run and read-only, so no test sees another's changes."""
    result = train(load_map("builtin:paper-20x20"), TrainConfig(), seed=0)
    x, y = table_dataset(result.table, "paper")
    train_idx, held_idx = split(len(y), 0.2, seed=0)
    data = (x, y, train_idx, held_idx)
    for array in data:
        array.setflags(write=False)
    return data
