"""The state encoders, in one place: each one's key layout, how its key is computed from what the
robot senses, and what the network reads of it.

=================  =====================================================  ====================
encoder            key (an ``int64``)                                     network inputs
=================  =====================================================  ====================
``paper``          window bits 0-23, rotation 24-25, distance level       the 28 values of the
                   26-28, angle level 29-31 (the paper's 28 values)       key itself
``paper-heading``  the paper key, and the heading in bits 32-34           its low 32 bits
``full``           ``((goal cell) * cells + cell) * 8 + heading``         the paper key of the
                   (cells counted row by row; fully observed, exact       same pose, computed
                   tabular planning on one map)                           again
``ego``            the paper layout seen from the robot: the window       the 28 values of the
                   turned so that the cell ahead is its east cell,        key itself
                   rotation 24-25, distance level 26-28, the goal's
                   signed bearing sector 29-31 (0: 180..135 degrees to
                   the right ... 7: 135..180 to the left)
=================  =====================================================  ====================

``ego`` is the heading-aware encoder that generalises: the paper's window is in map orientation
while its rotation bits and angle level are relative to the heading, so the same scene met with
another heading is another state, and the key does not say which window cell is ahead. ``ego``
turns the window with the robot (its two rings shifted by one and two places per 45 degrees,
exact for right angles), so a corridor met heading north and one met heading east share their
states, and replaces the unsigned angle level by a signed sector, so a goal to the left of a wall
ahead differs from one to its right.

The network always reads the 28 values of a *paper* key (:func:`features`); :func:`network_key`
gives the paper key of a state under any encoder. To add an encoder: a member of
:class:`Encoder`, an entry in :data:`ENCODERS`, and its branch in :func:`encode_sensed` and
:func:`network_key`, all in this module.

The compiled functions take ``rules``: any namedtuple with fields ``kind`` (an :class:`Encoder`
value), ``distance_edges`` and ``angle_edges`` (arrays or tuples of 5 thresholds), such as
:class:`qnav.learn.transition.Rules`, and ``view``: a :class:`qnav.robot.map_arrays.MapView`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum
from typing import Any, NamedTuple

import numba
import numpy as np

from qnav.errors import ArgumentError
from qnav.robot.headings import HEADING_DX, HEADING_DY, N_HEADINGS
from qnav.robot.sensing import WINDOW_CELLS

N_FEATURES = 28

# Bit layout of a paper key (see the module table); a paper-heading key adds the heading above.
ROT_SHIFT = 24
DIST_SHIFT = 26
ANGLE_SHIFT = 29
HEADING_SHIFT = 32
#: The paper key's bits within a paper-heading key.
PAPER_BITS = np.int64((1 << HEADING_SHIFT) - 1)


class Rotation(IntEnum):
    """The paper's two rotation bits as one code ``2 * bit0 + bit1``: the turn that faces the goal."""

    BEHIND = 0  #: 180 degrees
    RIGHT90 = 1
    LEFT90 = 2
    NONE = 3


_BEHIND, _RIGHT90, _LEFT90, _NONE = (int(r) for r in Rotation)

#: Names of the rotation codes, indexed by :class:`Rotation` (``2 * bit0 + bit1``).
ROTATION_NAMES = ("180", "right90", "left90", "none")


class Encoder(IntEnum):
    """Which state key the learner uses (the value is what the compiled code tests)."""

    PAPER = 0
    PAPER_HEADING = 1
    FULL = 2
    EGO = 3
    EGO_NEAR = 4

    @classmethod
    def parse(cls, name: str | int | Encoder) -> Encoder:
        """``"paper"``, ``"paper-heading"`` or ``"full"`` (or the enum itself, or its value)."""
        if isinstance(name, Encoder):
            return name
        if isinstance(name, int):
            return cls(name)
        key = name.strip().lower().replace("_", "-")
        for member in cls:
            if member.label == key:
                return member
        raise ArgumentError(f"encoder {name!r} is not one of {', '.join(m.label for m in cls)}")

    @property
    def label(self) -> str:
        """The name used in config files and the CLI."""
        return self.name.lower().replace("_", "-")

    @property
    def spec(self) -> EncoderSpec:
        """This encoder's entry in :data:`ENCODERS`."""
        return ENCODERS[self]


@dataclass(frozen=True)
class EncoderSpec:
    """What the Python side needs to know of an encoder.

    Attributes:
        paper_mask: the bits of a key that are its paper key (its 28 values, :func:`features`),
            or ``None`` when its keys alone have none (the network then reads
            :func:`network_key`, computed from the pose).
        description: one line for help texts.
    """

    paper_mask: int | None
    description: str


#: The registry: every encoder's entry.
ENCODERS: dict[Encoder, EncoderSpec] = {
    Encoder.PAPER: EncoderSpec(int(PAPER_BITS), "the paper's 28 values in 32 bits"),
    Encoder.PAPER_HEADING: EncoderSpec(
        int(PAPER_BITS), "the paper key plus the heading (which window cell is ahead)"
    ),
    Encoder.FULL: EncoderSpec(None, "cell + heading + goal: a fully observed state"),
    Encoder.EGO: EncoderSpec(
        int(PAPER_BITS), "the paper layout seen from the robot: window turned to the heading, signed bearing"
    ),
    Encoder.EGO_NEAR: EncoderSpec(
        int(PAPER_BITS), "ego with the window cut to the 8 cells around the robot and the 5 ahead"
    ),
}


def _ego_sources() -> np.ndarray:
    """``(8, 24)`` int64: for each heading, the map-oriented window bit that each bit of the
    robot-oriented window reads (see the module docstring)."""

    def bit(dx: int, dy: int) -> int:
        i = (dy + 2) * 5 + (dx + 2)
        return i - (i > 12)

    # The two rings counter-clockwise from east (rows grow downward, so up is -y), as headings go:
    # the inner one is the heading steps themselves.
    inner = list(zip(HEADING_DX.tolist(), HEADING_DY.tolist(), strict=True))
    outer = [(2, 0), (2, -1), (2, -2), (1, -2), (0, -2), (-1, -2), (-2, -2), (-2, -1)]
    outer += [(-dx, -dy) for dx, dy in outer]
    out = np.empty((N_HEADINGS, WINDOW_CELLS), dtype=np.int64)
    for h in range(N_HEADINGS):
        for p, cell in enumerate(inner):
            out[h, bit(*cell)] = bit(*inner[(p + h) % 8])
        for p, cell in enumerate(outer):
            out[h, bit(*cell)] = bit(*outer[(p + 2 * h) % 16])
    return out


#: :func:`_ego_sources`, read by the compiled :func:`ego_window`.
EGO_SOURCES = _ego_sources()
#: The robot-oriented window bits ``ego-near`` keeps: the 8 cells around the robot and the 5 of
#: the outer ring ahead (x = +2); the others read as free, so the keys are far fewer.
EGO_NEAR_BITS = np.int64(
    sum(
        1 << (((dy + 2) * 5 + dx + 2) - (((dy + 2) * 5 + dx + 2) > 12))
        for dx in range(-2, 3)
        for dy in range(-2, 3)
        if (dx, dy) != (0, 0) and (max(abs(dx), abs(dy)) == 1 or dx == 2)
    )
)
FAR_BITS = np.int64(((1 << WINDOW_CELLS) - 1) & ~int(EGO_NEAR_BITS))


class Keying(NamedTuple):
    """The least a key needs: the encoder and the quantisation thresholds (see the module docstring)."""

    kind: int
    distance_edges: np.ndarray
    angle_edges: np.ndarray


# -- compiled ---------------------------------------------------------------------------------


@numba.njit(cache=True, nogil=True, inline="always")
def rotation_code(rel: float) -> int:
    """The :class:`Rotation` code of a goal ``rel`` degrees off the heading."""
    a = abs(rel)
    # none when |rel| <= 45; 180 when |rel| > 135; else left 90 (rel > 0) or right 90.
    side = np.int64(_LEFT90) if rel > 0.0 else np.int64(_RIGHT90)
    return np.int64(_NONE) if a <= 45.0 else (np.int64(_BEHIND) if a > 135.0 else side)


@numba.njit(cache=True, nogil=True, inline="always")
def level(value: float, edges: np.ndarray) -> int:
    """How many of the increasing ``edges`` (an array or a tuple) are at or below ``value``
    (0 .. len(edges))."""
    n = 0
    for i in range(len(edges)):
        n += np.int64(value >= edges[i])  # arithmetic, not a branch: levels vary step to step
    return n


@numba.njit(cache=True, nogil=True, inline="always")
def paper_key(window: int, rel: float, distance: float, distance_edges, angle_edges) -> np.int64:  # type: ignore[no-untyped-def]
    """The paper key of a pose with ``window`` bits, bearing ``rel`` degrees and goal ``distance``."""
    key = np.int64(window)
    key |= np.int64(rotation_code(rel)) << ROT_SHIFT
    key |= np.int64(level(distance, distance_edges)) << DIST_SHIFT
    key |= np.int64(level(abs(rel), angle_edges)) << ANGLE_SHIFT
    return key


@numba.njit(cache=True, nogil=True, inline="always")
def ego_window(window: int, heading: int) -> np.int64:
    """The map-oriented ``window`` bits as the robot facing ``heading`` sees them (ahead east)."""
    out = np.int64(0)
    for i in range(WINDOW_CELLS):
        out |= ((np.int64(window) >> EGO_SOURCES[heading, i]) & 1) << i
    return out


@numba.njit(cache=True, nogil=True, inline="always")
def bearing_sector(rel: float) -> int:
    """The signed bearing ``rel`` (degrees, CCW positive) as one of 8 sectors of 45 degrees,
    0 (180 to 135 to the right) .. 7 (135 to 180 to the left)."""
    return min(max(np.int64(math.floor((rel + 180.0) / 45.0)), 0), 7)


@numba.njit(cache=True, nogil=True, inline="always")
def ego_key(window: int, heading: int, rel: float, distance: float, distance_edges) -> np.int64:  # type: ignore[no-untyped-def]
    """The ``ego`` key of a pose (see the module table)."""
    key = ego_window(window, heading)
    key |= np.int64(rotation_code(rel)) << ROT_SHIFT
    key |= np.int64(level(distance, distance_edges)) << DIST_SHIFT
    key |= np.int64(bearing_sector(rel)) << ANGLE_SHIFT
    return key


@numba.njit(cache=True, nogil=True, inline="always")
def full_key(x: int, y: int, heading: int, gx: int, gy: int, width: int, height: int) -> np.int64:
    """The ``full`` key: goal cell, cell and heading of a ``width`` x ``height`` map."""
    cells = np.int64(width) * np.int64(height)
    goal = np.int64(gy) * width + gx
    cell = np.int64(y) * width + x
    return (goal * cells + cell) * 8 + heading


@numba.njit(cache=True, nogil=True, inline="always")
def encode_sensed(  # type: ignore[no-untyped-def]
    rules,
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
) -> np.int64:
    """The key, under ``rules.kind``, of a state whose bearing ``rel`` and goal ``distance`` are
    already known (the training loop senses them once per step for the key, the SCP and the
    reward). ``window`` is the cell's window bits; ``width``/``height`` the map's size."""
    if rules.kind == Encoder.FULL:
        return full_key(x, y, heading, gx, gy, width, height)
    if rules.kind == Encoder.EGO:
        return ego_key(window, heading, rel, distance, rules.distance_edges)
    if rules.kind == Encoder.EGO_NEAR:
        return ego_key(window, heading, rel, distance, rules.distance_edges) | FAR_BITS
    key = paper_key(window, rel, distance, rules.distance_edges, rules.angle_edges)
    if rules.kind == Encoder.PAPER_HEADING:
        key |= np.int64(heading) << HEADING_SHIFT
    return key


@numba.njit(cache=True, nogil=True, inline="always")
def network_key(  # type: ignore[no-untyped-def]
    rules, view, key: np.int64, x: int, y: int, heading: int, gx: int, gy: int, rel: float, distance: float
) -> np.int64:
    """The paper key (what the network reads) of a state whose key under ``rules.kind`` is
    ``key``: the key itself for ``paper``, its low 32 bits for ``paper-heading``, and for
    ``full`` the paper key computed again from the pose's window in ``view`` (a
    :class:`~qnav.robot.map_arrays.MapView`), bearing ``rel`` and goal ``distance``."""
    if rules.kind == Encoder.PAPER or rules.kind == Encoder.EGO or rules.kind == Encoder.EGO_NEAR:
        return key
    if rules.kind == Encoder.PAPER_HEADING:
        return key & PAPER_BITS
    window = view.windows[view.base + y * view.width + x]
    return paper_key(window, rel, distance, rules.distance_edges, rules.angle_edges)


@numba.njit(cache=True, nogil=True, inline="always")
def write_features(key: np.int64, out: np.ndarray, row: int) -> None:
    """The 28 values of a paper key (see :func:`features`) into ``out[row, :28]``, a 2-D array
    (a row, not a slice, so a loop without reference counts can call it)."""
    rot = (key >> ROT_SHIFT) & 3
    out[row, 0] = rot >> 1
    out[row, 1] = rot & 1
    for i in range(WINDOW_CELLS):
        out[row, 2 + i] = (key >> i) & 1
    out[row, 26] = (key >> DIST_SHIFT) & 7
    out[row, 27] = (key >> ANGLE_SHIFT) & 7


# -- Python views of a key ------------------------------------------------------------------


def _check_has_features(encoder: str | int | Encoder) -> None:
    if Encoder.parse(encoder).spec.paper_mask is None:
        raise ArgumentError("a full-state key has no 28-value form; decode it with describe()")


def features(key: int, encoder: str | Encoder = "paper") -> np.ndarray:
    """The 28 values of a paper key (see :mod:`qnav.learn.state`), ``int8`` of shape ``(28,)``."""
    _check_has_features(encoder)
    key = int(key)
    out = np.empty(N_FEATURES, dtype=np.int8)
    rot = (key >> ROT_SHIFT) & 3
    out[0], out[1] = rot >> 1, rot & 1
    out[2:26] = [(key >> i) & 1 for i in range(WINDOW_CELLS)]
    out[26] = (key >> DIST_SHIFT) & 7
    out[27] = (key >> ANGLE_SHIFT) & 7
    return out


def features_batch(keys: np.ndarray, encoder: str | Encoder = "paper") -> np.ndarray:
    """:func:`features` of many keys at once, shape ``(n, 28)``."""
    _check_has_features(encoder)
    keys = np.asarray(keys, dtype=np.int64)
    out = np.empty((keys.size, N_FEATURES), dtype=np.int8)
    rot = (keys >> ROT_SHIFT) & 3
    out[:, 0], out[:, 1] = rot >> 1, rot & 1
    out[:, 2:26] = (keys[:, None] >> np.arange(WINDOW_CELLS)) & 1
    out[:, 26] = (keys >> DIST_SHIFT) & 7
    out[:, 27] = (keys >> ANGLE_SHIFT) & 7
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
        goal, cell = divmod(key // N_HEADINGS, height * width)
        return {
            "encoder": kind.label,
            "cell": (cell % width, cell // width),
            "heading": key % N_HEADINGS,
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
    }
    if kind in (
        Encoder.EGO,
        Encoder.EGO_NEAR,
    ):  # the window as the robot sees it: ahead is east, left is north
        out["bearing_sector"] = int(f[27])
    else:
        out["angle_level"] = int(f[27])
    if kind is Encoder.PAPER_HEADING:
        out["heading"] = (key >> HEADING_SHIFT) & (N_HEADINGS - 1)
    return out
