"""Seeded building floors: the ``rooms`` kind, rooms with doors (an office or a house).

Every random choice flows from ``seed`` through :func:`numpy.random.default_rng`. Coordinates
are ``(x, y)`` = (column, row) as on :class:`~qnav.world.grid.Grid`; arrays are ``(H, W)``.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from qnav.errors import ArgumentError
from qnav.world.generators.regions import one_region, require_size
from qnav.world.grid import Grid

#: A rectangle of cells ``(x, y, w, h)``: columns ``x..x+w-1``, rows ``y..y+h-1``.
Rect = tuple[int, int, int, int]

#: The chance that a room which could be split further, but need not be, is split anyway:
#: some rooms stay large, so sizes vary between ``min_room`` and ``max_room``.
_EXTRA_SPLIT = 0.35
#: The widest door; a wall shared along at least this many cells gets a second door by chance.
_MAX_DOOR = 3
_TWO_DOORS_FROM = 2 * _MAX_DOOR + 3


@dataclass(frozen=True)
class RoomLayout:
    """A rooms floor before it becomes a Grid: ``free`` and ``doors`` are ``(H, W)`` bool arrays
    (``doors`` marks the free cells cut through walls), ``rooms`` the room rectangles."""

    free: np.ndarray
    doors: np.ndarray
    rooms: tuple[Rect, ...]


def room_layout(
    width: int,
    height: int,
    seed: int = 0,
    *,
    min_room: int = 6,
    max_room: int | None = None,
    border: bool = True,
    furniture: float = 0.3,
) -> RoomLayout:
    """Split the floor recursively into rooms ``min_room`` cells a side or more, walls one cell
    thick, and cut 1-2 doors of width 1..3 in every wall two rooms share.

    A room is split while its longer side exceeds ``max_room`` (default: a third of the shorter
    map side, between ``2*min_room+1`` and 20, so a small map still gets four rooms), and by
    chance while it can be. ``furniture`` is the share of rooms that get one block (at most 3x3)
    two cells in from their walls, so the ring along the walls keeps every door reachable.
    """
    if min_room < 3:
        raise ArgumentError(f"rooms: min_room {min_room} must be at least 3")
    if not 0.0 <= furniture <= 1.0:
        raise ArgumentError(f"rooms: furniture {furniture} must be in [0, 1]")
    b = 1 if border else 0
    smallest = 2 * min_room + 1 + 2 * b
    require_size("rooms", width, height, smallest, smallest)
    if max_room is None:
        max_room = min(20, max(2 * min_room + 1, min(width, height) // 3))
    if max_room < min_room:
        raise ArgumentError(f"rooms: max_room {max_room} must be at least min_room {min_room}")
    rng = np.random.default_rng(seed)
    free = np.zeros((height, width), dtype=bool)
    free[b : height - b, b : width - b] = True
    rooms = _split(free, (b, b, width - 2 * b, height - 2 * b), min_room, max_room, rng)
    doors = np.zeros_like(free)
    _cut_doors(rooms, free, doors, rng)
    for x, y, w, h in rooms:
        if w >= 6 and h >= 6 and rng.random() < furniture:
            bw, bh = int(rng.integers(1, min(3, w - 5) + 1)), int(rng.integers(1, min(3, h - 5) + 1))
            fx = x + 2 + int(rng.integers(0, w - 4 - bw + 1))
            fy = y + 2 + int(rng.integers(0, h - 4 - bh + 1))
            free[fy : fy + bh, fx : fx + bw] = False
    return RoomLayout(free, doors, tuple(rooms))


def _split(
    free: np.ndarray, whole: Rect, min_room: int, max_room: int, rng: np.random.Generator
) -> list[Rect]:
    """Split ``whole`` into rooms, drawing each dividing wall into ``free`` (in place)."""
    rooms: list[Rect] = []
    todo = [whole]
    while todo:
        x, y, w, h = todo.pop()
        axes = [a for a, side in (("x", w), ("y", h)) if side >= 2 * min_room + 1]
        must = max(w, h) > max_room
        if not axes or not (must or rng.random() < _EXTRA_SPLIT):
            rooms.append((x, y, w, h))
            continue
        if len(axes) == 2 and w != h:
            axes = ["x" if w > h else "y"]
        axis = axes[int(rng.integers(len(axes)))]
        side = w if axis == "x" else h
        k = int(rng.integers(min_room, side - min_room))  # cells before the wall
        if axis == "x":
            free[y : y + h, x + k] = False
            todo += [(x, y, k, h), (x + k + 1, y, w - k - 1, h)]
        else:
            free[y + k, x : x + w] = False
            todo += [(x, y, w, k), (x, y + k + 1, w, h - k - 1)]
    return rooms


def _cut_doors(rooms: list[Rect], free: np.ndarray, doors: np.ndarray, rng: np.random.Generator) -> None:
    """Cut doors (in place) in the wall of every two rooms that share one."""
    r = np.array(rooms)
    x, y, w, h = r[:, 0], r[:, 1], r[:, 2], r[:, 3]
    for i in range(len(rooms)):
        # j right of i: i's right wall column is x_i + w_i and j starts just past it.
        for j in np.nonzero(x == x[i] + w[i] + 1)[0]:
            lo, hi = max(y[i], y[j]), min(y[i] + h[i], y[j] + h[j])
            for start, width in _doors(int(lo), int(hi), rng):
                free[start : start + width, x[i] + w[i]] = doors[start : start + width, x[i] + w[i]] = True
        for j in np.nonzero(y == y[i] + h[i] + 1)[0]:
            lo, hi = max(x[i], x[j]), min(x[i] + w[i], x[j] + w[j])
            for start, width in _doors(int(lo), int(hi), rng):
                free[y[i] + h[i], start : start + width] = doors[y[i] + h[i], start : start + width] = True


def _doors(lo: int, hi: int, rng: np.random.Generator) -> list[tuple[int, int]]:
    """``(start, width)`` of the doors in a shared wall stretch ``lo..hi-1`` (none if empty)."""
    if hi - lo < 1:
        return []
    count = 2 if hi - lo >= _TWO_DOORS_FROM and rng.random() < 0.5 else 1
    edges = np.linspace(lo, hi, count + 1).astype(int)
    out = []
    for i, (a, z) in enumerate(itertools.pairwise(edges)):
        z -= int(i < count - 1)  # a wall cell between two doors, so each stays 1..3 wide
        width = int(rng.integers(1, min(_MAX_DOOR, z - a) + 1))
        out.append((int(rng.integers(a, z - width + 1)), width))
    return out


def rooms(
    width: int,
    height: int,
    seed: int = 0,
    *,
    min_room: int = 6,
    max_room: int | None = None,
    border: bool = True,
    furniture: float = 0.3,
) -> Grid:
    """An office or house floor of rooms joined by doors; see :func:`room_layout`."""
    layout = room_layout(
        width, height, seed, min_room=min_room, max_room=max_room, border=border, furniture=furniture
    )
    source = f"rooms({width}x{height}, min_room={min_room}, seed={seed}): {len(layout.rooms)} rooms"
    return one_region(layout.free, "rooms", width, height, seed, source)
