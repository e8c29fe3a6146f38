"""One entry point for every map: ``load_map("builtin:arena")``, ``load_map("site.yaml")``, ...

The format is chosen by file extension and, when the extension says nothing, by content.
"""

from __future__ import annotations

import inspect
import os
from collections.abc import Callable
from pathlib import Path

from qnav.errors import ArgumentError, MapFormatError
from qnav.world.grid import Grid

IMAGE_SUFFIXES = frozenset({".png", ".pgm", ".pnm", ".ppm", ".bmp", ".jpg", ".jpeg", ".gif", ".tif", ".tiff"})
KINDS = ("movingai", "ros", "ascii", "image")


def _loader(kind: str) -> Callable[..., Grid]:
    if kind == "movingai":
        from qnav.world.movingai import read_map

        return read_map
    if kind == "ros":
        from qnav.world.ros import read_ros

        return read_ros
    if kind == "ascii":
        from qnav.world.ascii import read_ascii

        return read_ascii
    if kind == "image":
        from qnav.world.image import read_image

        return read_image
    raise ArgumentError(f"map kind {kind!r} is not one of {', '.join(KINDS)}")


def _option_names(kind: str) -> set[str]:
    params = inspect.signature(_loader(kind)).parameters.values()
    return {p.name for p in params if p.kind is inspect.Parameter.KEYWORD_ONLY}


def loader_options() -> dict[str, set[str]]:
    """The keyword options each map kind's loader accepts."""
    return {kind: _option_names(kind) for kind in KINDS}


def sniff_kind(path: Path) -> str:
    """Guess a map file's kind from its extension, then from its first bytes."""
    suffix = path.suffix.lower()
    if suffix == ".map":
        return "movingai"
    if suffix in (".yaml", ".yml"):
        return "ros"
    if suffix in IMAGE_SUFFIXES:
        return "image"
    if suffix == ".scen":
        raise MapFormatError(f"{path}: is a .scen scenario file, not a map; run 'qnav scen {path}'")
    if suffix in (".txt", ".ascii", ".asc"):
        return "ascii"
    try:
        with path.open("rb") as fh:
            head = fh.read(64)
    except FileNotFoundError:
        raise MapFormatError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise MapFormatError(f"{path}: is a folder, not a map file") from None
    except OSError as exc:
        raise MapFormatError(f"{path}: cannot read: {exc.strerror or exc}") from None
    text = head.removeprefix(b"\xef\xbb\xbf").lower()  # a UTF-8 BOM says nothing of the kind
    if text.startswith(b"type "):
        return "movingai"
    if text.startswith(b"version "):
        raise MapFormatError(f"{path}: is a .scen scenario file, not a map; run 'qnav scen {path}'")
    if text.startswith(b"image:") or b"resolution:" in text:
        return "ros"
    if (
        head[:2] in (b"P1", b"P2", b"P3", b"P4", b"P5", b"P6", b"BM")
        or head.startswith((b"\x89PNG", b"GIF8", b"II*\x00", b"MM\x00*"))
        or head[:3] == b"\xff\xd8\xff"
    ):
        return "image"
    return "ascii"


def load_map_file(path: str | os.PathLike[str], kind: str | None = None, **options: object) -> Grid:
    """Load the map file ``path`` of the given ``kind`` (guessed when ``None``).

    ``options`` are the loader's keyword options (``swamp_free``, ``water_free`` for MovingAI;
    ``unknown_free``, ``strict`` for ROS; ``threshold``, ``negate`` for images). An option that
    applies to another kind of map is ignored; one no loader knows is an :class:`ArgumentError`.
    """
    p = Path(path)
    kind = kind or sniff_kind(p)
    known = loader_options()
    every = set().union(*known.values())
    unknown = sorted(set(options) - every)
    if unknown:
        raise ArgumentError(f"unknown map option(s) {', '.join(unknown)}; known: {', '.join(sorted(every))}")
    mine = {k: v for k, v in options.items() if k in known[kind]}
    return _loader(kind)(p, **mine)


def load_map(spec: str | os.PathLike[str], **options: object) -> Grid:
    """Load a map from a path or ``builtin:NAME``. See :func:`load_map_file` for ``options``."""
    text = os.fspath(spec)
    from qnav.world.builtin import PREFIX, load_builtin

    if not text.strip():
        # Path("") is the current folder, which would give a puzzling "is a folder" error.
        raise ArgumentError("map: the map name is empty; give a file or builtin:NAME")

    if text.startswith(PREFIX):
        return load_builtin(text, **options)
    return load_map_file(text, **options)
