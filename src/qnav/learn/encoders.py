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
=================  =====================================================  ====================

The network always reads the 28 values of a *paper* key (:func:`features`); :func:`network_key`
gives the paper key of a state under any encoder. To add an encoder: a member of
:class:`Encoder`, an entry in :data:`ENCODERS`, and its branch in :func:`encode_sensed` and
:func:`network_key`, all in this module.

The compiled functions take ``rules``: any namedtuple with fields ``kind`` (an :class:`Encoder`
value), ``distance_edges`` and ``angle_edges`` (arrays or tuples of 5 thresholds), such as
:class:`qnav.learn.dynamics.Rules`, and ``view``: a :class:`qnav.robot.maps.MapView`.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum
from typing import NamedTuple

import numba
import numpy as np

from qnav.errors import ArgumentError
from qnav.robot.sensing import WINDOW_CELLS

N_FEATURES = 28

# Bit layout of a paper key (see the module table); a paper-heading key adds the heading above.
ROT_SHIFT = 24
DIST_SHIFT = 26
ANGLE_SHIFT = 29
HEADING_SHIFT = 32
#: The paper key's bits within a paper-heading key.
PAPER_BITS = np.int64((1 << HEADING_SHIFT) - 1)


class Encoder(IntEnum):
    """Which state key the learner uses (the value is what the compiled code tests)."""

    PAPER = 0
    PAPER_HEADING = 1
    FULL = 2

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
        key_bits: how many low bits of the key are used (``None``: the key depends on the map size).
        network_inputs: True when the network can read states of this encoder (through
            :func:`network_key`); False when no 28-value form exists for its keys alone.
        paper_mask: the bits of a key that are its paper key, when they are (else ``None``).
        description: one line for help texts.
    """

    key_bits: int | None
    network_inputs: bool
    paper_mask: int | None
    description: str


#: The registry: every encoder's entry.
ENCODERS: dict[Encoder, EncoderSpec] = {
    Encoder.PAPER: EncoderSpec(32, True, int(PAPER_BITS), "the paper's 28 values in 32 bits"),
    Encoder.PAPER_HEADING: EncoderSpec(
        35, True, int(PAPER_BITS), "the paper key plus the heading (which window cell is ahead)"
    ),
    Encoder.FULL: EncoderSpec(None, True, None, "cell + heading + goal: a fully observed state"),
}


class Keying(NamedTuple):
    """The least a key needs: the encoder and the quantisation thresholds (see the module docstring)."""

    kind: int
    distance_edges: np.ndarray
    angle_edges: np.ndarray


# -- compiled ---------------------------------------------------------------------------------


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
def paper_key(window: int, rel: float, distance: float, distance_edges, angle_edges) -> np.int64:  # type: ignore[no-untyped-def]
    """The paper key of a pose with ``window`` bits, bearing ``rel`` degrees and goal ``distance``."""
    key = np.int64(window)
    key |= np.int64(rotation_code(rel)) << ROT_SHIFT
    key |= np.int64(level(distance, distance_edges)) << DIST_SHIFT
    key |= np.int64(level(abs(rel), angle_edges)) << ANGLE_SHIFT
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
    :class:`~qnav.robot.maps.MapView`), bearing ``rel`` and goal ``distance``."""
    if rules.kind == Encoder.PAPER:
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
    if Encoder.parse(encoder) is Encoder.FULL:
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
