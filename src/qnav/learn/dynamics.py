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
from qnav.learn.state import encode_sensed, goal_direction, goal_distance, relative_bearing
from qnav.robot.actions import ACTION_ROTATION
from qnav.robot.headings import HEADING_DX, HEADING_DY

SQRT2 = 1.4142135623730951

#: Length of a forward step by heading (1 straight, sqrt 2 diagonal), cells.
STEP_LENGTH = np.where((HEADING_DX == 0) | (HEADING_DY == 0), 1.0, SQRT2)


@numba.njit(cache=True, nogil=True, inline="always")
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
    return sense_toward(
        windows,
        base,
        width,
        height,
        x,
        y,
        heading,
        gx,
        gy,
        goal_direction(x, y, gx, gy),
        goal_distance(x, y, gx, gy),
        kind,
        distance_edges,
        angle_edges,
        reward_params,
    )


@numba.njit(cache=True, nogil=True, inline="always")
def sense_toward(
    windows: np.ndarray,
    base: int,
    width: int,
    height: int,
    x: int,
    y: int,
    heading: int,
    gx: int,
    gy: int,
    direction: float,
    distance: float,
    kind: int,
    distance_edges: np.ndarray,
    angle_edges: np.ndarray,
    reward_params: np.ndarray,
) -> tuple[np.int64, float, float]:
    """:func:`sense` given the cell's :func:`goal_direction` and :func:`goal_distance`."""
    window = windows[base + y * width + x]
    rel = 0.0 if distance == 0.0 else relative_bearing(direction, heading)
    phi = potential(reward_params, distance, rel, window)
    key = encode_sensed(
        kind, window, x, y, heading, gx, gy, width, height, rel, distance, distance_edges, angle_edges
    )
    return key, rel, phi


@numba.njit(cache=True, nogil=True, inline="always")
def allowed(
    moves: np.ndarray, base: int, width: int, x: int, y: int, heading: int, rel: float, use_scp: bool
) -> np.uint8:
    """The action mask at a pose: the SCP's, or every moving action when the SCP is off."""
    if not use_scp:
        return MOVING
    ahead = (moves[base + y * width + x] >> heading) & 1 == 1
    return scp_mask(ahead, rel)


@numba.njit(cache=True, nogil=True, inline="always")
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
    out = transition_toward(
        moves,
        windows,
        base,
        width,
        height,
        x,
        y,
        heading,
        action,
        gx,
        gy,
        phi,
        goal_direction(x, y, gx, gy),
        goal_distance(x, y, gx, gy),
        kind,
        distance_edges,
        angle_edges,
        reward_params,
        gamma,
    )
    return out[0], out[1], out[2], out[3], out[4], out[5], out[6], out[7], out[8], out[9]


@numba.njit(cache=True, nogil=True, inline="always")
def transition_toward(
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
    direction: float,
    distance: float,
    kind: int,
    distance_edges: np.ndarray,
    angle_edges: np.ndarray,
    reward_params: np.ndarray,
    gamma: float,
):  # -> (x2, y2, heading2, moved, collided, reached, key2, rel2, phi2, reward, direction2, distance2)
    """:func:`transition` given the current cell's :func:`goal_direction` and
    :func:`goal_distance`, returning the new cell's as well (the training loop carries them,
    so a turn in place costs no trigonometry)."""
    ahead = (moves[base + y * width + x] >> heading) & 1 == 1
    forward = action == 0
    advance = forward & ahead
    hit = forward & ~ahead
    xf = x + HEADING_DX[heading]
    yf = y + HEADING_DY[heading]
    # The cell ahead is sensed whatever the action, and the results picked by selects, not
    # branches: the geometry depends only on the pose, so the processor works it out while the
    # action is still being chosen (the loop is bound by the chain Q values, action, next
    # state, Q values).
    direction_ahead = goal_direction(xf, yf, gx, gy)
    distance_ahead = goal_distance(xf, yf, gx, gy)
    direction2 = direction_ahead if advance else direction
    distance2 = distance_ahead if advance else distance
    x2 = xf if advance else x
    y2 = yf if advance else y
    moved = STEP_LENGTH[heading] if advance else 0.0
    h2 = (heading + ACTION_ROTATION[action]) & 7
    reached = (x2 == gx) & (y2 == gy)
    key2, rel2, phi2 = sense_toward(
        windows,
        base,
        width,
        height,
        x2,
        y2,
        h2,
        gx,
        gy,
        direction2,
        distance2,
        kind,
        distance_edges,
        angle_edges,
        reward_params,
    )
    # Waiting (stop off the goal) is charged as a turn: it costs time and goes nowhere, and a free
    # wait would let an agent without the SCP's mask idle out every episode at no cost.
    timed = not forward
    r = step_reward(reward_params, gamma, phi, phi2, moved, timed, reached, hit)
    return x2, y2, h2, moved, hit, reached, key2, rel2, phi2, r, direction2, distance2
