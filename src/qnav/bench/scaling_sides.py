"""The map sides the scaling bench (:mod:`.scaling`) measures by default, and the check of a
user's: apart from the bench, so ``qnav bench --help`` offers them without importing it."""

from __future__ import annotations

from collections.abc import Sequence

from qnav.errors import ArgumentError

DEFAULT_SIDES = (16, 32, 64, 128, 256, 512)
MIN_SIDE = 8
MAX_SIDE = 4096


def check_sides(sides: Sequence[int]) -> list[int]:
    """The distinct ``sides`` in increasing order; refuses sides outside [8, 4096] or fewer than
    two distinct sides (a growth exponent needs two points)."""
    bad = [s for s in sides if not MIN_SIDE <= s <= MAX_SIDE]
    if bad:
        raise ArgumentError(
            f"--sides: {', '.join(map(str, bad))} not in [{MIN_SIDE}, {MAX_SIDE}] cells a side"
        )
    out = sorted(set(sides))
    if len(out) < 2:
        raise ArgumentError("--sides: give at least two different sides to fit a growth exponent")
    return out
