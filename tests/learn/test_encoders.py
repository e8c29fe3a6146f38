"""The encoder registry: one entry per encoder, the key layouts, and the network's paper key."""

from __future__ import annotations

import numpy as np
import pytest

from qnav.errors import ArgumentError
from qnav.learn.encoders import (
    ENCODERS,
    HEADING_SHIFT,
    PAPER_BITS,
    Encoder,
    Rotation,
    features,
    network_key,
    paper_key,
    write_features,
)
from qnav.learn.qlearning import TrainConfig
from qnav.learn.state import ROTATION_NAMES, StateConfig, describe
from qnav.learn.transition import sense
from qnav.robot.map_arrays import MapSet
from qnav.robot.sensing import bearing, goal_distance
from qnav.world.generators.random_field import random_field

GRID = random_field(12, 9, 0.25, seed=5)


def test_every_encoder_has_one_registry_entry_and_a_label() -> None:
    assert set(ENCODERS) == set(Encoder)
    assert [e.label for e in Encoder] == ["paper", "paper-heading", "full", "ego", "ego-near"]
    for e in Encoder:
        assert Encoder.parse(e.label) is e and e.spec is ENCODERS[e]
    with pytest.raises(ArgumentError, match="paper, paper-heading, full, ego, ego-near"):
        Encoder.parse("bogus")


def test_rotation_codes_name_the_paper_bits() -> None:
    assert [ROTATION_NAMES[r] for r in Rotation] == ["180", "right90", "left90", "none"]


def _poses():
    cells = GRID.free_cells().tolist()
    rng = np.random.default_rng(0)
    for _ in range(200):
        (x, y), (gx, gy) = (cells[i] for i in rng.integers(len(cells), size=2))
        yield int(x), int(y), int(rng.integers(8)), int(gx), int(gy)


@pytest.mark.parametrize("encoder", ["paper", "paper-heading", "full"])
def test_network_key_is_the_paper_key_of_the_same_pose(encoder: str) -> None:
    view = MapSet.build([GRID]).view()
    rules = TrainConfig(state=StateConfig(encoder=encoder)).rules()
    paper = TrainConfig().rules()
    for x, y, h, gx, gy in _poses():
        key, rel, _ = sense(view, rules, x, y, h, gx, gy)
        want, _, _ = sense(view, paper, x, y, h, gx, gy)
        got = network_key(rules, view, key, x, y, h, gx, gy, rel, goal_distance(x, y, gx, gy))
        assert got == want
        if encoder == "paper-heading":
            assert key & PAPER_BITS == want and key >> HEADING_SHIFT == h
            assert describe(int(key), encoder)["heading"] == h
        window = view.windows[y * view.width + x]
        de, ae = paper.distance_edges, paper.angle_edges
        assert paper_key(window, bearing(x, y, h, gx, gy), goal_distance(x, y, gx, gy), de, ae) == want


def test_write_features_matches_features() -> None:
    view = MapSet.build([GRID]).view()
    rules = TrainConfig().rules()
    out = np.zeros((2, 28))
    for x, y, h, gx, gy in _poses():
        key, _, _ = sense(view, rules, x, y, h, gx, gy)
        write_features(key, out, 1)
        assert np.array_equal(out[1], features(int(key)))
    with pytest.raises(ArgumentError):
        features(0, "full")
