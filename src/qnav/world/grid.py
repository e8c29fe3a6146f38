"""The occupancy grid every planner and learner works on.

Coordinates follow the MovingAI benchmark: a cell is ``(x, y) = (column, row)`` with ``(0, 0)``
at the top-left and ``y`` growing downward. Maps that come from ROS also carry a metric frame
(``resolution`` in metres per cell and the ``origin`` pose of the *lower-left* cell), and
:meth:`Grid.cell_to_world` / :meth:`Grid.world_to_cell` convert between the two.
"""

from __future__ import annotations

import hashlib
import math
import os
from dataclasses import dataclass, field

import numpy as np

from qnav.errors import ArgumentError, InvalidPose, MapFormatError

Cell = tuple[int, int]
"""A grid cell as ``(x, y)`` = (column, row), ``(0, 0)`` top-left."""

#: Refuse maps with more cells than this before allocating anything (about 268 M cells).
MAX_CELLS = 1 << 28
#: Working memory a map needs per cell while it is loaded and planned on (its masks, the
#: float occupancy of an image, a planner's per-cell arrays); compared with the free memory.
BYTES_PER_CELL = 48
#: The robot's headings on a grid: 8, one every 45 degrees (:mod:`qnav.robot.headings` names them).
N_GRID_HEADINGS = 8
HEADING_STEP = 2 * math.pi / N_GRID_HEADINGS


def as_cell(value: object, name: str = "cell") -> Cell:
    """``value`` as a cell ``(x, y)`` of Python ints, or :class:`ArgumentError` naming ``name``.

    A cell is a sequence of exactly two integers (Python or numpy ints); strings, bools, floats
    (even whole ones: a truncated 14.9 would be another cell) and anything else are refused.
    Only the form is checked, not whether the cell lies on a map (see :meth:`Grid.require_free`).
    """
    if isinstance(value, str | bytes) or not hasattr(value, "__len__") or not hasattr(value, "__getitem__"):
        raise ArgumentError(f"{name} {value!r} must be a cell (x, y) of two integers")
    if len(value) != 2:  # type: ignore[arg-type]
        raise ArgumentError(
            f"{name} {value!r} must be a cell (x, y) of two integers, not {len(value)} values"
        )  # type: ignore[arg-type]
    x, y = value[0], value[1]  # type: ignore[index]
    for v in (x, y):
        if isinstance(v, bool | np.bool_) or not isinstance(v, int | np.integer):
            raise ArgumentError(f"{name} {value!r} must be a cell (x, y) of two integers")
    return (int(x), int(y))


def available_memory() -> int | None:
    """Bytes of memory the machine can still give (Linux ``MemAvailable``), or ``None``."""
    try:
        with open("/proc/meminfo", "rb") as fh:
            for line in fh:
                if line.startswith(b"MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def check_size(height: int, width: int, where: str) -> None:
    """Raise :class:`MapFormatError` unless ``height`` x ``width`` is a sane map size: positive,
    at most :data:`MAX_CELLS` cells, and at :data:`BYTES_PER_CELL` bytes a cell within the
    memory the machine has free (so a map too big for this machine is one line, not a crash)."""
    if height <= 0 or width <= 0:
        raise MapFormatError(f"{where}: map size {width}x{height} must be positive")
    cells = height * width
    if cells > MAX_CELLS:
        raise MapFormatError(f"{where}: map size {width}x{height} exceeds the limit of {MAX_CELLS} cells")
    free = available_memory()
    if free is not None and cells * BYTES_PER_CELL > free:
        raise MapFormatError(
            f"{where}: map size {width}x{height} needs about {cells * BYTES_PER_CELL >> 20} MiB "
            f"({BYTES_PER_CELL} bytes a cell) and this machine has {free >> 20} MiB free"
        )


@dataclass(frozen=True, eq=False)
class Grid:
    """An occupancy grid: which cells a robot may stand on.

    Attributes:
        free: ``bool`` array of shape ``(height, width)``; ``free[y, x]`` is True for a free cell.
            Read-only. Everything outside the array counts as blocked.
        name: short name, e.g. the file's stem or ``"arena"``.
        source: where the map came from (a path, ``builtin:NAME`` or a generator description).
        resolution: metres per cell, when the format has it (ROS maps), else ``None``.
        origin: ``(x, y, yaw)`` in metres and radians of the lower-left cell's outer corner in the
            map frame (the ROS convention), else ``None``.
        unknown: optional ``bool`` array like ``free`` marking cells whose occupancy is unknown
            (ROS trinary maps). Unknown cells are blocked in ``free`` unless the loader was told
            otherwise; the mask is kept so writers can round-trip it.
        start, goal: an optional start and goal cell stored in the map file (ASCII maps).
    """

    free: np.ndarray
    name: str = "grid"
    source: str = ""
    resolution: float | None = None
    origin: tuple[float, float, float] | None = None
    unknown: np.ndarray | None = None
    start: Cell | None = None
    goal: Cell | None = None
    _digest: list[str] = field(default_factory=list, repr=False, compare=False)

    def __post_init__(self) -> None:
        free = np.ascontiguousarray(self.free, dtype=bool)
        if free.ndim != 2:
            raise MapFormatError(f"{self.name}: occupancy array must be 2-D, got {free.ndim}-D")
        check_size(free.shape[0], free.shape[1], self.name)
        free.setflags(write=False)
        object.__setattr__(self, "free", free)
        if self.unknown is not None:
            unknown = np.ascontiguousarray(self.unknown, dtype=bool)
            if unknown.shape != free.shape:
                raise MapFormatError(f"{self.name}: unknown mask shape differs from the map")
            unknown.setflags(write=False)
            object.__setattr__(self, "unknown", unknown)
        if self.resolution is not None and not (self.resolution > 0 and math.isfinite(self.resolution)):
            raise MapFormatError(f"{self.name}: resolution must be a positive number")
        for label in ("start", "goal"):
            cell = getattr(self, label)
            if cell is not None:
                self.require_free(cell, label)

    # -- shape ------------------------------------------------------------------------------
    @property
    def height(self) -> int:
        """Number of rows."""
        return int(self.free.shape[0])

    @property
    def width(self) -> int:
        """Number of columns."""
        return int(self.free.shape[1])

    @property
    def shape(self) -> tuple[int, int]:
        """``(height, width)``, as numpy orders it."""
        return (self.height, self.width)

    @property
    def free_count(self) -> int:
        """Number of free cells."""
        return int(np.count_nonzero(self.free))

    # -- queries ----------------------------------------------------------------------------
    def in_bounds(self, cell: Cell) -> bool:
        """True if ``cell`` lies inside the grid."""
        x, y = cell
        return 0 <= x < self.width and 0 <= y < self.height

    def is_free(self, cell: Cell) -> bool:
        """True if ``cell`` is inside the grid and free (outside counts as blocked)."""
        x, y = cell
        return 0 <= x < self.width and 0 <= y < self.height and bool(self.free[y, x])

    def require_free(self, cell: Cell, label: str = "cell") -> Cell:
        """Return ``cell`` as ints, or raise :class:`InvalidPose` naming ``label`` and the fault."""
        x, y = int(cell[0]), int(cell[1])
        if not self.in_bounds((x, y)):
            raise InvalidPose(
                f"{label} ({x},{y}) is outside the map {self.name} "
                f"({self.width}x{self.height}; x in 0..{self.width - 1}, y in 0..{self.height - 1})"
            )
        if not self.free[y, x]:
            near = self.nearest_free((x, y))
            hint = f"; the nearest free cell is {near[0]},{near[1]}" if near is not None else ""
            raise InvalidPose(f"{label} ({x},{y}) is on a blocked cell of the map {self.name}{hint}")
        return (x, y)

    def nearest_free(self, cell: Cell) -> Cell | None:
        """The free cell nearest ``cell`` (Euclidean, ties to the lowest row then column), or
        ``None`` on a map without one."""
        free = self.free_cells()
        if not len(free):
            return None
        d2 = (free[:, 0] - cell[0]) ** 2 + (free[:, 1] - cell[1]) ** 2
        x, y = free[int(np.argmin(d2))]
        return (int(x), int(y))

    def free_cells(self) -> np.ndarray:
        """All free cells as an ``int`` array of shape ``(n, 2)`` holding ``(x, y)`` rows."""
        ys, xs = np.nonzero(self.free)
        return np.stack([xs, ys], axis=1)

    def digest(self) -> str:
        """SHA-256 of the occupancy (shape and cells), to name a map in model files and results."""
        if not self._digest:
            h = hashlib.sha256(f"{self.height}x{self.width}:".encode())
            h.update(np.packbits(self.free).tobytes())
            self._digest.append(h.hexdigest())
        return self._digest[0]

    def with_free(self, free: np.ndarray, **changes: object) -> Grid:
        """A copy with another occupancy array (same metadata unless ``changes`` say otherwise)."""
        fields = {
            "name": self.name,
            "source": self.source,
            "resolution": self.resolution,
            "origin": self.origin,
            "unknown": None,
            "start": None,
            "goal": None,
        }
        fields.update(changes)
        return Grid(free, **fields)  # type: ignore[arg-type]

    # -- metric frame -----------------------------------------------------------------------
    def _frame(self) -> tuple[float, float, float, float]:
        if self.resolution is None:
            raise MapFormatError(
                f"{self.name}: the map has no metric frame (resolution and origin); use cells"
            )
        ox, oy, yaw = self.origin if self.origin is not None else (0.0, 0.0, 0.0)
        return self.resolution, ox, oy, yaw

    def cell_to_world(self, cell: Cell) -> tuple[float, float]:
        """The centre of ``cell`` in metres in the map frame.

        Row 0 is the top of the image, so the lower-left cell is ``(0, height - 1)`` and sits at
        ``origin``; world ``y`` grows upward. A non-zero origin yaw rotates the grid about the origin.
        """
        res, ox, oy, yaw = self._frame()
        x, y = cell
        u = (x + 0.5) * res
        v = (self.height - 1 - y + 0.5) * res
        c, s = math.cos(yaw), math.sin(yaw)
        return (ox + c * u - s * v, oy + s * u + c * v)

    def world_to_cell(self, point: tuple[float, float]) -> Cell:
        """The cell containing the point ``(x, y)`` in metres (it may lie outside the grid)."""
        res, ox, oy, yaw = self._frame()
        dx, dy = point[0] - ox, point[1] - oy
        c, s = math.cos(yaw), math.sin(yaw)
        u = c * dx + s * dy
        v = -s * dx + c * dy
        col = math.floor(u / res)
        row_from_bottom = math.floor(v / res)
        return (int(col), int(self.height - 1 - row_from_bottom))

    # -- headings in the map frame ------------------------------------------------------------
    def origin_yaw(self) -> float:
        """The map frame's turn against the grid in radians: the origin yaw, 0 without an origin."""
        return float(self.origin[2]) if self.origin is not None else 0.0

    def heading_yaw(self, heading: int) -> float:
        """The yaw in radians, in [-pi, pi], of grid heading ``heading`` (0..7) in the map frame.

        Heading 0 points along +column (east), and headings count counter-clockwise in 45-degree
        steps as the map is drawn (row 0 at the top, so heading 2 points to lower rows). The map
        frame's x axis is +column turned by the origin yaw and its y axis points to lower rows,
        so the yaw is ``heading * pi / 4 + origin yaw``. A map without an origin has yaw 0."""
        return math.remainder(int(heading) * HEADING_STEP + self.origin_yaw(), 2 * math.pi)

    def nearest_heading(self, yaw: float) -> int:
        """The grid heading (0..7) nearest the map-frame ``yaw`` (radians, any finite value):
        the inverse of :meth:`heading_yaw` up to rounding. A yaw exactly between two headings
        takes the counter-clockwise one."""
        if not math.isfinite(yaw):
            raise ArgumentError(f"yaw {yaw!r} must be a finite number of radians")
        turn = math.remainder(float(yaw) - self.origin_yaw(), 2 * math.pi)
        return math.floor(turn / HEADING_STEP + 0.5) % N_GRID_HEADINGS

    def __repr__(self) -> str:
        frame = f", resolution={self.resolution}, origin={self.origin}" if self.resolution else ""
        return (
            f"Grid(name={self.name!r}, {self.width}x{self.height}, free={self.free_count}"
            f"{frame}, source={self.source!r})"
        )
