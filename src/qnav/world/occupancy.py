"""``nav_msgs/msg/OccupancyGrid``: its CDR bytes, and its values to and from a :class:`Grid`.

**Values.** An OccupancyGrid cell holds an occupancy probability in percent (0..100) or -1 for
unknown. qnav reads them as nav2's map_saver does when it saves a grid in trinary mode with its
default thresholds (``free_thresh`` 0.25, ``occupied_thresh`` 0.65, compared as integers
``rint(thresh * 100)``; nav2_map_server map_io.cpp): a value ``v`` in ``0..25`` is free, one in
``65..100`` occupied, and every other (``26..64``, negative, above 100) unknown. So a bag's map
reads exactly as the YAML + PGM that ``ros2 run nav2_map_server map_saver_cli`` would write from it.
Unknown cells are blocked unless ``unknown_free``; the :attr:`Grid.unknown` mask keeps them.
qnav writes 0 (free), 100 (blocked) and -1 (unknown).

**Rows.** ``data[i + width * j]`` is column ``i`` of row ``j`` counted from the *bottom* (the row
at ``origin``); qnav's row 0 is the top, so the rows are flipped both ways.

**CDR.** The payload is a 4-byte encapsulation header (``00 01``: little endian, ``00 00``: big)
then the fields, each aligned to its size counted from the end of the header: header (stamp
``int32 sec, uint32 nanosec``; ``string frame_id``: a ``uint32`` length counting a final NUL,
then the bytes), info (``map_load_time``, ``float32 resolution``, ``uint32 width, height``,
origin pose of seven ``float64``), then ``int8[] data`` (a ``uint32`` count, then the bytes).
The decoder checks every length against the bytes present before it reads, and the data count
against ``width * height``, so a declared size never allocates anything.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass

import numpy as np

from qnav.errors import MapFormatError
from qnav.world.grid import Grid, check_size

__all__ = [
    "FREE_MAX",
    "OCCUPIED_MIN",
    "OccupancyGridMessage",
    "decode_occupancy_grid",
    "grid_from_message",
    "grid_values",
    "occupancy_grid_message",
    "ros_time",
]

#: map_saver's trinary limits: ``rint(0.25 * 100)`` and ``rint(0.65 * 100)``.
FREE_MAX, OCCUPIED_MIN = 25, 65
FREE, OCCUPIED, UNKNOWN = 0, 100, -1
#: The encapsulation kinds this decoder reads: plain CDR, big and little endian.
_ENDIAN = {b"\x00\x00": ">", b"\x00\x01": "<"}


@dataclass(frozen=True)
class OccupancyGridMessage:
    """The fields of one OccupancyGrid that qnav uses.

    ``origin`` is ``(x, y, z, qx, qy, qz, qw)`` (metres, quaternion) of the lower-left cell's
    outer corner; ``data`` the ``int8`` values, ``width * height`` of them, bottom row first.
    """

    frame_id: str
    stamp: tuple[int, int]
    resolution: float
    width: int
    height: int
    origin: tuple[float, float, float, float, float, float, float]
    data: np.ndarray


class _Cursor:
    """Reads CDR fields from ``buf`` with alignment and a bounds check on every read."""

    def __init__(self, buf: bytes, where: str) -> None:
        self.where = where
        if len(buf) < 4:
            raise MapFormatError(f"{where}: an OccupancyGrid message of {len(buf)} bytes (no CDR header)")
        endian = _ENDIAN.get(bytes(buf[:2]))
        if endian is None:
            raise MapFormatError(
                f"{where}: CDR encapsulation {bytes(buf[:2]).hex()} is not plain CDR (0000 or 0001)"
            )
        self.buf, self.endian, self.pos = memoryview(buf), endian, 4

    def _take(self, size: int, align: int) -> memoryview:
        self.pos += -(self.pos - 4) % align
        if self.pos + size > len(self.buf):
            raise MapFormatError(
                f"{self.where}: OccupancyGrid message cut short: needs {self.pos + size - 4} bytes "
                f"of fields, has {len(self.buf) - 4}"
            )
        out = self.buf[self.pos : self.pos + size]
        self.pos += size
        return out

    def number(self, code: str) -> float:
        size = struct.calcsize(code)
        return struct.unpack(self.endian + code, self._take(size, size))[0]  # type: ignore[no-any-return]

    def string(self) -> str:
        n = int(self.number("I"))
        raw = bytes(self._take(n, 1)).rstrip(b"\x00")
        try:
            return raw.decode("utf-8")
        except UnicodeDecodeError:
            raise MapFormatError(f"{self.where}: OccupancyGrid frame_id is not UTF-8") from None

    def int8s(self) -> np.ndarray:
        n = int(self.number("I"))
        return np.frombuffer(self._take(n, 1), dtype=np.int8)


def decode_occupancy_grid(payload: bytes, where: str) -> OccupancyGridMessage:
    """The fields of a CDR-encoded ``nav_msgs/msg/OccupancyGrid``; a one-line
    :class:`MapFormatError` naming ``where`` for bytes that are not one."""
    c = _Cursor(payload, where)
    stamp = (int(c.number("i")), int(c.number("I")))
    frame_id = c.string()
    c.number("i"), c.number("I")  # map_load_time
    # The shortest decimal that is this float32 (0.05, not 0.0500000007): the resolution meant.
    resolution = float(np.format_float_positional(np.float32(c.number("f")), unique=True))
    width, height = int(c.number("I")), int(c.number("I"))
    origin = tuple(float(c.number("d")) for _ in range(7))
    data = c.int8s()
    return OccupancyGridMessage(frame_id, stamp, resolution, width, height, origin, data)  # type: ignore[arg-type]


def _yaw(q: tuple[float, float, float, float], where: str) -> float:
    """The yaw of the origin's orientation; a tilted (non-planar) or empty quaternion is refused."""
    norm = math.sqrt(sum(v * v for v in q))
    if not math.isfinite(norm) or norm < 1e-9:
        raise MapFormatError(f"{where}: the map origin's orientation {q} is not a rotation")
    qx, qy, qz, qw = (v / norm for v in q)
    if abs(qx) > 1e-6 or abs(qy) > 1e-6:
        raise MapFormatError(
            f"{where}: the map origin is tilted (orientation {q} turns about x or y); qnav reads planar maps"
        )
    return math.remainder(2.0 * math.atan2(qz, qw), 2 * math.pi)


def grid_from_message(
    msg: OccupancyGridMessage, *, name: str, source: str, unknown_free: bool = False
) -> Grid:
    """The :class:`Grid` of an OccupancyGrid: the trinary reading of the module docstring,
    ``resolution`` and ``origin = (x, y, yaw)`` kept (a non-zero yaw is honoured, as for ROS
    maps; the origin's z is dropped). Refuses a size that disagrees with the data, a size too
    big for this machine, a resolution that is not positive, and a tilted origin."""
    where = source
    if msg.width * msg.height != msg.data.size:
        raise MapFormatError(
            f"{where}: OccupancyGrid declares {msg.width}x{msg.height} = {msg.width * msg.height} cells "
            f"but holds {msg.data.size} values"
        )
    check_size(msg.height, msg.width, where)
    if not (math.isfinite(msg.resolution) and msg.resolution > 0):
        raise MapFormatError(f"{where}: OccupancyGrid resolution {msg.resolution} must be a positive number")
    x, y, _z, *q = msg.origin
    if not all(math.isfinite(v) for v in msg.origin):
        raise MapFormatError(f"{where}: the map origin {msg.origin[:3]} is not finite")
    yaw = _yaw(tuple(q), where)  # type: ignore[arg-type]
    values = msg.data.reshape(msg.height, msg.width)[::-1]
    free = (values >= FREE) & (values <= FREE_MAX)
    unknown = ~free & ~((values >= OCCUPIED_MIN) & (values <= OCCUPIED))
    return Grid(
        free | unknown if unknown_free else free,
        name=name,
        source=source,
        resolution=msg.resolution,
        origin=(x, y, yaw),
        unknown=unknown,
    )


def grid_values(grid: Grid) -> np.ndarray:
    """``grid`` as OccupancyGrid values, ``int8 (height * width,)``, bottom row first: 0 free,
    100 blocked, -1 unknown (a cell both free and unknown, from ``unknown_free``, is unknown)."""
    values = np.where(grid.free, np.int8(FREE), np.int8(OCCUPIED)).astype(np.int8)
    if grid.unknown is not None:
        values[grid.unknown] = UNKNOWN
    return np.ascontiguousarray(values[::-1]).reshape(-1)


def ros_time(ns: int) -> dict[str, int]:
    """A ``builtin_interfaces/msg/Time`` of ``ns`` nanoseconds, as plain data."""
    return {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}


def occupancy_grid_message(grid: Grid, stamp_ns: int, frame_id: str = "map") -> dict[str, object]:
    """``grid`` as a ``nav_msgs/msg/OccupancyGrid`` in plain data (for ``mcap_ros2``'s writer):
    :func:`grid_values`, the resolution (1.0 when the grid has none) and the origin pose (its yaw
    as a quaternion about z), stamped ``stamp_ns`` in ``frame_id``."""
    ox, oy, yaw = grid.origin or (0.0, 0.0, 0.0)
    return {
        "header": {"stamp": ros_time(stamp_ns), "frame_id": frame_id},
        "info": {
            "map_load_time": ros_time(stamp_ns),
            "resolution": float(grid.resolution or 1.0),
            "width": grid.width,
            "height": grid.height,
            "origin": {
                "position": {"x": float(ox), "y": float(oy), "z": 0.0},
                "orientation": {"x": 0.0, "y": 0.0, "z": math.sin(yaw / 2), "w": math.cos(yaw / 2)},
            },
        },
        "data": grid_values(grid).tolist(),
    }
