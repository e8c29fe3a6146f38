"""Reading files safely: regular files only, size limits, and TOML/YAML parsed with clear one-line
errors (writing them: :mod:`qnav.fileio.writing`)."""

from __future__ import annotations

import os
import stat
from pathlib import Path
from typing import Any

from qnav.errors import MapFormatError, QnavError

#: Text files larger than this are refused before reading (maps and scenarios are far smaller).
MAX_TEXT_BYTES = 1 << 30


#: YAML texts larger than this are refused (a map's metadata is a few hundred bytes).
MAX_YAML_BYTES = 1 << 20
#: The deepest ``[``/``{`` nesting a YAML text may open (PyYAML's scanner slows down
#: quadratically with depth: 20 000 brackets take seconds before its recursion gives up).
MAX_YAML_DEPTH = 64


def _describe(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "is a folder (directory), not a file"
    if stat.S_ISFIFO(mode):
        return "is a FIFO (named pipe), not a regular file"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "is a device, not a regular file"
    if stat.S_ISSOCK(mode):
        return "is a socket, not a regular file"
    return "is not a regular file"


def check_regular(path: str | os.PathLike[str], error: type[QnavError] = MapFormatError) -> Path:
    """``path`` as a :class:`Path` if it names a regular file (links followed), else ``error``.

    Every reader calls this (or :func:`read_bytes`, which calls it) before opening: opening a FIFO
    for reading blocks until a writer comes, and a device can be endless.
    """
    p = Path(path)
    try:
        mode = os.stat(p).st_mode
    except FileNotFoundError:
        raise error(f"{p}: no such file") from None
    except PermissionError:
        raise error(f"{p}: permission denied") from None
    except (OSError, ValueError) as exc:  # ValueError: a NUL byte in the name
        raise error(f"{p}: cannot read: {getattr(exc, 'strerror', None) or exc}") from None
    if not stat.S_ISREG(mode):
        raise error(f"{p}: {_describe(mode)}")
    return p


def read_bytes(
    path: str | os.PathLike[str],
    error: type[QnavError] = MapFormatError,
    limit: int = MAX_TEXT_BYTES,
) -> bytes:
    """The bytes of ``path``; a missing, unreadable, oversized or non-regular file raises ``error``.

    The file is opened with ``O_NONBLOCK`` and checked again on the open descriptor, so a file
    swapped for a FIFO between the check and the open cannot hang the read either.
    """
    p = check_regular(path, error)
    try:
        fd = os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except PermissionError:
        raise error(f"{p}: permission denied") from None
    except OSError as exc:
        raise error(f"{p}: cannot read: {exc.strerror or exc}") from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise error(f"{p}: {_describe(info.st_mode)}")
        if info.st_size > limit:
            raise error(f"{p}: file is {info.st_size} bytes, more than the limit of {limit}")
        with os.fdopen(fd, "rb", closefd=False) as fh:
            data = fh.read(min(info.st_size, limit) + 1)
    except OSError as exc:
        raise error(f"{p}: cannot read: {exc.strerror or exc}") from None
    finally:
        os.close(fd)
    if len(data) > info.st_size:  # grew after the size check: what was read is not the file
        raise error(f"{p}: the file changed while it was being read")
    return data


def read_text(
    path: str | os.PathLike[str],
    error: type[QnavError] = MapFormatError,
    limit: int = MAX_TEXT_BYTES,
) -> str:
    """The text of ``path`` decoded as UTF-8 (a BOM is dropped); bad bytes raise ``error``."""
    data = read_bytes(path, error, limit)
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise error(f"{path}: not a text file (byte {exc.start} is not UTF-8)") from None


def load_toml(text: str, where: str, error: type[QnavError] = MapFormatError) -> dict[str, Any]:
    """Parse ``text`` as TOML; a syntax error, or nesting too deep for the parser's recursion
    (``a = [[[[...`` a hundred thousand deep), is ``error``."""
    import tomllib

    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{where}: not valid TOML: {exc}") from None
    except RecursionError:
        raise error(f"{where}: not valid TOML: nested too deeply") from None


def load_yaml(text: str, where: str, error: type[QnavError] = MapFormatError) -> Any:
    """Parse ``text`` as YAML with PyYAML's safe loader, refusing anchors and aliases.

    An alias repeats a node without its bytes, so a few lines of nested aliases ("billion
    laughs") expand past any memory; no file qnav reads needs one. Also refused: texts over
    :data:`MAX_YAML_BYTES`. A syntax error is ``error`` with line and column.
    """
    import yaml

    if len(text) > MAX_YAML_BYTES:
        raise error(f"{where}: YAML text is {len(text)} characters, more than the limit of {MAX_YAML_BYTES}")
    depth = _bracket_depth(text)
    if depth > MAX_YAML_DEPTH:
        raise error(f"{where}: YAML nested {depth} brackets deep, more than the limit of {MAX_YAML_DEPTH}")
    try:
        loader = yaml.SafeLoader(text)  # its reader refuses control characters at once
    except yaml.YAMLError as exc:
        raise error(f"{where}: not valid YAML ({yaml_problem(exc)})") from None
    try:
        try:
            root = loader.get_single_node()
        except yaml.YAMLError as exc:
            raise error(f"{where}: not valid YAML ({yaml_problem(exc)})") from None
        except RecursionError:
            raise error(f"{where}: not valid YAML (nested too deeply)") from None
        if root is None:
            return None
        _refuse_anchors(root, where, error)
        try:
            return loader.construct_document(root)
        except yaml.YAMLError as exc:
            raise error(f"{where}: not valid YAML ({yaml_problem(exc)})") from None
        except (RecursionError, ValueError, OverflowError) as exc:
            raise error(f"{where}: not valid YAML ({type(exc).__name__})") from None
    finally:
        loader.dispose()


def _bracket_depth(text: str) -> int:
    """The deepest running count of open ``[``/``{`` over ``]``/``}`` (quotes not looked at, so a
    bracket inside a string counts too: an over-estimate, which only a strange file reaches)."""
    import numpy as np

    codes = np.frombuffer(text.encode("utf-32-le"), dtype=np.uint32)
    steps = np.isin(codes, (ord("["), ord("{"))).astype(np.int64) - np.isin(codes, (ord("]"), ord("}")))
    return int(np.cumsum(steps).max(initial=0))


def _refuse_anchors(root: Any, where: str, error: type[QnavError]) -> None:
    """Walk the composed node graph; a node met twice was reached through an alias."""
    import yaml

    seen: set[int] = set()
    stack = [root]
    while stack:
        node = stack.pop()
        if id(node) in seen:
            mark = node.start_mark
            raise error(
                f"{where}: YAML anchors and aliases are not allowed (line {mark.line + 1}, "
                f"column {mark.column + 1}): qnav reads plain YAML only"
            )
        seen.add(id(node))
        if isinstance(node, yaml.MappingNode):
            for key, value in node.value:
                stack.extend((key, value))
        elif isinstance(node, yaml.SequenceNode):
            stack.extend(node.value)


def yaml_problem(exc: Exception) -> str:
    """A one-line summary of a PyYAML error."""
    mark = getattr(exc, "problem_mark", None)
    problem = getattr(exc, "problem", None) or (str(exc).splitlines() or [type(exc).__name__])[0]
    if mark is not None:
        return f"line {mark.line + 1}, column {mark.column + 1}: {problem}"
    return str(problem)
