"""Reading and writing files safely: clear one-line errors, atomic writes, no silent overwrite."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from qnav.errors import MapFormatError, QnavError

#: Text files larger than this are refused before reading (maps and scenarios are far smaller).
MAX_TEXT_BYTES = 1 << 30


def read_bytes(
    path: str | os.PathLike[str],
    error: type[QnavError] = MapFormatError,
    limit: int = MAX_TEXT_BYTES,
) -> bytes:
    """The bytes of ``path``; a missing, unreadable or oversized file raises ``error``."""
    p = Path(path)
    try:
        size = p.stat().st_size
        if p.is_dir():
            raise error(f"{p}: is a folder, not a file")
        if size > limit:
            raise error(f"{p}: file is {size} bytes, more than the limit of {limit}")
        return p.read_bytes()
    except FileNotFoundError:
        raise error(f"{p}: no such file") from None
    except PermissionError:
        raise error(f"{p}: permission denied") from None
    except OSError as exc:
        raise error(f"{p}: cannot read: {exc.strerror or exc}") from None


def read_text(path: str | os.PathLike[str], error: type[QnavError] = MapFormatError) -> str:
    """The text of ``path`` decoded as UTF-8 (a BOM is dropped); bad bytes raise ``error``."""
    data = read_bytes(path, error)
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise error(f"{path}: not a text file (byte {exc.start} is not UTF-8)") from None


def check_writable(path: str | os.PathLike[str], force: bool, error: type[QnavError] = QnavError) -> Path:
    """Raise ``error`` if ``path`` exists and ``force`` is false; return it as a :class:`Path`."""
    p = Path(path)
    if p.exists() and not force:
        raise error(f"{p}: file exists; pass force=True (CLI: --force) to overwrite it")
    if p.exists() and p.is_dir():
        raise error(f"{p}: is a folder")
    return p


def atomic_write_bytes(
    path: str | os.PathLike[str],
    data: bytes,
    *,
    force: bool = False,
    error: type[QnavError] = QnavError,
) -> Path:
    """Write ``data`` to ``path`` through a temporary file and a rename, so a crash never leaves
    a half-written file. Refuses to replace an existing file unless ``force``."""
    p = check_writable(path, force, error)
    folder = p.parent if str(p.parent) else Path(".")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=folder)
    except (FileExistsError, NotADirectoryError):
        # mkdir's own "File exists" would not say which part of the path is in the way.
        raise error(f"{p}: cannot write: part of {folder} is a file, not a folder") from None
    except OSError as exc:
        raise error(f"{p}: cannot write: {exc.strerror or exc}") from None
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        # mkstemp makes the file private (0600); give it the usual permissions instead.
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, p)
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        raise error(f"{p}: cannot write: {exc.strerror or exc}") from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return p
