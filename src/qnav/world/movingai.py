"""MovingAI benchmark files: ``.map`` grids and ``.scen`` scenario lists.

Format (Sturtevant 2012, movingai.com/benchmarks/formats.html)::

    type octile
    height H
    width W
    map
    <H rows of W characters>

Terrain: ``.`` and ``G`` are free ground; ``@``, ``O`` (out of bounds) and ``T`` (trees) are
blocked. ``S`` (swamp, passable from regular terrain) is free by default and ``W`` (water,
not passable from regular terrain) is blocked by default; both are options, because a
boolean grid cannot express "passable only from the same terrain". CRLF line endings, a
missing final newline, a UTF-8 BOM and spaces or tabs at the end of a row (never terrain, so
dropping them changes nothing) are accepted; each header key may appear once, in any order.

A ``.scen`` file starts with ``version 1`` (or ``version 1.0``) and then has tab-separated
lines: bucket, map name, map width, map height, start x, start y, goal x, goal y, optimal
length. Optimal lengths assume 8-connected octile moves without corner cutting.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path, PurePosixPath

import numpy as np

from qnav.errors import MapFormatError, ScenarioError
from qnav.fileio.reading import read_text
from qnav.fileio.writing import atomic_write_bytes
from qnav.world.grid import Cell, Grid, check_size

FREE_CHARS = frozenset(".G")
BLOCKED_CHARS = frozenset("@OT")


def terrain_table(swamp_free: bool = True, water_free: bool = False) -> np.ndarray:
    """A 256-entry lookup from byte to 1 (free), 0 (blocked) or -1 (not a terrain character)."""
    table = np.full(256, -1, dtype=np.int8)
    for ch in FREE_CHARS:
        table[ord(ch)] = 1
    for ch in BLOCKED_CHARS:
        table[ord(ch)] = 0
    table[ord("S")] = 1 if swamp_free else 0
    table[ord("W")] = 1 if water_free else 0
    return table


def parse_map(
    text: str,
    where: str = "<map>",
    *,
    swamp_free: bool = True,
    water_free: bool = False,
    name: str | None = None,
) -> Grid:
    """Parse the text of a MovingAI ``.map`` file into a :class:`Grid`.

    ``where`` names the file in error messages.
    """
    lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
    header: dict[str, str] = {}
    i = 0
    while i < len(lines) and lines[i].strip().lower() != "map":
        line = lines[i].strip()
        i += 1
        if not line:
            continue
        parts = line.split()
        if len(parts) != 2 or parts[0].lower() not in ("type", "height", "width"):
            raise MapFormatError(
                f"{where}: line {i}: expected a header line 'type octile', 'height H' or "
                f"'width W' before 'map', got {line[:40]!r}"
            )
        if parts[0].lower() in header:
            raise MapFormatError(f"{where}: line {i}: the header repeats '{parts[0].lower()}'")
        header[parts[0].lower()] = parts[1]
    if i == len(lines):
        if not text.strip():
            raise MapFormatError(f"{where}: file is empty")
        raise MapFormatError(f"{where}: no 'map' line ends the header")
    for key in ("type", "height", "width"):
        if key not in header:
            raise MapFormatError(f"{where}: header lacks '{key}'")
    if header["type"].lower() != "octile":
        raise MapFormatError(f"{where}: map type {header['type']!r} is not 'octile'")
    try:
        height, width = int(header["height"]), int(header["width"])
    except ValueError:
        raise MapFormatError(
            f"{where}: height {header['height']!r} and width {header['width']!r} must be integers"
        ) from None
    check_size(height, width, where)
    # Trailing blanks (an editor's, or a copy-paste's) are not terrain; drop them before measuring.
    rows = [row.rstrip(" \t") for row in lines[i + 1 :]]
    while rows and rows[-1] == "":
        rows.pop()
    # Checked before allocating: a header can claim far more rows than the file holds.
    if len(rows) != height:
        raise MapFormatError(f"{where}: header says height {height} but the map has {len(rows)} rows")
    table = terrain_table(swamp_free, water_free)
    free = np.empty((height, width), dtype=bool)
    for r, row in enumerate(rows):
        if len(row) != width:
            raise MapFormatError(
                f"{where}: row {r} (line {i + 2 + r}) has {len(row)} characters, header says width {width}"
            )
        codes = table[np.frombuffer(row.encode("latin-1", errors="replace"), dtype=np.uint8)]
        bad = np.flatnonzero(codes < 0)
        if bad.size:
            c = int(bad[0])
            raise MapFormatError(
                f"{where}: unknown terrain character {row[c]!r} at x={c}, y={r} "
                "(expected one of . G @ O T S W)"
            )
        free[r] = codes == 1
    stem = name if name is not None else _stem(where)
    return Grid(free, name=stem, source=where)


def read_map(path: str | os.PathLike[str], *, swamp_free: bool = True, water_free: bool = False) -> Grid:
    """Read a MovingAI ``.map`` file. See :func:`parse_map`."""
    where = str(path)
    return parse_map(read_text(path), where, swamp_free=swamp_free, water_free=water_free)


def format_map(grid: Grid) -> str:
    """The ``.map`` text of ``grid``: ``.`` for free cells, ``@`` for blocked ones."""
    chars = np.where(grid.free, ord("."), ord("@")).astype(np.uint8)
    body = "\n".join(row.tobytes().decode("ascii") for row in chars)
    return f"type octile\nheight {grid.height}\nwidth {grid.width}\nmap\n{body}\n"


def write_map(grid: Grid, path: str | os.PathLike[str], *, force: bool = False) -> Path:
    """Write ``grid`` as a MovingAI ``.map`` file (atomically; refuses to overwrite unless ``force``)."""
    return atomic_write_bytes(path, format_map(grid).encode("ascii"), force=force)


def _stem(where: str) -> str:
    name = PurePosixPath(where.replace("\\", "/")).name
    return name[: -len(".map")] if name.endswith(".map") else Path(name).stem


@dataclass(frozen=True)
class ScenarioLine:
    """One query of a ``.scen`` file."""

    bucket: int
    map_name: str
    map_width: int
    map_height: int
    start: Cell
    goal: Cell
    optimal_length: float
    line_number: int
    decimals: int = 8

    @property
    def tolerance(self) -> float:
        """How far a computed optimal length may differ from the printed one.

        Half a unit in the last printed decimal (files print 4 to 8) plus a relative 1e-8 for
        the floating-point sums the benchmark's own generator made.
        """
        return 0.5 * 10.0 ** (-self.decimals) + 1e-8 * max(1.0, self.optimal_length)

    @property
    def map_basename(self) -> str:
        """The map name without any folder (``maps/dao/arena.map`` gives ``arena.map``)."""
        return PurePosixPath(self.map_name.replace("\\", "/")).name


#: The most lines a ``.scen`` file may hold (MovingAI's hold a few thousand).
MAX_SCEN_LINES = 1_000_000


def parse_scen(text: str, where: str = "<scen>") -> list[ScenarioLine]:
    """Parse the text of a MovingAI ``.scen`` file."""
    lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")
    first = 0
    while first < len(lines) and not lines[first].strip():
        first += 1
    if first == len(lines):
        raise ScenarioError(f"{where}: file is empty")
    head = lines[first].split()
    if len(head) != 2 or head[0].lower() != "version" or head[1] not in ("1", "1.0"):
        raise ScenarioError(f"{where}: line {first + 1}: expected 'version 1', got {lines[first][:40]!r}")
    out: list[ScenarioLine] = []
    for n in range(first + 1, len(lines)):
        raw = lines[n]
        if not raw.strip():
            continue
        if len(out) == MAX_SCEN_LINES:
            raise ScenarioError(f"{where}: more than the limit of {MAX_SCEN_LINES} scenario lines")
        fields = raw.split("\t")
        if len(fields) != 9:
            fields = raw.split()
        if len(fields) != 9:
            raise ScenarioError(
                f"{where}: line {n + 1}: expected 9 tab-separated fields "
                f"(bucket, map, width, height, start x, start y, goal x, goal y, length), "
                f"got {len(fields)}"
            )
        try:
            ints = [int(f) for f in (fields[0], *fields[2:8])]
            length = float(fields[8])
        except ValueError:
            raise ScenarioError(
                f"{where}: line {n + 1}: fields other than the map name must be numbers, "
                f"got {raw.strip()[:60]!r}"
            ) from None
        if not math.isfinite(length) or length < 0:
            raise ScenarioError(f"{where}: line {n + 1}: optimal length {fields[8]!r} is not valid")
        bucket, w, h, sx, sy, gx, gy = ints
        text_len = fields[8].strip()
        decimals = len(text_len.split(".", 1)[1]) if "." in text_len else 0
        out.append(ScenarioLine(bucket, fields[1].strip(), w, h, (sx, sy), (gx, gy), length, n + 1, decimals))
    return out


def read_scen(path: str | os.PathLike[str]) -> list[ScenarioLine]:
    """Read a MovingAI ``.scen`` file."""
    return parse_scen(read_text(path, error=ScenarioError), str(path))


def check_one_map(lines: Sequence[ScenarioLine], where: str = "<scen>") -> None:
    """Raise :class:`ScenarioError` unless every line names the same map (ignoring folders),
    since the lines are all run on one map."""
    first = lines[0].map_basename if lines else ""
    for line in lines:
        if line.map_basename != first:
            raise ScenarioError(
                f"{where}: line {line.line_number}: names the map {line.map_basename}, but line "
                f"{lines[0].line_number} names {first}; a .scen file must use one map"
            )


def check_scen_fits(lines: Sequence[ScenarioLine], grid: Grid, where: str = "<scen>") -> None:
    """Raise :class:`ScenarioError` unless every line's map size, start and goal fit ``grid``."""
    for line in lines:
        if (line.map_width, line.map_height) != (grid.width, grid.height):
            raise ScenarioError(
                f"{where}: line {line.line_number}: map size {line.map_width}x{line.map_height} "
                f"disagrees with the map {grid.name} ({grid.width}x{grid.height})"
            )
        for label, cell in (("start", line.start), ("goal", line.goal)):
            if not grid.is_free(cell):
                raise ScenarioError(
                    f"{where}: line {line.line_number}: {label} {cell} is blocked or outside "
                    f"the map {grid.name}"
                )


def format_scen(lines: Sequence[ScenarioLine]) -> str:
    """The ``.scen`` text of ``lines`` (lengths with 8 decimals, as the benchmark prints them)."""
    rows = ["version 1"]
    for s in lines:
        rows.append(
            f"{s.bucket}\t{s.map_name}\t{s.map_width}\t{s.map_height}\t"
            f"{s.start[0]}\t{s.start[1]}\t{s.goal[0]}\t{s.goal[1]}\t{s.optimal_length:.8f}"
        )
    return "\n".join(rows) + "\n"
