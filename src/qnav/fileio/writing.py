"""Writing files safely: atomic writes, no silent overwrite, and a command's outputs claimed before
it works (every file checked, then locked against a second writer).

A command that trains for an hour must not learn only at the end that its ``--out`` lies under a
file, sits in a read-only folder, would replace a saved file, or is being written by another run.
:func:`claim_outputs` checks every output up front and takes an exclusive lock per output
(``fcntl.flock`` on a hidden ``.NAME.lock`` beside it), so the loser of two writers is told at
once; the lock is released, and its file removed, when the claim is released (or the process
ends: the kernel drops a dead process's locks). The files themselves are still written
atomically, by :func:`atomic_write_bytes`.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterable
from pathlib import Path
from types import TracebackType

from qnav.errors import ArgumentError, QnavError

try:  # POSIX; elsewhere only the checks are made, without a lock
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None  # type: ignore[assignment]


#: A folder's lock is ``FOLDER/.qnav.lock``.
FOLDER_LOCK_STEM = "qnav"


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


def lock_path(path: Path) -> Path:
    """The lock file of the output ``path``: ``.NAME.lock`` in the same folder."""
    return path.parent / f".{path.name}.lock"


def check_parent(path: Path, option: str, error: type[QnavError] = ArgumentError) -> None:
    """Refuse ``path`` if a part of its folder is a file, or the nearest existing folder cannot
    be written (the missing folders would be made there)."""
    folder = path.parent if str(path.parent) else Path(".")
    probe = folder
    while not probe.exists():
        if probe.is_symlink():  # a dangling link: mkdir would fail on it
            raise error(f"{option}: {path}: {probe} is a broken link")
        probe = probe.parent
    if not probe.is_dir():
        raise error(f"{option}: {path}: {probe} is a file, not a folder")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise error(f"{option}: {path}: folder {probe} is not writable")


def check_output(path: Path, force: bool, option: str, error: type[QnavError] = ArgumentError) -> None:
    """Refuse to write the file ``path``: a folder there, an existing file without ``force``, or
    a parent that is a file or cannot be written."""
    if path.is_dir():
        raise error(f"{option}: {path} is a folder, not a file")
    if (path.exists() or path.is_symlink()) and not force:
        raise error(f"{option}: {path} exists; pass --force to overwrite it")
    check_parent(path, option, error)


class OutputClaim:
    """The locks a command holds on its outputs; release them with :meth:`release` or a ``with``."""

    def __init__(self) -> None:
        self._held: list[tuple[int, Path]] = []

    def lock(self, path: Path, option: str, error: type[QnavError] = ArgumentError) -> None:
        """Take the exclusive lock of the output ``path`` (making its folder), or raise ``error``
        naming the process that holds it."""
        if fcntl is None:  # pragma: no cover
            return
        lock = lock_path(path)
        try:
            lock.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise error(f"{option}: {path}: cannot make its folder: {exc.strerror or exc}") from None
        while True:
            try:
                fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
            except OSError as exc:
                raise error(f"{option}: {path}: cannot lock: {exc.strerror or exc}") from None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                holder = os.pread(fd, 64, 0).decode(errors="replace").strip() or "?"
                os.close(fd)
                raise error(
                    f"{option}: {path} is being written by another qnav process (pid {holder}); "
                    "wait for it or pick another output"
                ) from None
            # The holder before us may have removed the lock file after we opened it: then our
            # lock is on a file no one else will find, so lock the new one instead.
            try:
                same = os.fstat(fd).st_ino == os.stat(lock).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        self._held.append((fd, lock))

    def release(self) -> None:
        """Remove the lock files and drop the locks (in that order, so no one locks a removed file)."""
        while self._held:
            fd, lock = self._held.pop()
            with contextlib.suppress(OSError):
                lock.unlink(missing_ok=True)
            os.close(fd)

    def __enter__(self) -> OutputClaim:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.release()


def claim_outputs(
    files: Iterable[tuple[str, str | os.PathLike[str] | None]],
    force: bool,
    error: type[QnavError] = ArgumentError,
) -> OutputClaim:
    """Check every ``(option, path)`` output (``None`` paths are skipped) with
    :func:`check_output`, then lock each; on any refusal the locks already taken are released."""
    outputs = [(option, Path(p)) for option, p in files if p]
    for option, path in outputs:
        check_output(path, force, option, error)
    claim = OutputClaim()
    try:
        for option, path in outputs:
            claim.lock(path, option, error)
    except BaseException:
        claim.release()
        raise
    return claim


def claim_folder(
    folder: str | os.PathLike[str], option: str, error: type[QnavError] = ArgumentError
) -> OutputClaim:
    """Check that ``folder`` is (or can be made) a writable folder, make it, and lock it (a
    ``.lock`` file inside) against a second run into it."""
    path = Path(folder)
    if path.exists() and not path.is_dir():
        raise error(f"{option}: {path} exists and is not a folder")
    if path.is_dir():
        if not os.access(path, os.W_OK | os.X_OK):
            raise error(f"{option}: folder {path} is not writable")
    else:
        check_parent(path, option, error)
    claim = OutputClaim()
    claim.lock(path / FOLDER_LOCK_STEM, option, error)
    return claim


def folder_entries(folder: Path) -> list[Path]:
    """What ``folder`` holds apart from its own lock (:func:`claim_folder`'s)."""
    own = lock_path(folder / FOLDER_LOCK_STEM).name
    return [p for p in folder.iterdir() if p.name != own]
