"""A ROS 2 bag in MCAP as a map: the last ``nav_msgs/msg/OccupancyGrid`` on one of its topics.

``read_mcap("run.mcap")`` takes the bag's first OccupancyGrid topic (the first such channel in
the file), ``topic="/global_costmap/costmap"`` another; of that topic's messages the one logged
last (the greatest log time; the later in the file on a tie). Its values are read as nav2's
map_saver reads them (:mod:`qnav.world.occupancy`: 0..25 free, 65..100 occupied, the rest
unknown), its resolution and origin (x, y and yaw) are kept, so ``--world`` works as for ROS maps.

**Broken bags are one line.** The file is read once, start to end, through the ``mcap`` package's
record reader, with every length held to what the file can hold: a read never asks for more bytes
than remain, a record longer than the file is refused, a chunk is decompressed only up to the size
it declares (itself at most :data:`MAX_CHUNK_BYTES`), CRCs are checked where the bag has them, and
the grid's declared ``width * height`` must match the values it carries before anything is
allocated. So a truncated bag (one that ends before its footer: ``mcap recover`` can rebuild
one), a file that is not MCAP, a bag without an OccupancyGrid, a topic with another type and a
grid that is not one each give a :class:`~qnav.errors.MapFormatError` naming the file and the fault.
The ``mcap`` package is the ``ros`` extra (``pip install 'qnav[ros]'``).
"""

from __future__ import annotations

import io
import os
import struct
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, BinaryIO

from qnav.errors import MapFormatError
from qnav.fileio.reading import check_regular
from qnav.fileio.writing import atomic_write_bytes
from qnav.world.grid import MAX_CELLS, Grid
from qnav.world.occupancy import decode_occupancy_grid, grid_from_message, occupancy_grid_message
from qnav.world.rosmsg import MESSAGE_ENCODING, msgdef

__all__ = ["MAGIC", "MAP_TOPIC", "MAX_CHUNK_BYTES", "OCCUPANCY_GRID", "read_mcap", "write_mcap"]

#: The first bytes of every MCAP file.
MAGIC = b"\x89MCAP0\r\n"
OCCUPANCY_GRID = "nav_msgs/msg/OccupancyGrid"
#: The topic :func:`write_mcap` writes the map on, and its stamp (1 s: not 0, "the latest").
MAP_TOPIC, MAP_STAMP_NS = "/map", 1_000_000_000
#: The largest chunk (uncompressed) qnav unpacks: room for the largest map qnav loads.
MAX_CHUNK_BYTES = MAX_CELLS + (1 << 20)
#: Schema encodings whose OccupancyGrid is CDR qnav can decode (the type's layout is fixed).
_SCHEMA_ENCODINGS = ("ros2msg", "ros2idl")


def _mcap() -> Any:
    try:
        import mcap.exceptions
        import mcap.records
        import mcap.stream_reader
    except ImportError:
        raise MapFormatError("reading MCAP bags needs the mcap package: pip install 'qnav[ros]'") from None
    return mcap


class _Bounded:
    """A binary file whose ``read(n)`` never asks for more than the bytes left (a declared length
    in a corrupt file must not become a huge buffer)."""

    def __init__(self, fh: BinaryIO, size: int) -> None:
        self.fh, self.size = fh, size

    def read(self, n: int = -1) -> bytes:
        left = self.size - self.fh.tell()
        return self.fh.read(left if n < 0 else max(0, min(n, left)))


@dataclass
class _Scan:
    """What one pass over a bag found: channels and schemas by id, the chosen channels, and the
    payload of the last OccupancyGrid on them as ``(log_time, order, payload)``."""

    topic: str | None
    schemas: dict[int, Any] = field(default_factory=dict)
    channels: dict[int, Any] = field(default_factory=dict)
    chosen: set[int] = field(default_factory=set)
    chosen_topic: str | None = None
    last: tuple[int, int, bytes] | None = None
    count: int = 0

    def type_of(self, channel: Any) -> str:
        schema = self.schemas.get(channel.schema_id)
        return schema.name if schema is not None else "(no schema)"

    def channel(self, where: str, record: Any) -> None:
        if record.schema_id and record.schema_id not in self.schemas:
            raise MapFormatError(
                f"{where}: channel {record.topic} names schema {record.schema_id}, never defined"
            )
        self.channels[record.id] = record
        if self.topic is None:
            if self.type_of(record) != OCCUPANCY_GRID:
                return
            self.chosen_topic = self.chosen_topic or record.topic  # the first OccupancyGrid topic
        if record.topic == (self.topic or self.chosen_topic):
            self._check(where, record)
            self.chosen.add(record.id)
            self.chosen_topic = record.topic

    def _check(self, where: str, channel: Any) -> None:
        kind = self.type_of(channel)
        if kind != OCCUPANCY_GRID:
            raise MapFormatError(f"{where}: topic {channel.topic} carries {kind}, not {OCCUPANCY_GRID}")
        schema = self.schemas[channel.schema_id]
        if schema.encoding not in _SCHEMA_ENCODINGS or channel.message_encoding != MESSAGE_ENCODING:
            raise MapFormatError(
                f"{where}: topic {channel.topic} is encoded {channel.message_encoding!r} with a "
                f"{schema.encoding!r} schema; qnav reads ROS 2 CDR ({', '.join(_SCHEMA_ENCODINGS)})"
            )

    def message(self, where: str, record: Any) -> None:
        if record.channel_id not in self.channels:
            raise MapFormatError(f"{where}: a message on channel {record.channel_id}, never defined")
        self.count += 1
        if record.channel_id in self.chosen and (self.last is None or record.log_time >= self.last[0]):
            self.last = (record.log_time, self.count, record.data)


def read_mcap(path: str | os.PathLike[str], *, unknown_free: bool = False, topic: str | None = None) -> Grid:
    """The last OccupancyGrid of the bag ``path`` as a :class:`Grid` (see the module docstring).

    Args:
        path: an MCAP file (a ROS 2 bag's ``.mcap``).
        unknown_free: treat unknown cells as free (by default blocked; the mask is kept).
        topic: the OccupancyGrid topic to read; ``None``: the bag's first.

    Returns:
        A :class:`Grid` with the grid's resolution, ``origin = (x, y, yaw)``, the ``unknown``
        mask, ``name`` = the file's stem and ``source`` = ``path``.

    Raises:
        MapFormatError: one line naming the file and the fault (see the module docstring).
    """
    where = str(path)
    if topic is not None and not str(topic).strip():
        raise MapFormatError(f"{where}: the map topic is empty; give a topic such as /map")
    p = check_regular(path)
    scan = _Scan(topic)
    try:
        size = p.stat().st_size
        with p.open("rb") as fh:
            _read_records(_Bounded(fh, size), size, where, scan)
    except OSError as exc:
        raise MapFormatError(f"{where}: cannot read: {exc.strerror or exc}") from None
    if not scan.chosen:
        topics = sorted({f"{c.topic} ({scan.type_of(c)})" for c in scan.channels.values()})
        listed = "; topics: " + ", ".join(topics[:8]) + (", ..." if len(topics) > 8 else "") if topics else ""
        what = f"no topic {topic}" if topic is not None else f"no {OCCUPANCY_GRID} topic"
        raise MapFormatError(f"{where}: {what} in the bag{listed or ' (it has no topics)'}")
    if scan.last is None:
        raise MapFormatError(f"{where}: topic {scan.chosen_topic} has no messages")
    message = decode_occupancy_grid(scan.last[2], f"{where}: topic {scan.chosen_topic}")
    return grid_from_message(message, name=p.stem, source=where, unknown_free=unknown_free)


def write_mcap(grid: Grid, path: str | os.PathLike[str], *, force: bool = False) -> Path:
    """Save ``grid`` as a bag holding one OccupancyGrid on ``/map`` (frame ``map``; 1 m a cell
    and origin (0, 0, 0) for a grid without them), written atomically; :func:`read_mcap` gives
    back the same ``free`` and ``unknown`` masks (for a grid whose unknown cells are blocked),
    resolution (as a float32 holds it) and origin."""
    try:
        from mcap_ros2.writer import Writer
    except ImportError:
        raise MapFormatError("writing MCAP bags needs the mcap packages: pip install 'qnav[ros]'") from None
    buf = io.BytesIO()
    writer = Writer(buf)
    schema = writer.register_msgdef(OCCUPANCY_GRID, msgdef(OCCUPANCY_GRID))
    writer.write_message(MAP_TOPIC, schema, occupancy_grid_message(grid, MAP_STAMP_NS), log_time=MAP_STAMP_NS)
    writer.finish()
    return atomic_write_bytes(path, buf.getvalue(), force=force, error=MapFormatError)


def _read_records(stream: _Bounded, size: int, where: str, scan: _Scan) -> None:
    """Every record of the bag into ``scan``, chunks unpacked; faults as one-line errors."""
    m = _mcap()
    records_mod, errors = m.records, m.exceptions
    if stream.fh.read(len(MAGIC)) != MAGIC:
        raise MapFormatError(f"{where}: not an MCAP file (it does not start with the MCAP magic bytes)")
    stream.fh.seek(0)
    reader = m.stream_reader.StreamReader(
        stream, emit_chunks=True, validate_crcs=True, record_size_limit=size
    )
    try:
        for record in reader.records:
            if isinstance(record, records_mod.Chunk):
                for inner in _unchunk(record, where):
                    _take(inner, where, scan, records_mod)
            else:
                _take(record, where, scan, records_mod)
    except errors.InvalidMagic:  # the start was checked: the magic after the footer is wrong
        raise MapFormatError(f"{where}: corrupt MCAP: it does not end with the MCAP magic bytes") from None
    except (errors.EndOfFile, struct.error):
        raise MapFormatError(
            f"{where}: truncated MCAP: it ends at byte {size} inside a record, before the footer "
            "(`mcap recover` can rebuild a cut bag)"
        ) from None
    except errors.RecordLengthLimitExceeded as exc:
        raise MapFormatError(
            f"{where}: truncated or corrupt MCAP: a record is longer than the file ({exc})"
        ) from None
    except m.stream_reader.CRCValidationError as exc:
        raise MapFormatError(f"{where}: corrupt MCAP: {exc}") from None
    except (errors.McapError, ValueError, UnicodeDecodeError, KeyError, OverflowError) as exc:
        raise MapFormatError(f"{where}: corrupt MCAP record: {exc}".splitlines()[0]) from None


def _take(record: Any, where: str, scan: _Scan, records_mod: Any) -> None:
    if isinstance(record, records_mod.Schema):
        scan.schemas[record.id] = record
    elif isinstance(record, records_mod.Channel):
        scan.channel(where, record)
    elif isinstance(record, records_mod.Message):
        scan.message(where, record)


def _unchunk(chunk: Any, where: str) -> list[Any]:
    """The records of ``chunk``, decompressed no further than the size it declares."""
    m = _mcap()
    declared = int(chunk.uncompressed_size)
    if declared > MAX_CHUNK_BYTES:
        raise MapFormatError(
            f"{where}: a chunk declares {declared} bytes uncompressed, "
            f"more than qnav unpacks ({MAX_CHUNK_BYTES})"
        )
    data = _decompress(chunk.compression, chunk.data, declared, where)
    if len(data) != declared:
        raise MapFormatError(
            f"{where}: corrupt MCAP: a chunk declares {declared} bytes and holds {len(data)}"
        )
    if chunk.uncompressed_crc and zlib.crc32(data) != chunk.uncompressed_crc:
        raise MapFormatError(f"{where}: corrupt MCAP: a chunk's CRC does not match its contents")
    plain = m.records.Chunk(
        compression="",
        data=data,
        message_start_time=chunk.message_start_time,
        message_end_time=chunk.message_end_time,
        uncompressed_crc=0,
        uncompressed_size=declared,
    )
    return m.stream_reader.breakup_chunk(plain)  # type: ignore[no-any-return]


def _decompress(kind: str, data: bytes, declared: int, where: str) -> bytes:
    """``data`` decompressed (``""``, ``zstd`` or ``lz4``), reading at most ``declared + 1`` bytes
    of output (one more than declared shows a chunk that lies)."""
    if kind == "":
        return bytes(data)
    try:
        if kind == "zstd":
            import zstandard

            out = io.BytesIO()
            with zstandard.ZstdDecompressor().stream_reader(io.BytesIO(data)) as src:
                while out.tell() <= declared:
                    piece = src.read(min(1 << 20, declared + 1 - out.tell()))
                    if not piece:
                        break
                    out.write(piece)
            return out.getvalue()
        if kind == "lz4":
            import lz4.frame

            return lz4.frame.LZ4FrameDecompressor().decompress(data, max_length=declared + 1)  # type: ignore[no-any-return]
    except Exception as exc:  # zstd and lz4 raise their own error types, or RuntimeError
        raise MapFormatError(f"{where}: corrupt MCAP: a {kind} chunk does not decompress ({exc})") from None
    raise MapFormatError(f"{where}: a chunk is compressed with {kind!r}; qnav reads none, zstd and lz4")
