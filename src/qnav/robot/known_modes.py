"""What the robot may know of its map at the start, and how far it senses: the modes
(``--known full|sensed``), the sensing window's radius and their checks.

Kept free of compiled code and of the planners, so the command line can offer and check these
options without importing numba (``qnav plan --help`` answers at once); :mod:`.knowledge` and
:mod:`.sensing` hold the compiled sensing itself and re-export these names.
"""

from __future__ import annotations

import numpy as np

from qnav.errors import ArgumentError

#: The paper's sensing window: 5x5 cells around the robot (radius 2).
WINDOW_RADIUS = 2
#: What the robot may know of the map at the start: everything, or nothing.
KNOWN_MODES = ("full", "sensed")
#: The widest sensing window taken (a radius beyond it covers any map qnav reads anyway).
MAX_SENSE_RADIUS = 4096


def check_known(mode: str) -> str:
    """``mode`` if it is one of :data:`KNOWN_MODES`, else :class:`ArgumentError` naming them."""
    if mode not in KNOWN_MODES:
        raise ArgumentError(f"known {mode!r} is not one of {', '.join(KNOWN_MODES)}")
    return mode


def check_radius(radius: int) -> int:
    """``radius`` as an int if it is a whole number in ``1..MAX_SENSE_RADIUS``, else
    :class:`ArgumentError` (a radius of 0 would let the robot step into cells it never saw)."""
    if isinstance(radius, bool) or not isinstance(radius, int | np.integer):
        raise ArgumentError(f"sense radius {radius!r} must be a whole number of cells")
    if not 1 <= radius <= MAX_SENSE_RADIUS:
        raise ArgumentError(f"sense radius {radius} must be in 1..{MAX_SENSE_RADIUS}")
    return int(radius)
