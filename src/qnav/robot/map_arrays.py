"""Maps packed into flat arrays for the compiled move rules and the training loop.

The state is local, so one Q-table can learn from many maps; the loop picks a map per episode.
For each map this holds, per cell, the legal-forward bits (:func:`qnav.robot.motion.move_masks`)
and the 24 window bits (:func:`qnav.robot.sensing.window_masks`), both computed once, and the
free cells grouped by connected region so that a random start and goal are always joined.

The compiled rules (:mod:`qnav.robot.kinematics`, :mod:`qnav.learn.transition`) read one map
through a :class:`MapView`: its two flat arrays and where the map sits in them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from qnav.errors import ArgumentError
from qnav.robot.motion import move_masks
from qnav.robot.sensing import window_masks
from qnav.world.components import free_regions
from qnav.world.grid import Grid


class MapView(NamedTuple):
    """One map as the compiled rules read it: cell ``(x, y)`` is entry ``base + y * width + x``
    of ``moves`` (``uint8``, bit ``h`` set when forward along heading ``h`` is legal) and of
    ``windows`` (``uint32``, the 24 window bits). ``height`` is the map's row count."""

    moves: np.ndarray
    windows: np.ndarray
    base: int
    width: int
    height: int


@dataclass
class MapSet:
    """Flat arrays over ``n`` maps. Cell ``(x, y)`` of map ``m`` is entry ``offset[m] + y*width[m] + x``.

    ``free`` lists every free cell (as its index within its map) that has at least one other
    free cell in its region, map by map and region by region; ``free_offset[m]:free_offset[m+1]``
    is map ``m``'s slice and ``region_start``/``region_end`` give, per entry, its region's slice.
    """

    grids: list[Grid]
    moves: np.ndarray  # uint8, all cells of all maps
    windows: np.ndarray  # uint32
    offset: np.ndarray  # int64 [n]
    width: np.ndarray  # int64 [n]
    height: np.ndarray  # int64 [n]
    free: np.ndarray  # int64
    free_offset: np.ndarray  # int64 [n + 1]
    region_start: np.ndarray  # int64, aligned with free
    region_end: np.ndarray  # int64

    @classmethod
    def build(cls, grids: Sequence[Grid], corner_cutting: bool = False) -> MapSet:
        """Pack ``grids``; each must have two joined free cells, else :class:`ArgumentError`."""
        if not grids:
            raise ArgumentError("training needs at least one map")
        moves, windows, free, rs, re = [], [], [], [], []
        offset, free_offset = [0], [0]
        for g in grids:
            moves.append(move_masks(g.free, corner_cutting).ravel())
            windows.append(window_masks(g.free).ravel())
            labels, _ = free_regions(g.free, corner_cutting)
            flat = labels.ravel()
            cells = np.flatnonzero(flat)
            lab = flat[cells]
            order = np.argsort(lab, kind="stable")
            cells, lab = cells[order], lab[order]
            _, counts = np.unique(lab, return_counts=True)
            keep = np.repeat(counts >= 2, counts)
            if not keep.any():
                raise ArgumentError(f"map {g.name}: no two free cells are joined, so no episode can start")
            base = free_offset[-1]
            cells, lab = cells[keep], lab[keep]
            _, first, counts = np.unique(lab, return_index=True, return_counts=True)
            starts = np.repeat(first, counts) + base
            free.append(cells)
            rs.append(starts)
            re.append(starts + np.repeat(counts, counts))
            free_offset.append(base + len(cells))
            offset.append(offset[-1] + g.free.size)
        return cls(
            grids=list(grids),
            moves=np.concatenate(moves),
            windows=np.concatenate(windows),
            offset=np.array(offset[:-1], dtype=np.int64),
            width=np.array([g.width for g in grids], dtype=np.int64),
            height=np.array([g.height for g in grids], dtype=np.int64),
            free=np.concatenate(free).astype(np.int64),
            free_offset=np.array(free_offset, dtype=np.int64),
            region_start=np.concatenate(rs).astype(np.int64),
            region_end=np.concatenate(re).astype(np.int64),
        )

    def __len__(self) -> int:
        return len(self.grids)

    def view(self, m: int = 0) -> MapView:
        """Map ``m`` as a :class:`MapView` over this set's arrays (no copy)."""
        return MapView(self.moves, self.windows, int(self.offset[m]), int(self.width[m]), int(self.height[m]))
