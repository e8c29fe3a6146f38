"""The robot's state as the paper encodes it (eq. 3, SPEC section 2), and one integer key for it.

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

Encoders (:class:`Encoder`): ``paper`` packs the 28 values into 32 bits; ``paper-heading`` adds
the heading (the paper's window is in map orientation, so without the heading the table cannot
tell which window cell is ahead); ``full`` is cell + heading + goal, a fully observed state for
tests and for users who want exact tabular planning on one map.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from enum import IntEnum
from typing import Any

import numba
import numpy as np

from qnav.errors import ArgumentError

N_FEATURES = 28
WINDOW_RADIUS = 2
WINDOW_CELLS = 24
LEVELS = 6

# Bit layout of a paper key: window 0-23, rotation 24-25, distance 26-28, angle 29-31, heading 32-34.
_ROT_SHIFT = 24
_DIST_SHIFT = 26
_ANGLE_SHIFT = 29
_HEADING_SHIFT = 32

#: Names of the rotation codes, indexed by ``2 * bit0 + bit1``.
ROTATION_NAMES = ("180", "right90", "left90", "none")

DEFAULT_DISTANCE_EDGES = (1.5, 3.0, 6.0, 12.0, 24.0)
DEFAULT_ANGLE_EDGES = (11.25, 33.75, 67.5, 112.5, 157.5)


class Encoder(IntEnum):
    """Which state key the learner uses."""

    PAPER = 0
    PAPER_HEADING = 1
    FULL = 2

    @classmethod
    def parse(cls, name: str | int | Encoder) -> Encoder:
        """``"paper"``, ``"paper-heading"`` or ``"full"`` (or the enum itself)."""
        if isinstance(name, Encoder):
            return name
        if isinstance(name, int):
            return cls(name)
        key = name.strip().lower().replace("_", "-")
        for member in cls:
            if member.label == key:
                return member
        raise ArgumentError(f"encoder {name!r} is not one of paper, paper-heading, full")

    @property
    def label(self) -> str:
        """The name used in config files and the CLI."""
        return self.name.lower().replace("_", "-")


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


# -- compiled pieces (shared by the training loop, the planners and the environment) ---------


@numba.njit(cache=True, nogil=True)
def window_masks(free: np.ndarray) -> np.ndarray:
    """Per cell, the 24 window bits (bit ``i`` = window cell ``i``, 1 when free), ``uint32 (H, W)``."""
    h, w = free.shape
    out = np.zeros((h, w), dtype=np.uint32)
    for y in range(h):
        for x in range(w):
            m = 0
            i = 0
            for dy in range(-WINDOW_RADIUS, WINDOW_RADIUS + 1):
                for dx in range(-WINDOW_RADIUS, WINDOW_RADIUS + 1):
                    if dx == 0 and dy == 0:
                        continue
                    yy, xx = y + dy, x + dx
                    if 0 <= yy < h and 0 <= xx < w and free[yy, xx]:
                        m |= 1 << i
                    i += 1
            out[y, x] = m
    return out


@numba.njit(cache=True, nogil=True, inline="always")
def goal_direction(x: int, y: int, gx: int, gy: int) -> float:
    """Direction from a cell to the goal in the map frame: degrees in [-180, 180], CCW from +x
    (east); 0 at the goal itself."""
    # rows grow downward; turn them so that up is positive
    return math.degrees(math.atan2(y - gy, gx - x))


@numba.njit(cache=True, nogil=True, inline="always")
def relative_bearing(direction: float, heading: int) -> float:
    """The goal ``direction`` (from :func:`goal_direction`) relative to ``heading``: degrees in
    (-180, 180], CCW positive. (At the goal itself the bearing is 0: see :func:`bearing`.)"""
    # direction is in [-180, 180] and the heading in [0, 315]: one correction of 360 wraps it.
    rel = direction - 45.0 * heading
    if rel <= -180.0:
        rel += 360.0
    elif rel > 180.0:
        rel -= 360.0
    return rel


@numba.njit(cache=True, nogil=True, inline="always")
def bearing(x: int, y: int, heading: int, gx: int, gy: int) -> float:
    """Bearing to the goal relative to the heading, degrees in (-180, 180], CCW positive."""
    if x == gx and y == gy:
        return 0.0
    return relative_bearing(goal_direction(x, y, gx, gy), heading)


@numba.njit(cache=True, nogil=True, inline="always")
def goal_distance(x: int, y: int, gx: int, gy: int) -> float:
    """Euclidean distance to the goal in cells."""
    dx = gx - x
    dy = gy - y
    return math.sqrt(dx * dx + dy * dy)


@numba.njit(cache=True, nogil=True, inline="always")
def rotation_code(rel: float) -> int:
    """The paper's two bits as ``2 * bit0 + bit1``: 3 none, 1 right 90, 2 left 90, 0 for 180."""
    a = abs(rel)
    # none when |rel| <= 45; 180 when |rel| > 135; else left 90 (rel > 0) or right 90.
    side = np.int64(2) if rel > 0.0 else np.int64(1)
    return np.int64(3) if a <= 45.0 else (np.int64(0) if a > 135.0 else side)


@numba.njit(cache=True, nogil=True, inline="always")
def level(value: float, edges: np.ndarray) -> int:
    """How many of the increasing ``edges`` (an array or a tuple) are at or below ``value``
    (0 .. len(edges))."""
    n = 0
    for i in range(len(edges)):
        n += np.int64(value >= edges[i])  # arithmetic, not a branch: levels vary step to step
    return n


@numba.njit(cache=True, nogil=True, inline="always")
def encode_sensed(
    kind: int,
    window: int,
    x: int,
    y: int,
    heading: int,
    gx: int,
    gy: int,
    width: int,
    height: int,
    rel: float,
    distance: float,
    distance_edges: np.ndarray,
    angle_edges: np.ndarray,
) -> np.int64:
    """The integer key of a state whose bearing ``rel`` and goal ``distance`` are already known
    (the training loop senses them once per step for the key, the SCP and the reward)."""
    if kind == 2:
        cells = np.int64(width) * np.int64(height)
        goal = np.int64(gy) * width + gx
        cell = np.int64(y) * width + x
        return (goal * cells + cell) * 8 + heading
    key = np.int64(window)
    key |= np.int64(rotation_code(rel)) << _ROT_SHIFT
    key |= np.int64(level(distance, distance_edges)) << _DIST_SHIFT
    key |= np.int64(level(abs(rel), angle_edges)) << _ANGLE_SHIFT
    if kind == 1:
        key |= np.int64(heading) << _HEADING_SHIFT
    return key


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
    """The integer key of a state. ``window`` is the cell's entry of :func:`window_masks`."""
    rel = bearing(x, y, heading, gx, gy)
    d = goal_distance(x, y, gx, gy)
    return encode_sensed(
        kind, window, x, y, heading, gx, gy, width, height, rel, d, distance_edges, angle_edges
    )


# -- Python views of a key -------------------------------------------------------------------


def features(key: int, encoder: str | Encoder = "paper") -> np.ndarray:
    """The 28 values of a paper key (see the module table), ``int8`` of shape ``(28,)``."""
    kind = Encoder.parse(encoder)
    if kind is Encoder.FULL:
        raise ArgumentError("a full-state key has no 28-value form; decode it with describe()")
    key = int(key)
    out = np.empty(N_FEATURES, dtype=np.int8)
    rot = (key >> _ROT_SHIFT) & 3
    out[0], out[1] = rot >> 1, rot & 1
    out[2:26] = [(key >> i) & 1 for i in range(WINDOW_CELLS)]
    out[26] = (key >> _DIST_SHIFT) & 7
    out[27] = (key >> _ANGLE_SHIFT) & 7
    return out


def features_batch(keys: np.ndarray, encoder: str | Encoder = "paper") -> np.ndarray:
    """:func:`features` of many keys at once, shape ``(n, 28)``."""
    if Encoder.parse(encoder) is Encoder.FULL:
        raise ArgumentError("a full-state key has no 28-value form")
    keys = np.asarray(keys, dtype=np.int64)
    out = np.empty((keys.size, N_FEATURES), dtype=np.int8)
    rot = (keys >> _ROT_SHIFT) & 3
    out[:, 0], out[:, 1] = rot >> 1, rot & 1
    out[:, 2:26] = (keys[:, None] >> np.arange(WINDOW_CELLS)) & 1
    out[:, 26] = (keys >> _DIST_SHIFT) & 7
    out[:, 27] = (keys >> _ANGLE_SHIFT) & 7
    return out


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
        out["heading"] = (key >> _HEADING_SHIFT) & 7
    return out
