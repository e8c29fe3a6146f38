"""One entry point for every map: ``load_map("builtin:arena")``, ``load_map("site.yaml")``, ...

The format is chosen by file extension and, when the extension says nothing, by content; both
come from the registry in :mod:`qnav.world.formats`.
"""

from __future__ import annotations

import os
from pathlib import Path

from qnav.errors import ArgumentError, MapFormatError
from qnav.fileio.reading import check_regular
from qnav.world.builtin import PREFIX, load_builtin
from qnav.world.formats import (
    FORMATS,
    SCEN_SUFFIXES,
    SNIFF_BYTES,
    is_scen,
    kind_of_head,
    kind_of_suffix,
    loader_options,
    looks_like_ascii,
    read_as,
    supported_formats,
)
from qnav.world.grid import Grid

__all__ = ["IMAGE_SUFFIXES", "KINDS", "load_map", "load_map_file", "loader_options", "sniff_kind"]

#: The image format's extensions (what a folder of maps is filtered by, with the others).
IMAGE_SUFFIXES = frozenset(FORMATS["image"].suffixes)
KINDS = tuple(FORMATS)


def sniff_kind(path: Path) -> str:
    """Guess a map file's kind from its extension, then from its first bytes. An ASCII
    extension (``.txt``) is believed only when the content looks like an ASCII map; a file no
    format claims is a :class:`MapFormatError` that lists the formats qnav reads."""
    suffix = path.suffix.lower()
    kind = kind_of_suffix(suffix)
    if kind is not None and kind != "ascii":
        return kind
    if suffix in SCEN_SUFFIXES:
        raise MapFormatError(f"{path}: is a .scen scenario file, not a map; run 'qnav scen {path}'")
    check_regular(path)
    try:
        with path.open("rb") as fh:
            head = fh.read(SNIFF_BYTES)
    except OSError as exc:
        raise MapFormatError(f"{path}: cannot read: {exc.strerror or exc}") from None
    if is_scen(head):
        raise MapFormatError(f"{path}: is a .scen scenario file, not a map; run 'qnav scen {path}'")
    if kind == "ascii" and looks_like_ascii(head):
        return kind
    sniffed = None if kind == "ascii" else kind_of_head(head)
    if sniffed is None:
        if kind == "ascii":
            what = f"a {suffix} file whose text is not an ASCII map of . # @ S G"
        else:
            what = f"no reader recognises {'a ' + suffix + ' file' if suffix else 'its content'}"
        raise MapFormatError(f"{path}: unsupported map format ({what}); use one of: {supported_formats()}")
    return sniffed


def load_map_file(path: str | os.PathLike[str], kind: str | None = None, **options: object) -> Grid:
    """Load the map file ``path`` of the given ``kind`` (guessed when ``None``).

    ``options`` are the loader's keyword options (``swamp_free``, ``water_free`` for MovingAI;
    ``unknown_free``, ``strict`` for ROS; ``unknown_free``, ``topic`` for MCAP bags;
    ``threshold``, ``negate`` for images). An option that
    applies to another kind of map is ignored; one no loader knows is an :class:`ArgumentError`.
    """
    p = Path(path)
    return read_as(kind or sniff_kind(p), p, options)


def load_map(spec: str | os.PathLike[str], **options: object) -> Grid:
    """Load a map from a path or ``builtin:NAME``. See :func:`load_map_file` for ``options``."""
    text = os.fspath(spec)
    if not text.strip():
        # Path("") is the current folder, which would give a puzzling "is a folder" error.
        raise ArgumentError("map: the map name is empty; give a file or builtin:NAME")
    if text.startswith(PREFIX):
        return load_builtin(text, **options)
    return load_map_file(text, **options)
