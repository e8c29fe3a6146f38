"""One moving obstacle: its kind, block and motion settings at ``t = 0``, each checked.

A schedule of them, and how they move as a run goes on, is :mod:`qnav.world.obstacle_schedule`.
Cells are ``(x, y)`` = (column, row) with ``(0, 0)`` top-left; ``span``, ``on``, ``off`` and
``phase`` count cells or ticks as that module explains.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from qnav.errors import ArgumentError
from qnav.world.grid import Cell, as_cell

#: The obstacle kinds.
OBSTACLE_KINDS = ("blink", "walk", "patrol")
#: The largest block side, in cells.
MAX_BLOCK = 4


def checked_pair(value: object, name: str, form: str) -> tuple[int, int]:
    """``value`` as a pair of ints (see :func:`~qnav.world.grid.as_cell`), else
    :class:`ArgumentError` naming ``name`` and the expected ``form``."""
    try:
        return as_cell(value, name)
    except ArgumentError:
        raise ArgumentError(f"{name} {value!r} must be a pair {form} of integers") from None


def checked_int(value: object, name: str, low: int, high: int | None = None) -> int:
    """``value`` as an int in ``[low, high]``, else :class:`ArgumentError` naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise ArgumentError(f"{name} {value!r} must be an integer")
    v = int(value)
    if v < low or (high is not None and v > high):
        bound = f">= {low}" if high is None else f"in {low}..{high}"
        raise ArgumentError(f"{name} {v} must be {bound}")
    return v


@dataclass(frozen=True)
class Obstacle:
    """One dynamic obstacle at ``t = 0``.

    Attributes:
        kind: ``"blink"``, ``"walk"`` or ``"patrol"``.
        cell: the top-left cell ``(x, y)`` of its block at ``t = 0``.
        size: ``(width, height)`` of the block in cells.
        axis: ``patrol``: the unit step ``(dx, dy)`` it moves along; ``(0, 0)`` otherwise.
        span: ``patrol``: cells either side of ``cell`` it travels (>= 1); ``walk``: how far
            (Chebyshev, cells) it may stray from ``cell`` (0: it stays put); 0 for ``blink``.
        direction: ``patrol``: +1 or -1, which way along ``axis`` it sets off (ignored otherwise).

    Every field is checked: a fault raises :class:`~qnav.errors.ArgumentError` naming it.
        on, off: ``blink``: ticks present and ticks absent per cycle.
        phase: ``blink``: ticks of the cycle already spent at ``t = 0`` (present while
            ``phase < on``).
    """

    kind: str
    cell: Cell
    size: tuple[int, int] = (1, 1)
    axis: tuple[int, int] = (0, 0)
    span: int = 0
    direction: int = 1
    on: int = 1
    off: int = 1
    phase: int = 0

    def __post_init__(self) -> None:
        if not isinstance(self.kind, str) or self.kind not in OBSTACLE_KINDS:
            raise ArgumentError(f"obstacle kind {self.kind!r} is not one of {', '.join(OBSTACLE_KINDS)}")
        object.__setattr__(self, "cell", as_cell(self.cell, "obstacle cell"))
        w, h = checked_pair(self.size, "obstacle size", "(width, height)")
        w = checked_int(w, "obstacle size (width)", 1, MAX_BLOCK)
        h = checked_int(h, "obstacle size (height)", 1, MAX_BLOCK)
        object.__setattr__(self, "size", (w, h))
        axis = checked_pair(self.axis, "obstacle axis", "(dx, dy)")
        span = checked_int(self.span, "obstacle span", 0)
        checked_int(self.on, "obstacle on", 1)
        checked_int(self.off, "obstacle off", 1)
        checked_int(self.phase, "obstacle phase", 0, self.on + self.off - 1)
        direction = self.direction
        if (
            isinstance(direction, bool)
            or not isinstance(direction, int | np.integer)
            or direction not in (1, -1)
        ):
            raise ArgumentError(f"obstacle direction {direction!r} must be 1 or -1")
        direction = int(direction)
        if self.kind == "patrol":
            if axis not in ((1, 0), (0, 1), (-1, 0), (0, -1)):
                raise ArgumentError(
                    f"obstacle axis {self.axis!r} must be a unit step like (1, 0) for a patrol"
                )
            if span < 1:
                raise ArgumentError(f"obstacle span {span} must be >= 1 for a patrol (cells either side)")
        elif axis != (0, 0):
            raise ArgumentError(
                f"obstacle axis {self.axis!r} must be (0, 0) for a {self.kind} (only a patrol has one)"
            )
        if self.kind == "blink" and span:
            raise ArgumentError(f"obstacle span {span} must be 0 for a blink (it does not move)")
        object.__setattr__(self, "axis", axis)
        object.__setattr__(self, "span", span)
        object.__setattr__(self, "direction", direction)

    def cells_at(self, cell: Cell) -> list[Cell]:
        """The cells its block covers with its top-left at ``cell``."""
        x0, y0 = cell
        return [(x0 + i, y0 + j) for j in range(self.size[1]) for i in range(self.size[0])]

    def to_dict(self) -> dict[str, Any]:
        return {
            "kind": self.kind,
            "cell": list(self.cell),
            "size": list(self.size),
            "axis": list(self.axis),
            "span": self.span,
            "direction": self.direction,
            "on": self.on,
            "off": self.off,
            "phase": self.phase,
        }
