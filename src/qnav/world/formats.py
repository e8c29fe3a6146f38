"""The map file formats, in one registry: ``kind -> reader, writer, suffixes, sniffing, options``.

Every other module asks this registry: :mod:`qnav.world.load` picks a format by suffix, then by
content; :mod:`qnav.world.builtin` reads the shipped maps through it; the CLI builds its
"map loading" flags from the formats' :class:`LoaderOption` values. Adding a format is one module
(a ``read_X(path, *, option=...) -> Grid`` function, and a writer if it has one) plus one entry in
:data:`FORMATS`.

Readers are named by module and function and imported on first use, so that importing
``qnav.world`` does not pull in Pillow or PyYAML.
"""

from __future__ import annotations

import importlib
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

from qnav.errors import ArgumentError
from qnav.world.ascii import ASCII_BLOCKED, ASCII_FREE
from qnav.world.grid import Grid

#: How many leading bytes of a file the sniffers see.
SNIFF_BYTES = 64


@dataclass(frozen=True)
class LoaderOption:
    """One keyword option of a format's reader, and the CLI flag that sets it.

    ``words`` makes a boolean a two-word choice (``--swamp free|blocked``: the first word means
    ``True``); a boolean without words is a switch (``--negate``), which must default to false.
    ``bounds`` ``(low, high)`` refuses a number outside ``(low, high]`` before any file is read.
    ``metavar`` makes the flag take a string (``--map-topic NAME``; default ``None``).
    ``flag`` ``None``: the option is for library callers only. Two formats may share an option
    (the same object): the CLI then has one flag for both.
    """

    keyword: str
    default: bool | float | str | None
    help: str
    flag: str | None = None
    words: tuple[str, str] | None = None
    bounds: tuple[float, float] | None = None
    metavar: str | None = None

    @property
    def dest(self) -> str:
        """The ``argparse`` attribute of the flag (``--unknown-free`` -> ``unknown_free``)."""
        return (self.flag or "--" + self.keyword).removeprefix("--").replace("-", "_")


@dataclass(frozen=True)
class MapFormat:
    """One map file format.

    ``reader`` and ``writer`` are ``"module:function"`` names (``writer`` ``None``: qnav does not
    write this format). ``suffixes`` are lower-case file extensions that choose this format;
    ``sniff`` says, from a file's first :data:`SNIFF_BYTES` bytes, whether the file is of this
    format (``None``: only by suffix, or as the fallback). ``options`` are the reader's keyword
    options, in the order the CLI lists them.
    """

    kind: str
    description: str
    reader: str
    suffixes: tuple[str, ...]
    writer: str | None = None
    sniff: Callable[[bytes], bool] | None = None
    options: tuple[LoaderOption, ...] = ()

    def read(self, path: str | os.PathLike[str], **options: object) -> Grid:
        """Read the map at ``path`` with this format's reader and ``options``."""
        return _resolve(self.reader)(path, **options)

    def write(self, grid: Grid, path: str | os.PathLike[str], *, force: bool = False) -> object:
        """Write ``grid`` to ``path`` in this format (what the writer returns: the path(s))."""
        if self.writer is None:
            raise ArgumentError(f"qnav does not write {self.kind} maps")
        return _resolve(self.writer)(grid, path, force=force)

    @property
    def option_names(self) -> frozenset[str]:
        return frozenset(o.keyword for o in self.options)


def _resolve(name: str) -> Callable[..., object]:
    module, _, function = name.partition(":")
    return getattr(importlib.import_module(module), function)  # type: ignore[no-any-return]


def _text(head: bytes) -> bytes:
    """The head, lower-case, without a UTF-8 BOM (which says nothing of the kind)."""
    return head.removeprefix(b"\xef\xbb\xbf").lower()


def _is_movingai(head: bytes) -> bool:
    return _text(head).startswith(b"type ")


def _is_ros(head: bytes) -> bool:
    text = _text(head)
    return text.startswith(b"image:") or b"resolution:" in text


def _is_mcap(head: bytes) -> bool:
    return head.startswith(b"\x89MCAP0\r\n")


def _is_image(head: bytes) -> bool:
    return (
        head[:2] in (b"P1", b"P2", b"P3", b"P4", b"P5", b"P6", b"BM")
        or head.startswith((b"\x89PNG", b"GIF8", b"II*\x00", b"MM\x00*"))
        or head[:3] == b"\xff\xd8\xff"
    )


def looks_like_ascii(head: bytes) -> bool:
    """True when the head reads as an ASCII map (:mod:`qnav.world.ascii`): outside ``;``
    comments, most characters but spaces are the map's (``. # @ S G``), so a drawing with a
    typo is still read as one (and the reader names the typo). An empty head counts (the reader
    then says the file is empty); a JSON object, a binary file or prose does not."""
    text = head.removeprefix(b"\xef\xbb\xbf").decode("ascii", errors="replace")
    drawn = "".join(
        line for line in text.replace("\r", "\n").split("\n") if not line.lstrip().startswith(";")
    )
    marks = [c for c in drawn if not c.isspace()]
    return sum(c in _ASCII_MARKS for c in marks) * 2 > len(marks) if marks else not drawn.strip()


_ASCII_MARKS = (ASCII_FREE | ASCII_BLOCKED) - {" "}


def is_scen(head: bytes) -> bool:
    """True for the head of a MovingAI ``.scen`` file (a scenario list, not a map)."""
    return _text(head).startswith(b"version ")


#: Extensions of scenario files, which are refused as maps with a pointer to ``qnav scen``.
SCEN_SUFFIXES = (".scen",)

#: ``--unknown-free``: read by ROS maps and MCAP bags alike.
UNKNOWN_FREE = LoaderOption(
    "unknown_free",
    False,
    "ROS maps and MCAP bags: treat unknown cells as free (default: blocked)",
    flag="--unknown-free",
)

#: The formats, in sniffing order (the first whose ``sniff`` accepts a file wins); a file that
#: none claims is refused (:func:`unsupported`), never guessed.
FORMATS: dict[str, MapFormat] = {
    f.kind: f
    for f in (
        MapFormat(
            "movingai",
            "MovingAI benchmark grid (.map)",
            "qnav.world.movingai:read_map",
            (".map",),
            writer="qnav.world.movingai:write_map",
            sniff=_is_movingai,
            options=(
                LoaderOption(
                    "swamp_free",
                    True,
                    "MovingAI 'S' (swamp) cells (default: free)",
                    flag="--swamp",
                    words=("free", "blocked"),
                ),
                LoaderOption(
                    "water_free",
                    False,
                    "MovingAI 'W' (water) cells (default: blocked)",
                    flag="--water",
                    words=("free", "blocked"),
                ),
            ),
        ),
        MapFormat(
            "ros",
            "ROS map_server map (.yaml beside its image)",
            "qnav.world.ros:read_ros",
            (".yaml", ".yml"),
            writer="qnav.world.ros:write_ros",
            sniff=_is_ros,
            options=(
                UNKNOWN_FREE,
                LoaderOption("strict", False, "ROS maps: compare with > and < as nav2 does, not >= and <="),
            ),
        ),
        MapFormat(
            "mcap",
            "ROS 2 bag (.mcap): its last nav_msgs/OccupancyGrid",
            "qnav.world.bag:read_mcap",
            (".mcap",),
            writer="qnav.world.bag:write_mcap",
            sniff=_is_mcap,
            options=(
                UNKNOWN_FREE,
                LoaderOption(
                    "topic",
                    None,
                    "MCAP bags: the OccupancyGrid topic to read (default: the bag's first)",
                    flag="--map-topic",
                    metavar="TOPIC",
                ),
            ),
        ),
        MapFormat(
            "ascii",
            "ASCII drawing ('.' free, '#' wall, S and G)",
            "qnav.world.ascii:read_ascii",
            (".txt", ".ascii", ".asc"),
            writer="qnav.world.ascii:write_ascii",
            sniff=looks_like_ascii,
        ),
        MapFormat(
            "image",
            "drawn picture: light pixels free",
            "qnav.world.image:read_image",
            (".png", ".pgm", ".pnm", ".ppm", ".bmp", ".jpg", ".jpeg", ".gif", ".tif", ".tiff"),
            sniff=_is_image,
            options=(
                LoaderOption(
                    "threshold",
                    0.5,
                    "images: grey level in (0,1] at or above which a pixel is free",
                    flag="--threshold",
                    bounds=(0.0, 1.0),
                ),
                LoaderOption("negate", False, "images: dark pixels are free", flag="--negate"),
            ),
        ),
    )
}


def map_format(kind: str) -> MapFormat:
    """The registered format ``kind``, else :class:`ArgumentError` listing the kinds."""
    try:
        return FORMATS[kind]
    except KeyError:
        raise ArgumentError(f"map kind {kind!r} is not one of {', '.join(FORMATS)}") from None


def kind_of_suffix(suffix: str) -> str | None:
    """The kind whose suffixes hold ``suffix`` (any case), or ``None``."""
    suffix = suffix.lower()
    return next((f.kind for f in FORMATS.values() if suffix in f.suffixes), None)


def kind_of_head(head: bytes) -> str | None:
    """The kind of a file from its first bytes: the first format whose sniffer accepts them
    (``None``: no format does)."""
    return next((f.kind for f in FORMATS.values() if f.sniff is not None and f.sniff(head)), None)


def supported_formats() -> str:
    """The formats qnav reads, for an error's "use one of ..." (``ascii (.txt .ascii .asc)``, ...)."""
    return ", ".join(
        f"{f.kind} ({' '.join(f.suffixes[:4])}{' ...' if len(f.suffixes) > 4 else ''})"
        for f in FORMATS.values()
    )


def map_suffixes() -> frozenset[str]:
    """Every file extension a format claims (what a folder of maps is filtered by)."""
    return frozenset(s for f in FORMATS.values() for s in f.suffixes)


def loader_options() -> dict[str, set[str]]:
    """The keyword options each map kind's reader accepts."""
    return {kind: set(f.option_names) for kind, f in FORMATS.items()}


def cli_options() -> list[LoaderOption]:
    """The loader options that have a CLI flag, in the order the CLI lists them (an option two
    formats share, once)."""
    every = [o for f in FORMATS.values() for o in f.options if o.flag is not None]
    return list(dict.fromkeys(every))


def read_as(kind: str, path: str | os.PathLike[str], options: Mapping[str, object]) -> Grid:
    """Read ``path`` as a ``kind`` map. ``options`` may hold any format's options (each reader
    gets its own); one that no format knows is an :class:`ArgumentError`."""
    fmt = map_format(kind)
    every = set().union(*loader_options().values())
    unknown = sorted(set(options) - every)
    if unknown:
        raise ArgumentError(f"unknown map option(s) {', '.join(unknown)}; known: {', '.join(sorted(every))}")
    mine = {k: v for k, v in options.items() if k in fmt.option_names}
    return fmt.read(Path(path), **mine)
