"""The ``ego`` encoders: the window as the robot sees it, so a scene turned with the robot keys
the same, and a signed bearing sector."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from qnav.learn.encoders import EGO_NEAR_BITS, EGO_SOURCES, FAR_BITS, bearing_sector, describe, ego_window
from qnav.learn.qlearning import QLearningConfig, TrainConfig, train
from qnav.learn.state import StateConfig
from qnav.robot.sensing import window_masks
from qnav.world.builtin import load_builtin


def test_sources_are_a_permutation_per_heading_and_east_is_the_identity() -> None:
    for h in range(8):
        assert sorted(EGO_SOURCES[h].tolist()) == list(range(24))
    assert EGO_SOURCES[0].tolist() == list(range(24))


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(0, 7), st.integers(5, 12))
def test_a_scene_turned_a_quarter_with_the_robot_keys_the_same(seed, heading, side) -> None:
    # np.rot90 turns the map a quarter counter-clockwise (as seen with rows downward, up is -y):
    # cell (x, y) goes to (y, W - 1 - x), and heading h to h + 2.
    free = np.random.default_rng(seed).random((side, side + 1)) > 0.35
    turned = np.rot90(free)
    masks, masks_t = window_masks(free), window_masks(turned)
    w = free.shape[1]
    for y in range(free.shape[0]):
        for x in range(w):
            a = ego_window(int(masks[y, x]), heading)
            b = ego_window(int(masks_t[w - 1 - x, y]), (heading + 2) % 8)
            assert a == b


def test_the_cell_ahead_reads_as_east() -> None:
    grid = load_builtin("u-trap")
    masks = window_masks(grid.free)
    dx = [1, 1, 0, -1, -1, -1, 0, 1]
    dy = [0, -1, -1, -1, 0, 1, 1, 1]
    east = (2 * 5 + 3) - 1  # window bit of (dx, dy) = (1, 0)
    for x, y in grid.free_cells()[::7].tolist():
        for h in range(8):
            ahead = grid.is_free((x + dx[h], y + dy[h]))
            assert ((int(ego_window(int(masks[y, x]), h)) >> east) & 1) == ahead


def test_bearing_sectors_are_signed_and_ordered() -> None:
    assert [bearing_sector(a) for a in (-180.0, -100.0, -30.0, 0.0, 30.0, 100.0, 179.9, 180.0)] == [
        0,
        1,
        3,
        4,
        4,
        6,
        7,
        7,
    ]
    assert describe(int(FAR_BITS) | (4 << 29), "ego-near")["bearing_sector"] == 4


@pytest.mark.slow
def test_ego_near_keeps_13_cells_and_has_fewer_states() -> None:
    assert bin(int(EGO_NEAR_BITS)).count("1") == 13
    grid = load_builtin("random-64-64-20")
    learning = QLearningConfig(episodes=400, start_goal="random")
    sizes = {}
    for encoder in ("paper", "ego", "ego-near"):
        result = train([grid], TrainConfig(state=StateConfig(encoder=encoder), learning=learning), seed=2)
        sizes[encoder] = result.states
    assert sizes["ego-near"] < sizes["ego"] / 2
