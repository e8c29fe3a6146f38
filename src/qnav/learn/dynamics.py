"""One step of the learning problem: move, sense, reward. The single definition of the rules
that the compiled training loop, the Gymnasium environment and the learned planners all call.

A map enters as its precomputed per-cell arrays (:mod:`qnav.learn.mapset`): ``moves`` (legal
forward bits per heading) and ``windows`` (the 24 window bits), flat, with the map's cells at
``base + y * width + x``.
"""

from __future__ import annotations

import numba
import numpy as np

from qnav.learn.reward import potential, step_reward
from qnav.learn.scp import MOVING, scp_mask
from qnav.learn.state import bearing, encode_sensed, goal_distance
from qnav.robot.actions import ACTION_ROTATION
from qnav.robot.headings import HEADING_DX, HEADING_DY

SQRT2 = 1.4142135623730951
STOP = 6


@numba.njit(cache=True, nogil=True)
def sense(
    windows: np.ndarray,
    base: int,
    width: int,
    height: int,
    x: int,
    y: int,
    heading: int,
    gx: int,
    gy: int,
    kind: int,
    distance_edges: np.ndarray,
    angle_edges: np.ndarray,
    reward_params: np.ndarray,
) -> tuple[np.int64, float, float]:
    """What the robot knows at a pose: ``(state key, bearing to the goal, potential)``."""
    window = windows[base + y * width + x]
    rel = bearing(x, y, heading, gx, gy)
    d = goal_distance(x, y, gx, gy)
    phi = potential(reward_params, d, rel, window)
    key = encode_sensed(
        kind, window, x, y, heading, gx, gy, width, height, rel, d, distance_edges, angle_edges
    )
    return key, rel, phi


@numba.njit(cache=True, nogil=True)
def allowed(
    moves: np.ndarray, base: int, width: int, x: int, y: int, heading: int, rel: float, use_scp: bool
) -> np.uint8:
    """The action mask at a pose: the SCP's, or every moving action when the SCP is off."""
    if not use_scp:
        return MOVING
    ahead = (moves[base + y * width + x] >> heading) & 1 == 1
    return scp_mask(ahead, rel)


@numba.njit(cache=True, nogil=True)
def transition(
    moves: np.ndarray,
    windows: np.ndarray,
    base: int,
    width: int,
    height: int,
    x: int,
    y: int,
    heading: int,
    action: int,
    gx: int,
    gy: int,
    phi: float,
    kind: int,
    distance_edges: np.ndarray,
    angle_edges: np.ndarray,
    reward_params: np.ndarray,
    gamma: float,
):  # -> (x2, y2, heading2, moved, collided, reached, key2, rel2, phi2, reward)
    """Apply ``action`` at a pose with potential ``phi``; sense the result and score it.

    A blocked ``forward`` is a collision: the pose stays. ``stop`` (off the goal) waits in place
    and costs what a turn costs.
    """
    x2, y2, h2, moved, hit = x, y, heading, 0.0, False
    if action == 0:
        if (moves[base + y * width + x] >> heading) & 1:
            x2 = x + HEADING_DX[heading]
            y2 = y + HEADING_DY[heading]
            moved = 1.0 if (HEADING_DX[heading] == 0 or HEADING_DY[heading] == 0) else SQRT2
        else:
            hit = True
    elif action != STOP:
        h2 = (heading + ACTION_ROTATION[action]) % 8
    reached = x2 == gx and y2 == gy
    key2, rel2, phi2 = sense(
        windows, base, width, height, x2, y2, h2, gx, gy, kind, distance_edges, angle_edges, reward_params
    )
    # Waiting (stop off the goal) is charged as a turn: it costs time and goes nowhere, and a free
    # wait would let an agent without the SCP's mask idle out every episode at no cost.
    timed = action != 0
    r = step_reward(reward_params, gamma, phi, phi2, moved, timed, reached, hit)
    return x2, y2, h2, moved, hit, reached, key2, rel2, phi2, r
