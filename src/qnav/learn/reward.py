"""The reward (paper eq. 5-6): a potential plus the costs of moving.

The potential grows as the robot nears the goal, faces it and keeps clear of obstacles::

    phi(s) = - w_distance * d(s) - w_bearing * |bearing(s)| / 180 - w_clearance * blocked(s) / 8

with ``d`` the Euclidean distance to the goal in cells and ``blocked`` the number of blocked or
outside cells among the 8 around the robot. With ``w_geodesic`` > 0 the trainer adds
``- w_geodesic * g(s)``, ``g`` the distance to the goal along the free cells (the trainer knows
its maps; the robot never senses ``g``, see :mod:`qnav.learn.geodesic`). The step reward is::

    r = shaping(phi(s), phi(s'))  - move_cost * distance moved - turn_cost * [a is a turn]
        - step_cost + goal_bonus * [reached goal] - collision_penalty * [collided]

``shaping`` is ``"potential"`` by default: gamma * phi(s') - phi(s) with phi = 0 at the end of an
episode. Potential-based shaping (Ng, Harada and Russell, 1999) leaves the optimal policy
unchanged, so the learned policy minimises the real costs (path length and turns) and the
potential only speeds learning. ``"difference"`` is the paper's plain R(s') - R(s), which can bias
the policy when gamma < 1; ``"none"`` drops the potential.

The collision penalty (default 1000) must exceed the goal bonus plus the cost of any path the
robot may have to take: the shaping telescopes to the same total whether an episode ends at
the goal or against a wall, so with a small penalty crashing early is cheaper than a long
path, and an agent trained without the SCP learns to crash. (Measured with 10: every episode
on the paper map ended in a collision.)
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

import numba
import numpy as np

from qnav.errors import ArgumentError


class Shaping(IntEnum):
    """How the potential enters the reward (see the module docstring)."""

    POTENTIAL = 0
    DIFFERENCE = 1
    NONE = 2


SHAPINGS = tuple(s.name.lower() for s in Shaping)


class Param(IntEnum):
    """Positions in the compiled code's parameter array (:meth:`RewardConfig.array`): the
    shaping mode, then the weights."""

    SHAPING = 0
    W_DISTANCE = 1
    W_BEARING = 2
    W_CLEARANCE = 3
    MOVE_COST = 4
    TURN_COST = 5
    STEP_COST = 6
    GOAL_BONUS = 7
    COLLISION_PENALTY = 8


#: The weights of :class:`RewardConfig`, in :class:`Param` order after the shaping mode.
WEIGHTS = tuple(p.name.lower() for p in Param if p is not Param.SHAPING)

# The positions as plain ints: the training loop passes the parameters as a tuple, which numba
# indexes by integer constants, not by enum members.
_SHAPING, _W_DISTANCE, _W_BEARING, _W_CLEARANCE, _MOVE, _TURN, _STEP, _GOAL, _COLLISION = (
    int(p) for p in Param
)

# The 8 cells around the robot in the window bit order (see qnav.robot.sensing).
RING_BITS = np.uint32(sum(1 << i for i in (6, 7, 8, 11, 12, 15, 16, 17)))


@dataclass(frozen=True)
class RewardConfig:
    """All reward weights. Distances are in cells."""

    shaping: str = "potential"
    w_distance: float = 1.0
    w_bearing: float = 0.5
    w_clearance: float = 0.25
    move_cost: float = 1.0
    turn_cost: float = 0.25
    step_cost: float = 0.0
    goal_bonus: float = 10.0
    collision_penalty: float = 1000.0
    #: Weight of the path distance to the goal in the potential (training only: the trainer
    #: knows its maps; see :mod:`qnav.learn.geodesic`). 0, the paper's: none.
    w_geodesic: float = 0.0

    def __post_init__(self) -> None:
        if self.shaping not in SHAPINGS:
            raise ArgumentError(f"reward shaping {self.shaping!r} is not one of {', '.join(SHAPINGS)}")
        for name in (*WEIGHTS, "w_geodesic"):
            value = getattr(self, name)
            if not isinstance(value, int | float) or not np.isfinite(value) or value < 0:
                raise ArgumentError(f"reward {name} = {value!r} must be a finite number >= 0")

    def array(self) -> np.ndarray:
        """The shaping mode then the weights, in :data:`WEIGHTS` order, as the compiled code takes them."""
        return np.array([SHAPINGS.index(self.shaping), *(float(getattr(self, f)) for f in WEIGHTS)])


@numba.njit(cache=True, nogil=True, inline="always")
def potential(params: np.ndarray, distance: float, rel_bearing: float, window: np.uint32) -> float:
    """phi(s) for a robot ``distance`` cells from the goal, ``rel_bearing`` degrees off, with
    the 24-bit ``window`` around it."""
    # Population count of the ring bits, branch-free (SWAR).
    v = np.uint64(window) & np.uint64(RING_BITS)
    v = v - ((v >> np.uint64(1)) & np.uint64(0x55555555))
    v = (v & np.uint64(0x33333333)) + ((v >> np.uint64(2)) & np.uint64(0x33333333))
    free_ring = np.int64(
        (((v + (v >> np.uint64(4))) & np.uint64(0x0F0F0F0F)) * np.uint64(0x01010101) >> np.uint64(24))
        & np.uint64(0xFF)
    )
    return (
        -params[_W_DISTANCE] * distance
        - params[_W_BEARING] * abs(rel_bearing) / 180.0
        - params[_W_CLEARANCE] * (8 - free_ring) / 8.0
    )


@numba.njit(cache=True, nogil=True, inline="always")
def step_reward(
    params: np.ndarray,
    gamma: float,
    phi_before: float,
    phi_after: float,
    moved: float,
    turned: bool,
    reached: bool,
    collided: bool,
) -> float:
    """The reward of one step (see the module docstring). ``phi_after`` is ignored at the end of
    an episode under ``potential`` shaping, where the potential is 0 by definition."""
    mode = int(params[_SHAPING])
    terminal = reached or collided
    if mode == Shaping.POTENTIAL:
        shaped = (0.0 if terminal else gamma * phi_after) - phi_before
    elif mode == Shaping.DIFFERENCE:
        shaped = phi_after - phi_before
    else:
        shaped = 0.0
    # Products with the flags, not branches (exact: the flags are 0 or 1).
    r = shaped - params[_MOVE] * moved - params[_STEP]
    r -= params[_TURN] * turned
    r += params[_GOAL] * reached
    r -= params[_COLLISION] * collided
    return r
