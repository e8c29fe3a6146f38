"""The environment's compiled steps: one call per ``reset`` or ``step`` does everything the
rules compute (:mod:`qnav.learn.transition`), the observation's 28 values and the SCP's mask.

One call, not four: a call from Python costs microseconds of argument unboxing, more than the
rules themselves.
"""

from __future__ import annotations

import numba
import numpy as np

from qnav.learn.encoders import network_key, write_features
from qnav.learn.transition import allowed, sense, transition
from qnav.robot.sensing import goal_distance


@numba.njit(cache=True, nogil=True, inline="always")
def observe(view, rules, x: int, y: int, heading: int, gx: int, gy: int, key: np.int64, rel: float, obs):  # type: ignore[no-untyped-def]
    """The 28 values of the pose's paper key into ``obs[0]`` (``int64 (1, 28)``); returns the
    SCP's mask there."""
    paper = network_key(rules, view, key, x, y, heading, gx, gy, rel, goal_distance(x, y, gx, gy))
    write_features(paper, obs, 0)
    return allowed(view, x, y, heading, rel, True)


@numba.njit(cache=True, nogil=True)
def sense_pose(view, rules, x: int, y: int, heading: int, gx: int, gy: int, obs):  # type: ignore[no-untyped-def]
    """:func:`~qnav.learn.transition.sense` and :func:`observe`: ``(key, rel, phi, mask)``."""
    key, rel, phi = sense(view, rules, x, y, heading, gx, gy)
    return key, rel, phi, observe(view, rules, x, y, heading, gx, gy, key, rel, obs)


@numba.njit(cache=True, nogil=True)
def step_pose(view, rules, x: int, y: int, heading: int, action: int, gx: int, gy: int, phi: float, obs):  # type: ignore[no-untyped-def]
    """:func:`~qnav.learn.transition.transition` and :func:`observe` of the new pose:
    ``(x2, y2, h2, collided, reached, key2, rel2, phi2, reward, mask)``."""
    x2, y2, h2, _moved, hit, reached, key2, rel2, phi2, r = transition(
        view, rules, x, y, heading, action, gx, gy, phi
    )
    mask = observe(view, rules, x2, y2, h2, gx, gy, key2, rel2, obs)
    return x2, y2, h2, hit, reached, key2, rel2, phi2, r, mask
