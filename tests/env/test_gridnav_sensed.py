"""``GridNav-v0`` with ``known="sensed"``: the same observations and dynamics, plus what the robot
has sensed (``info["seen"]``, ``known_map``), with its window's radius."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import qnav.env  # noqa: F401  (registers qnav/GridNav-v0)
from qnav.env.gridnav import GridNavEnv
from qnav.errors import ArgumentError
from qnav.robot.knowledge import FREE, UNSEEN, seen_along
from qnav.world.load import load_map


def drive(env: GridNavEnv, seed: int, steps: int) -> list[tuple[np.ndarray, dict]]:
    """Reset with ``seed`` and take ``steps`` allowed actions drawn from a seeded generator."""
    rng = np.random.default_rng(seed)
    obs, info = env.reset(seed=seed)
    out = [(obs, info)]
    for _ in range(steps):
        action = int(rng.choice(np.flatnonzero(info["action_mask"])))
        obs, _r, done, trunc, info = env.step(action)
        out.append((obs, info))
        if done or trunc:
            break
    return out


@pytest.mark.parametrize("radius", [1, 2, 4])
def test_sensed_adds_what_the_window_saw_and_changes_nothing_else(radius: int):
    grid = load_map("builtin:four-rooms")
    full = drive(GridNavEnv(grid), 7, 60)
    env = GridNavEnv(grid, known="sensed", sense_radius=radius)
    sensed = drive(env, 7, 60)
    assert len(full) == len(sensed)
    for (o1, i1), (o2, i2) in zip(full, sensed, strict=True):
        assert np.array_equal(o1, o2) and i1["pose"] == i2["pose"] and "seen" not in i1
    seen = [i["seen"] for _o, i in sensed]
    assert seen == sorted(seen) and 0 < seen[0] < seen[-1] < 1
    trail = [i["pose"][:2] for _o, i in sensed]
    assert seen[-1] == pytest.approx(seen_along(grid.free, trail, radius))
    known = env.known_map
    assert known is not None and known.dtype == np.int8
    looked = known != UNSEEN
    assert np.array_equal(known[looked] == FREE, grid.free[looked])  # what it saw is the map
    assert GridNavEnv(grid).known_map is None


def test_gym_make_takes_the_options_and_refuses_bad_ones():
    env = gym.make("qnav/GridNav-v0", map="builtin:empty-room", known="sensed")
    _obs, info = env.reset(seed=0)
    assert 0 < info["seen"] < 1 and env.unwrapped.sense_radius == 2
    with pytest.raises(ArgumentError, match="known 'partly'"):
        GridNavEnv("builtin:empty-room", known="partly")
    with pytest.raises(ArgumentError, match="sense radius 0"):
        GridNavEnv("builtin:empty-room", known="sensed", sense_radius=0)
