"""Netpbm greyscale images (PGM), read and written exactly.

Reads ``P5`` (binary) and ``P2`` (plain/ASCII) greymaps with any ``maxval`` from 1 to 65535:
up to 255 the samples are one byte (``uint8``), above that two bytes, most significant first
(``uint16``). Colour pixmaps (``P6`` binary, ``P3`` plain) are read too: :func:`read_pnm` returns
their RGB samples and :func:`read_pgm` averages the three channels, the same greyscale rule the
ROS map loader uses. Bitmaps (``P1``/``P4``) are left to Pillow (see :mod:`qnav.world.image`).

The header follows the Netpbm specification: the magic number, width, height and maxval are
decimal tokens separated by any whitespace, a ``#`` starts a comment that runs to the end of the
line, and exactly one whitespace byte separates maxval from the raster.

Every malformed file raises :class:`~qnav.errors.MapFormatError` with a one-line message naming
the file and the fault; sizes are checked with :func:`~qnav.world.grid.check_size` and against the
file's length before anything is allocated.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np

from qnav.errors import MapFormatError
from qnav.fileio.reading import read_bytes
from qnav.fileio.writing import atomic_write_bytes
from qnav.world.grid import check_size

__all__ = ["pgm_header", "read_pgm", "read_pnm", "write_pgm"]

_WHITESPACE = b" \t\n\v\f\r"
_DIGITS = b"0123456789"
#: Longer header numbers are absurd (and would only delay the size check).
_MAX_DIGITS = 12
#: magic -> (channels, plain text raster?)
_KINDS = {b"P2": (1, True), b"P5": (1, False), b"P3": (3, True), b"P6": (3, False)}
_PLAIN_COMMENT = re.compile(rb"#[^\n\r]*")


def read_pnm(path: str | os.PathLike[str]) -> tuple[np.ndarray, int]:
    """Read a PGM (``P2``/``P5``) or PPM (``P3``/``P6``) image.

    Returns:
        ``(samples, maxval)``: ``samples`` has shape ``(H, W)`` for a greymap or ``(H, W, 3)``
        (RGB) for a pixmap, row 0 being the top of the image; its dtype is ``uint8`` when
        ``maxval <= 255`` and ``uint16`` otherwise. Every sample lies in ``0..maxval``.

    Raises:
        MapFormatError: the file is missing, unreadable or not a well-formed PGM/PPM.
    """
    where = str(path)
    data = read_bytes(path)
    magic = data[:2]
    if magic in (b"P1", b"P4"):
        raise MapFormatError(f"{where}: PBM bitmaps are not read here; use qnav.world.image")
    if magic not in _KINDS:
        raise MapFormatError(
            f"{where}: not a PGM/PPM image (magic {magic!r}, expected b'P5', b'P2', b'P6' or b'P3')"
        )
    channels, plain = _KINDS[magic]
    pos = 2
    if pos < len(data) and data[pos] not in _WHITESPACE and data[pos : pos + 1] != b"#":
        raise MapFormatError(f"{where}: no whitespace after the magic number {magic.decode()}")
    width, pos = _header_number(data, pos, "width", where)
    height, pos = _header_number(data, pos, "height", where)
    maxval, pos = _header_number(data, pos, "maxval", where)
    check_size(height, width, where)
    if not 1 <= maxval <= 65535:
        raise MapFormatError(f"{where}: maxval {maxval} is outside 1..65535")
    # The spec allows exactly one whitespace byte here; anything else would shift the raster.
    if pos >= len(data) or data[pos] not in _WHITESPACE:
        raise MapFormatError(f"{where}: maxval must be followed by a single whitespace byte")
    pos += 1
    count = height * width * channels
    shape = (height, width, channels) if channels == 3 else (height, width)
    dtype = np.uint8 if maxval <= 255 else np.uint16
    if plain:
        samples = _plain_raster(data, pos, count, where)
    else:
        samples = _binary_raster(data, pos, count, maxval, where)
    samples = samples.reshape(shape)
    if int(samples.max()) > maxval:
        bad = np.argwhere(samples > maxval)[0]
        raise MapFormatError(
            f"{where}: sample {int(samples[tuple(bad)])} at x={bad[1]}, y={bad[0]} exceeds maxval {maxval}"
        )
    return np.ascontiguousarray(samples, dtype=dtype), maxval


def read_pgm(path: str | os.PathLike[str]) -> tuple[np.ndarray, int]:
    """Read a greyscale Netpbm image (``P5`` or ``P2``; ``P6``/``P3`` are converted).

    Returns:
        ``(samples, maxval)`` with ``samples`` of shape ``(H, W)``, row 0 at the top, dtype
        ``uint8`` (``maxval <= 255``) or ``uint16``. A colour pixmap becomes the mean of its
        R, G and B samples rounded to the nearest integer (ties to even).

    Raises:
        MapFormatError: see :func:`read_pnm`.
    """
    samples, maxval = read_pnm(path)
    if samples.ndim == 3:
        grey = np.rint(samples.sum(axis=2, dtype=np.float64) / 3.0)
        samples = grey.astype(samples.dtype)
    return samples, maxval


def write_pgm(path: str | os.PathLike[str], array: np.ndarray, maxval: int | None = None) -> Path:
    """Write ``array`` as a binary PGM (``P5``), atomically; an existing file is replaced.

    Args:
        path: the file to write.
        array: integer (or bool) samples of shape ``(H, W)``, row 0 at the top, each in
            ``0..maxval``.
        maxval: 1..65535. By default 255 for ``uint8``/``bool`` data, 65535 for ``uint16``, and
            for other integer types 255 or 65535, whichever is the smaller that fits the data.
            Above 255 the samples are written as 16-bit big-endian.

    Returns:
        ``path`` as a :class:`~pathlib.Path`.

    Raises:
        MapFormatError: the array is not 2-D integers within ``0..maxval`` or the file cannot be
            written.
    """
    where = str(path)
    samples = np.asarray(array)
    if samples.ndim != 2:
        raise MapFormatError(f"{where}: a PGM needs a 2-D array, got shape {samples.shape}")
    if samples.dtype == bool:
        samples = samples.astype(np.uint8)
    if not np.issubdtype(samples.dtype, np.integer):
        raise MapFormatError(f"{where}: PGM samples must be integers, got dtype {samples.dtype}")
    height, width = samples.shape
    check_size(height, width, where)
    low, high = int(samples.min()), int(samples.max())
    if maxval is None:
        if samples.dtype == np.uint8:
            maxval = 255
        elif samples.dtype == np.uint16:
            maxval = 65535
        else:
            maxval = 255 if high <= 255 else 65535
    if not 1 <= int(maxval) <= 65535:
        raise MapFormatError(f"{where}: maxval {maxval} is outside 1..65535")
    maxval = int(maxval)
    if low < 0 or high > maxval:
        raise MapFormatError(f"{where}: samples span {low}..{high}, outside 0..{maxval}")
    raster = samples.astype(">u2" if maxval > 255 else np.uint8).tobytes()
    atomic_write_bytes(path, pgm_header(width, height, maxval) + raster, force=True, error=MapFormatError)
    return Path(path)


def pgm_header(width: int, height: int, maxval: int, comment: str | None = None) -> bytes:
    """The header of a binary PGM (``P5``) of ``width`` x ``height`` samples up to ``maxval``:
    the magic, an optional one-line ``# comment``, the size and the maxval, each line ending in
    a newline, so the raster follows at once (the single whitespace after the maxval).

    Raises:
        MapFormatError: a size is not positive, the maxval is outside 1..65535, or the comment
            is not one line of printable ASCII (a reader would misparse the header).
    """
    if width <= 0 or height <= 0:
        raise MapFormatError(f"PGM header: size {width}x{height} must be positive")
    if not 1 <= maxval <= 65535:
        raise MapFormatError(f"PGM header: maxval {maxval} is outside 1..65535")
    lines = ["P5"]
    if comment is not None:
        if not (comment.isascii() and comment.isprintable()):
            raise MapFormatError(f"PGM header: the comment {comment!r} must be one line of printable ASCII")
        lines.append(f"# {comment}")
    lines += [f"{int(width)} {int(height)}", str(int(maxval))]
    return ("\n".join(lines) + "\n").encode("ascii")


# -- helpers --------------------------------------------------------------------------------


def _header_number(data: bytes, pos: int, label: str, where: str) -> tuple[int, int]:
    """Skip whitespace and comments, then parse one decimal token; return it and the next pos."""
    n = len(data)
    while pos < n:
        byte = data[pos]
        if byte in _WHITESPACE:
            pos += 1
        elif byte == ord("#"):
            while pos < n and data[pos] not in b"\n\r":
                pos += 1
        else:
            break
    if pos >= n:
        raise MapFormatError(f"{where}: header ends before the {label}")
    start = pos
    while pos < n and data[pos] in _DIGITS:
        pos += 1
    if pos == start:
        found = data[start : start + 10].decode("latin-1")
        raise MapFormatError(f"{where}: expected the {label} as a number, found {found!r}")
    if pos - start > _MAX_DIGITS:
        raise MapFormatError(f"{where}: the {label} has {pos - start} digits, which is absurd")
    # A token ends at whitespace or a comment; "12abc" is not a number.
    if pos < n and data[pos] not in _WHITESPACE and data[pos] != ord("#"):
        found = data[start : pos + 1].decode("latin-1")
        raise MapFormatError(f"{where}: expected the {label} as a number, found {found!r}")
    return int(data[start:pos]), pos


def _binary_raster(data: bytes, pos: int, count: int, maxval: int, where: str) -> np.ndarray:
    size = 1 if maxval <= 255 else 2
    need = count * size
    have = len(data) - pos
    if have < need:
        raise MapFormatError(
            f"{where}: truncated pixel data: the header needs {need} bytes, the file has {have}"
        )
    # Bytes after the raster (a further image in the stream) are ignored, as Netpbm does.
    raw = np.frombuffer(data, dtype=np.uint8 if size == 1 else ">u2", count=count, offset=pos)
    return raw.astype(np.uint8 if size == 1 else np.uint16)


def _plain_raster(data: bytes, pos: int, count: int, where: str) -> np.ndarray:
    body = data[pos:]
    # Each sample takes at least one digit and one separator: refuse before tokenising.
    if len(body) < 2 * count - 1:
        raise MapFormatError(
            f"{where}: truncated pixel data: {count} samples cannot fit in {len(body)} bytes"
        )
    # Netpbm's plain-format reader skips comments in the raster too.
    tokens = _PLAIN_COMMENT.sub(b" ", body).split()
    if len(tokens) < count:
        raise MapFormatError(f"{where}: truncated pixel data: expected {count} samples, found {len(tokens)}")
    tokens = np.array(tokens[:count])
    digits = np.char.isdigit(tokens)
    if not digits.all():
        index = int(np.argmin(digits))
        found = bytes(tokens[index])[:10].decode("latin-1")
        raise MapFormatError(f"{where}: sample {index} is not a number: {found!r}")
    # More than five significant digits cannot be <= 65535; checking first keeps the
    # conversion below from overflowing.
    if tokens.dtype.itemsize > 5:
        tokens = np.char.lstrip(tokens, b"0")
        tokens[np.char.str_len(tokens) == 0] = b"0"
        long = np.char.str_len(tokens) > 5
        if long.any():
            raise MapFormatError(f"{where}: sample {int(np.argmax(long))} exceeds 65535")
    return tokens.astype(np.int64)
