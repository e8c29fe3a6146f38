"""The entered-pose table of a drive (:mod:`qnav.planners.drive`): int64 pose keys in the
open-addressing hash of :mod:`qnav.robot.hashing` (``seen``, ``EMPTY`` where unused) and their
entry ``counts``, in a
:class:`~qnav.planners.drive.Memory`. A pose key is the cell, the heading and the 5x5 window
seen there, so a live world's poses count with the window the robot acted in.

The same table also counts how often the robot came onto each cell (:func:`cell_key`, keys with
bit 62 set, which no pose key reaches: a pose key is under 2^51 on maps up to 4096 cells a side)
when its drive keeps a cell memory; such a drive needs room for twice the keys."""

from __future__ import annotations

import numba
import numpy as np

from qnav.robot.hashing import EMPTY, probe

__all__ = ["EMPTY", "cell_key", "enter", "entered", "forget", "pose_key"]

#: The bit that marks a cell key (:func:`cell_key`) apart from the pose keys.
_CELL_BIT = np.int64(1) << np.int64(62)


@numba.njit(cache=True, nogil=True, inline="always")
def pose_key(view, x, y, h):  # type: ignore[no-untyped-def]
    """The key of pose ``(x, y, h)``: cell and heading, then the 24 window bits seen there."""
    cell = np.int64(y) * view.width + x
    return ((cell * 8 + h) << 24) | np.int64(view.windows[view.base + cell])


@numba.njit(cache=True, nogil=True, inline="always")
def cell_key(view, x, y):  # type: ignore[no-untyped-def]
    """The key of cell ``(x, y)`` whatever the heading and window: its flat index, bit 62 set."""
    return _CELL_BIT | (np.int64(y) * view.width + x)


@numba.njit(cache=True, nogil=True)
def entered(mem, k: np.int64) -> np.int64:
    """How often the pose ``k`` was entered."""
    i = probe(mem.seen, k)
    return mem.counts[i] if mem.seen[i] == k else np.int64(0)


@numba.njit(cache=True, nogil=True)
def enter(mem, k: np.int64) -> np.int64:
    """Count one more entry of the pose ``k``; returns its entries."""
    i = probe(mem.seen, k)
    mem.seen[i] = k
    mem.counts[i] += 1
    return mem.counts[i]


@numba.njit(cache=True, nogil=True)
def forget(mem, view, n: int) -> None:
    """Empty the entered-pose table of a drive in ``mem`` whose poses are ``mem.poses[:n]`` (all
    entered; the start and every step), clearing only those, once the caller has read them: the
    rows are overwritten with their slots (every slot is found first, then cleared, as clearing
    one could hide another further along its probe chain). For a caller that drives many short
    legs on one table, where clearing all of it every leg would cost more than the legs."""
    poses = mem.poses
    for s in range(n):
        poses[s, 0] = probe(mem.seen, pose_key(view, poses[s, 0], poses[s, 1], poses[s, 2]))
    for s in range(n):
        mem.seen[poses[s, 0]] = EMPTY
        mem.counts[poses[s, 0]] = 0
