"""One step of the learning problem: the robot's step (:mod:`qnav.robot.kinematics`), then what
learning adds: the state key (:mod:`qnav.learn.encoders`), the SCP's mask and the reward. The
single definition of the rules that the compiled training loop, the Gymnasium environment and
the learned planners all call; ``inline="always"`` keeps each caller one compiled body.

A map enters as a :class:`~qnav.robot.map_arrays.MapView` (its per-cell ``moves`` and ``windows``,
flat, the map's cells at ``base + y * width + x``); the learning settings as :class:`Rules`.
"""

from __future__ import annotations

from typing import NamedTuple

import numba
import numpy as np

from qnav.learn.encoders import encode_sensed
from qnav.learn.reward import RewardConfig, potential, step_reward
from qnav.learn.scp import MOVING, scp_mask
from qnav.learn.state import StateConfig
from qnav.robot.actions import Action
from qnav.robot.kinematics import ahead_free, step_geometry
from qnav.robot.sensing import goal_direction, goal_distance, relative_bearing


class Rules(NamedTuple):
    """What the compiled rules need of a training config.

    ``kind`` is the :class:`~qnav.learn.encoders.Encoder` value; ``distance_edges`` and
    ``angle_edges`` the 5 quantisation thresholds (arrays, or tuples in the training loop);
    ``reward_params`` :meth:`RewardConfig.array` (shaping mode, then the weights); ``gamma`` the
    discount.
    """

    kind: int
    distance_edges: np.ndarray
    angle_edges: np.ndarray
    reward_params: np.ndarray
    gamma: float


def make_rules(state: StateConfig, reward: RewardConfig, gamma: float) -> Rules:
    """The :class:`Rules` of a state config, a reward config and a discount."""
    kind, distance_edges, angle_edges = state.arrays()
    return Rules(kind, distance_edges, angle_edges, reward.array(), float(gamma))


@numba.njit(cache=True, nogil=True, inline="always")
def sense(view, rules, x: int, y: int, heading: int, gx: int, gy: int) -> tuple[np.int64, float, float]:  # type: ignore[no-untyped-def]
    """What the robot knows at a pose: ``(state key, bearing to the goal, potential)``."""
    return sense_toward(
        view, rules, x, y, heading, gx, gy, goal_direction(x, y, gx, gy), goal_distance(x, y, gx, gy)
    )


@numba.njit(cache=True, nogil=True, inline="always")
def sense_toward(  # type: ignore[no-untyped-def]
    view, rules, x: int, y: int, heading: int, gx: int, gy: int, direction: float, distance: float
) -> tuple[np.int64, float, float]:
    """:func:`sense` given the cell's :func:`goal_direction` and :func:`goal_distance`."""
    window = view.windows[view.base + y * view.width + x]
    rel = 0.0 if distance == 0.0 else relative_bearing(direction, heading)
    phi = potential(rules.reward_params, distance, rel, window)
    key = encode_sensed(rules, window, x, y, heading, gx, gy, view.width, view.height, rel, distance)
    return key, rel, phi


@numba.njit(cache=True, nogil=True, inline="always")
def allowed(view, x: int, y: int, heading: int, rel: float, use_scp: bool) -> np.uint8:  # type: ignore[no-untyped-def]
    """The action mask at a pose: the SCP's, or every moving action when the SCP is off."""
    if not use_scp:
        return MOVING
    return scp_mask(ahead_free(view, x, y, heading), rel)


@numba.njit(cache=True, nogil=True, inline="always")
def transition(view, rules, x: int, y: int, heading: int, action: int, gx: int, gy: int, phi: float):  # type: ignore[no-untyped-def]
    # -> (x2, y2, heading2, moved, collided, reached, key2, rel2, phi2, reward)
    """Apply ``action`` at a pose with potential ``phi``; sense the result and score it.

    A blocked ``forward`` is a collision: the pose stays. ``stop`` (off the goal) waits in place
    and costs what a turn costs.
    """
    out = transition_toward(
        view,
        rules,
        x,
        y,
        heading,
        action,
        gx,
        gy,
        phi,
        goal_direction(x, y, gx, gy),
        goal_distance(x, y, gx, gy),
    )
    return out[0], out[1], out[2], out[3], out[4], out[5], out[6], out[7], out[8], out[9]


@numba.njit(cache=True, nogil=True, inline="always")
def transition_toward(  # type: ignore[no-untyped-def]
    view,
    rules,
    x: int,
    y: int,
    heading: int,
    action: int,
    gx: int,
    gy: int,
    phi: float,
    direction: float,
    distance: float,
):  # -> (x2, y2, heading2, moved, collided, reached, key2, rel2, phi2, reward, direction2, distance2)
    """:func:`transition` given the current cell's :func:`goal_direction` and
    :func:`goal_distance`, returning the new cell's as well (the training loop carries them,
    so a turn in place costs no trigonometry)."""
    x2, y2, h2, moved, hit, direction2, distance2 = step_geometry(
        view, x, y, heading, action, gx, gy, direction, distance
    )
    reached = (x2 == gx) & (y2 == gy)
    key2, rel2, phi2 = sense_toward(view, rules, x2, y2, h2, gx, gy, direction2, distance2)
    # Waiting (stop off the goal) is charged as a turn: it costs time and goes nowhere, and a free
    # wait would let an agent without the SCP's mask idle out every episode at no cost.
    timed = action != Action.FORWARD
    r = step_reward(rules.reward_params, rules.gamma, phi, phi2, moved, timed, reached, hit)
    return x2, y2, h2, moved, hit, reached, key2, rel2, phi2, r, direction2, distance2
