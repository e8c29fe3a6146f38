"""Plain ASCII maps: one text row per grid row, for hand-drawn maps and tests.

Character set:

=========  =====================================
``.``      free cell (a space is free too)
``#``      blocked cell (``@`` also blocked)
``S``      the start: a free cell, at most one
``G``      the goal: a free cell, at most one
=========  =====================================

Lines starting with ``;`` are comments. Blank lines at the top or bottom are dropped; every
remaining row must have the same length (a space is a free cell, so trailing spaces count).
CRLF and old-Mac CR endings and a UTF-8 BOM are fine.
"""

from __future__ import annotations

import os

import numpy as np

from qnav.errors import MapFormatError
from qnav.fileio.reading import read_text
from qnav.fileio.writing import atomic_write_bytes
from qnav.world.grid import Cell, Grid, check_size

ASCII_FREE = frozenset(". SG")
ASCII_BLOCKED = frozenset("#@")


def parse_ascii(text: str, where: str = "<ascii>", name: str | None = None) -> Grid:
    """Parse an ASCII map (see the module docstring) into a :class:`Grid`."""
    rows = [
        r
        for r in text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
        if not r.lstrip().startswith(";")
    ]
    while rows and not rows[0].strip():
        rows.pop(0)
    while rows and not rows[-1].strip():
        rows.pop()
    if not rows:
        raise MapFormatError(f"{where}: file is empty")
    width = len(rows[0])
    check_size(len(rows), width, where)
    free = np.zeros((len(rows), width), dtype=bool)
    marks: dict[str, Cell] = {}
    for y, row in enumerate(rows):
        if len(row) != width:
            raise MapFormatError(f"{where}: row {y} has {len(row)} characters, the first row has {width}")
        for x, ch in enumerate(row):
            if ch in ASCII_FREE:
                free[y, x] = True
                if ch in "SG":
                    if ch in marks:
                        raise MapFormatError(f"{where}: more than one {ch!r} (at {marks[ch]} and {(x, y)})")
                    marks[ch] = (x, y)
            elif ch not in ASCII_BLOCKED:
                raise MapFormatError(
                    f"{where}: unknown character {ch!r} at x={x}, y={y} (expected . # @ S G)"
                )
    stem = name if name is not None else os.path.splitext(os.path.basename(where))[0]
    return Grid(free, name=stem, source=where, start=marks.get("S"), goal=marks.get("G"))


def read_ascii(path: str | os.PathLike[str]) -> Grid:
    """Read an ASCII map file. See :func:`parse_ascii`."""
    return parse_ascii(read_text(path), str(path))


def format_ascii(grid: Grid, start: Cell | None = None, goal: Cell | None = None) -> str:
    """The ASCII text of ``grid``, marking ``start``/``goal`` (default: the grid's own)."""
    chars = np.where(grid.free, ".", "#").astype("<U1")
    for ch, cell in (("S", start or grid.start), ("G", goal or grid.goal)):
        if cell is not None:
            chars[cell[1], cell[0]] = ch
    return "\n".join("".join(row) for row in chars) + "\n"


def write_ascii(grid: Grid, path: str | os.PathLike[str], *, force: bool = False) -> None:
    """Write ``grid`` as an ASCII map (atomically; refuses to overwrite unless ``force``)."""
    atomic_write_bytes(path, format_ascii(grid).encode("ascii"), force=force)
