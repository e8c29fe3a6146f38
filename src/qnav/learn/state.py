"""The robot's state as the paper encodes it (eq. 3), and one integer key for it.

The 28 values:

=======  ==================================================================  ==========
index    meaning                                                             values
=======  ==================================================================  ==========
0-1      rotation needed to face the goal, as the paper's two bits:          (1,1) none,
         the bearing to the goal relative to the heading, rounded to the     (0,1) right 90,
         nearest of 0, +90, -90, 180                                          (1,0) left 90,
                                                                             (0,0) 180
2-25     the 24 cells of the 5x5 window around the robot, row by row (top    1 free,
         row first), centre left out, in the map's own orientation           0 blocked/outside
26       distance to the goal, quantised                                     0 (near) .. 5
27       size of the bearing to the goal relative to the heading             0 (ahead) .. 5
=======  ==================================================================  ==========

The bearing is measured counter-clockwise (a goal to the robot's left is positive) and wrapped
into (-180, 180] *before* its size is taken, so a goal at 350 degrees is 10 degrees off, not
350: the known trap of this state. A bearing of exactly +-45 rounds to "none" and +-135 to a
90-degree turn (ties go to the smaller rotation); at the goal itself the bearing is 0.

Default thresholds, in :class:`StateConfig`:

- distance edges ``(1.5, 3, 6, 12, 24)`` cells: level 0 is a neighbouring cell, level <= 1
  exactly when the goal is inside the 5x5 window (the paper's near/far split), and the levels
  then double, so they stay informative from the paper's 20x20 map up to 512x512.
- angle edges ``(11.25, 33.75, 67.5, 112.5, 157.5)`` degrees: level 0 is dead ahead, 1 slightly
  off, and 2-5 are centred on 45, 90, 135 and 180 degrees, the turns the robot can make.

Encoders (:mod:`qnav.learn.encoders`, their one registry): ``paper`` packs the 28 values into 32
bits; ``paper-heading`` adds the heading (the paper's window is in map orientation, so without
the heading the table cannot tell which window cell is ahead); ``full`` is cell + heading +
goal, a fully observed state for tests and for users who want exact tabular planning on one map.
The geometry (window, bearing, distance) is the robot's: :mod:`qnav.robot.sensing`.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np

from qnav.errors import ArgumentError
from qnav.learn.encoders import (
    HEADING_SHIFT,
    N_FEATURES,
    Encoder,
    Keying,
    encode_sensed,
    features,
    features_batch,
)
from qnav.robot.sensing import bearing, goal_distance

LEVELS = 6

#: Names of the rotation codes, indexed by ``2 * bit0 + bit1``.
ROTATION_NAMES = ("180", "right90", "left90", "none")

DEFAULT_DISTANCE_EDGES = (1.5, 3.0, 6.0, 12.0, 24.0)
DEFAULT_ANGLE_EDGES = (11.25, 33.75, 67.5, 112.5, 157.5)

__all__ = [
    "DEFAULT_ANGLE_EDGES",
    "DEFAULT_DISTANCE_EDGES",
    "LEVELS",
    "N_FEATURES",
    "ROTATION_NAMES",
    "Encoder",
    "StateConfig",
    "describe",
    "encode",
    "features",
    "features_batch",
]


@dataclass(frozen=True)
class StateConfig:
    """How the state is quantised and keyed. See the module docstring for the defaults."""

    encoder: str = "paper"
    distance_edges: tuple[float, ...] = DEFAULT_DISTANCE_EDGES
    angle_edges: tuple[float, ...] = DEFAULT_ANGLE_EDGES

    def __post_init__(self) -> None:
        Encoder.parse(self.encoder)
        for label, edges, top in (
            ("distance_edges", self.distance_edges, math.inf),
            ("angle_edges", self.angle_edges, 180.0),
        ):
            if len(edges) != LEVELS - 1:
                raise ArgumentError(
                    f"{label} needs {LEVELS - 1} thresholds for {LEVELS} levels, got {len(edges)}"
                )
            if not all(0 < a < b for a, b in itertools.pairwise(edges)) or edges[0] <= 0:
                raise ArgumentError(f"{label} {tuple(edges)} must be positive and strictly increasing")
            if edges[-1] > top:
                raise ArgumentError(f"{label} {tuple(edges)} must not exceed {top}")
        object.__setattr__(self, "distance_edges", tuple(float(e) for e in self.distance_edges))
        object.__setattr__(self, "angle_edges", tuple(float(e) for e in self.angle_edges))

    @property
    def kind(self) -> Encoder:
        return Encoder.parse(self.encoder)

    def arrays(self) -> tuple[int, np.ndarray, np.ndarray]:
        """``(encoder id, distance edges, angle edges)`` as the compiled code takes them."""
        return int(self.kind), np.asarray(self.distance_edges), np.asarray(self.angle_edges)


@numba.njit(cache=True, nogil=True)
def encode(
    kind: int,
    window: int,
    x: int,
    y: int,
    heading: int,
    gx: int,
    gy: int,
    width: int,
    height: int,
    distance_edges: np.ndarray,
    angle_edges: np.ndarray,
) -> np.int64:
    """The integer key of a state. ``window`` is the cell's entry of
    :func:`~qnav.robot.sensing.window_masks`."""
    rel = bearing(x, y, heading, gx, gy)
    d = goal_distance(x, y, gx, gy)
    return encode_sensed(
        Keying(kind, distance_edges, angle_edges), window, x, y, heading, gx, gy, width, height, rel, d
    )


# -- Python views of a key -------------------------------------------------------------------


def describe(
    key: int, encoder: str | Encoder = "paper", shape: tuple[int, int] | None = None
) -> dict[str, Any]:
    """Every field of a key by name, for debugging. ``shape`` (H, W) is needed for ``full`` keys.

    The window is drawn as 5 strings, ``.`` free, ``#`` blocked, ``R`` the robot.
    """
    kind = Encoder.parse(encoder)
    key = int(key)
    if kind is Encoder.FULL:
        if shape is None:
            raise ArgumentError("describe() of a full-state key needs the map shape (H, W)")
        height, width = shape
        goal, cell = divmod(key // 8, height * width)
        return {
            "encoder": kind.label,
            "cell": (cell % width, cell // width),
            "heading": key % 8,
            "goal": (goal % width, goal // width),
        }
    f = features(key, kind)
    bits = [int(b) for b in f[2:26]]
    bits.insert(12, -1)
    rows = ["".join("R" if b < 0 else ("." if b else "#") for b in bits[5 * r : 5 * r + 5]) for r in range(5)]
    out: dict[str, Any] = {
        "encoder": kind.label,
        "rotation": ROTATION_NAMES[2 * int(f[0]) + int(f[1])],
        "rotation_bits": (int(f[0]), int(f[1])),
        "window": rows,
        "distance_level": int(f[26]),
        "angle_level": int(f[27]),
    }
    if kind is Encoder.PAPER_HEADING:
        out["heading"] = (key >> HEADING_SHIFT) & 7
    return out
