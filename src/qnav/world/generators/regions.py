"""What every map kind shares: the size check it starts with and the cut to one free region it
ends with, and the connectivity tests behind them. Arrays are ``(H, W)`` bool, ``True`` free.
"""

from __future__ import annotations

import numpy as np

from qnav.errors import ArgumentError
from qnav.world.components import free_regions
from qnav.world.grid import Cell, Grid, check_size


def connected(free: np.ndarray, a: Cell, b: Cell, corner_cutting: bool = False) -> bool:
    """True if free cells ``a`` and ``b`` are joined by a legal path on ``free`` (H, W)."""
    if not (free[a[1], a[0]] and free[b[1], b[0]]):
        return False
    labels, _ = free_regions(free, corner_cutting)
    return bool(labels[a[1], a[0]] == labels[b[1], b[0]])


def largest_component(free: np.ndarray, corner_cutting: bool = False) -> np.ndarray:
    """``free`` with every cell outside its largest connected free region blocked."""
    labels, n = free_regions(free, corner_cutting)
    if n <= 1:
        return free.copy()
    sizes = np.bincount(labels.ravel())
    sizes[0] = 0
    return labels == int(np.argmax(sizes))


def require_size(kind: str, width: int, height: int, min_width: int, min_height: int) -> None:
    """Refuse a ``width`` x ``height`` map smaller than ``min_width`` x ``min_height`` for ``kind``."""
    for value, label in ((width, "width"), (height, "height")):
        if isinstance(value, bool) or not isinstance(value, int | np.integer):
            raise ArgumentError(f"{kind}: {label} {value!r} must be an integer")
    if width < min_width or height < min_height:
        raise ArgumentError(
            f"{kind}: size {width}x{height} is too small; this kind needs at least {min_width}x{min_height}"
        )
    check_size(int(height), int(width), kind)


def one_region(free: np.ndarray, kind: str, width: int, height: int, seed: int, source: str) -> Grid:
    """``free`` (H, W) cut to its largest 4-connected free region, as a Grid named
    ``KIND-WxH-sSEED``; refused if fewer than two free cells remain (no start and goal fit)."""
    free = largest_component(free)
    if np.count_nonzero(free) < 2:
        raise ArgumentError(f"{kind}: size {width}x{height} with these settings leaves under 2 free cells")
    return Grid(free, name=f"{kind}-{width}x{height}-s{seed}", source=source)
