"""Giving way among walkers (:mod:`.walking`): how far a robot that has waited too long backs off
the way it came, and how long it then holds still.

A walker the robot waits for may be one it holds in: one that can leave its corridor or room only
through the robot's cell. Backing off lets it out. How far is enough the robot cannot see (a
corridor may be longer than its window), so each give-way at the place of the last doubles the
distance and the hold (binary exponential backoff), as Ethernet's stations do after each
collision.
"""

from __future__ import annotations

from qnav.robot.sensing import WINDOW_RADIUS
from qnav.world.grid import Cell

#: The cells a robot that gives way backs off along the way it came (its window's radius and
#: one: out of the mouth of a corridor it was holding shut).
GIVE_WAY_CELLS = WINDOW_RADIUS + 1
#: How many times giving way again at the same place doubles the cells backed off and the hold
#: (binary exponential backoff): 3 cells and 2 x patience steps at first, at most 48 cells and
#: 32 x patience steps.
GIVE_WAY_DOUBLINGS = 4


def way_back(cells: list[Cell]) -> list[Cell]:
    """The way back along ``cells`` (the cells a robot stood on, the last where it stands now),
    nearest first, with its loops cut out: where the robot came by a cell twice, the way back
    skips what it did in between."""
    back: list[Cell] = []
    at: dict[Cell, int] = {cells[-1]: -1}
    for c in reversed(cells[:-1]):
        if c in at:  # a loop since the robot was here: cut it
            for d in back[at[c] + 1 :]:
                del at[d]
            del back[at[c] + 1 :]
        else:
            at[c] = len(back)
            back.append(c)
    return back


def backoff(cells: list[Cell], times: int, patience: int) -> tuple[list[Cell], int]:
    """``(cells to back off to, nearest first; steps to hold still)`` for a robot that stood on
    ``cells`` (the last where it stands) giving way for the ``times``-th time in a row at one
    place (0: the first), ``patience`` its waits before a way round (:func:`.walking.patience`)."""
    scale = 1 << min(times, GIVE_WAY_DOUBLINGS)
    return way_back(cells)[: scale * GIVE_WAY_CELLS], 2 * patience * scale
