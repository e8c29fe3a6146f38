"""ROS map_server maps: a YAML file of metadata next to an occupancy image.

The format and its interpretation follow nav2_map_server's ``map_io.cpp``::

    image: map.pgm                       # relative to the YAML's folder, or absolute
    resolution: 0.05                     # metres per pixel, > 0
    origin: [-10.0, -10.0, 0.0]          # x, y, yaw of the LOWER-LEFT pixel (m, m, rad)
    negate: 0                            # 0/1 or false/true
    occupied_thresh: 0.65
    free_thresh: 0.196
    mode: trinary                        # optional: trinary (default) | scale | raw

Keys other than these are ignored. ``negate`` is required by nav2; a missing one is read as 0.
``mode`` is matched case-insensitively, and a number PyYAML leaves as a string (``1e-3``, which
YAML 1.1 does not call a float) is still read as a number.

**Pixels to cells.** A pixel's *shade* is the mean of its R, G and B samples divided by the image's
full-scale value (255 for 8-bit images, 65535 or the PGM's maxval for 16-bit ones); a grey
pixel's shade is simply ``v / maxval``. Its occupancy is ``occ = 1 - shade``, or ``occ = shade``
with ``negate``. Then, per ``mode``:

* ``trinary``: occupied if ``occ >= occupied_thresh``, else free if ``occ <= free_thresh``,
  else unknown. As in nav2, an image with an alpha channel has the alpha (opacity) averaged in
  with R, G and B before computing the shade.
* ``scale``: a pixel that is not fully opaque is unknown; otherwise the same two tests. nav2 gives
  the cells between the thresholds a graded cost ``rint((occ - free) / (occ_t - free) * 100)``; a
  boolean grid has no use for a cost, so those cells are *unknown* (blocked unless
  ``unknown_free``), except that a cost rounding to 0 is free and one reaching 100 is occupied,
  exactly where nav2 would publish 0 and 100.
* ``raw``: the value ``round(shade * 255)`` (negate is not applied) *is* the occupancy: 0 is free,
  1..100 are occupied (any cost counts as an obstacle), anything above 100 (e.g. 255) is unknown,
  which is what nav2 publishes for them.

nav2's map_io.cpp compares strictly (``occupied_thresh < occ``, ``occ < free_thresh``); by
default this module uses ``>=`` and ``<=`` so that a pixel exactly on a threshold takes that side.
Pass ``strict=True`` for nav2's comparisons. The two differ only for pixels whose ``occ`` equals a
threshold exactly (e.g. v = 204 with ``free_thresh: 0.2``), which none of the shipped maps has.
``occ`` is computed as one correctly rounded division (``(255 - v) / 255``), so such ties are
decided as in exact arithmetic.

Image row 0 is the top of the map, which is also row 0 of :class:`~qnav.world.grid.Grid`.
"""

from __future__ import annotations

import math
import os
import re
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from qnav.errors import MapFormatError
from qnav.fileio.reading import MAX_YAML_BYTES, load_yaml, read_text
from qnav.fileio.writing import atomic_write_bytes
from qnav.world.grid import Grid
from qnav.world.image import Pixels, read_pixels
from qnav.world.pgm import pgm_header

__all__ = [
    "FREE_PIXEL",
    "OCCUPIED_PIXEL",
    "UNKNOWN_PIXEL",
    "WRITE_FREE_THRESH",
    "WRITE_OCCUPIED_THRESH",
    "read_ros",
    "write_ros",
]

MODES = ("trinary", "scale", "raw")
REQUIRED_KEYS = ("image", "resolution", "origin", "occupied_thresh", "free_thresh")

#: Pixel values :func:`write_ros` uses, the same as nav2's map_saver.
FREE_PIXEL, OCCUPIED_PIXEL, UNKNOWN_PIXEL = 254, 0, 205
#: Thresholds :func:`write_ros` declares. 205 has occ = 50/255 = 0.19608 > 0.196 (unknown) and
#: 254 has occ = 0.0039 (free); 0 has occ = 1 >= 0.65 (occupied), with either comparison rule.
WRITE_OCCUPIED_THRESH, WRITE_FREE_THRESH = 0.65, 0.196

# Codes of the intermediate nav2-style occupancy array (the OccupancyGrid values).
_FREE, _OCCUPIED, _UNKNOWN = 0, 100, -1
# A YAML 1.1 float PyYAML would otherwise leave as a string, e.g. "1e-3".
_NUMBER = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")


def read_ros(yaml_path: str | os.PathLike[str], *, unknown_free: bool = False, strict: bool = False) -> Grid:
    """Load a ROS map_server map (YAML metadata plus image).

    Args:
        yaml_path: the map's YAML file.
        unknown_free: treat unknown cells as free (by default they are blocked). Either way the
            :attr:`Grid.unknown` mask records which cells were unknown.
        strict: compare with ``>``/``<`` as nav2 does instead of ``>=``/``<=`` (see the module
            docstring).

    Returns:
        A :class:`Grid` of the image's shape ``(H, W)`` (row 0 = top of the image), with
        ``resolution`` in metres per cell, ``origin`` = ``(x, y, yaw)`` of the lower-left cell,
        the ``unknown`` mask, ``name`` = the YAML file's stem and ``source`` = ``yaml_path``.

    Raises:
        MapFormatError: a one-line message naming the file and the fault, for an unreadable or
            malformed YAML, a missing or invalid key, or a missing or unreadable image.
    """
    meta = _load_yaml(yaml_path)
    try:
        pixels = read_pixels(meta["image"])
    except MapFormatError as exc:
        # Name the YAML too: the user gave that file, not the image it points at.
        raise MapFormatError(f"{yaml_path}: image {exc}") from exc
    occupancy = _occupancy(pixels, meta, strict)
    unknown = occupancy == _UNKNOWN
    free = occupancy == _FREE
    if unknown_free:
        free |= unknown
    return Grid(
        free,
        name=Path(yaml_path).stem,
        source=str(yaml_path),
        resolution=meta["resolution"],
        origin=meta["origin"],
        unknown=unknown,
    )


class _MapDumper(yaml.SafeDumper):
    """``yaml.safe_dump``'s dumper, except that a string holding a character outside printable
    ASCII is written double-quoted, with escapes: in a plain or single-quoted scalar YAML folds
    line-break characters such as U+0085, so an image named with one would read back as another."""


def _quoted_if_needed(dumper: yaml.SafeDumper, value: str) -> yaml.ScalarNode:
    plain = all(c.isascii() and c.isprintable() for c in value)
    return dumper.represent_scalar("tag:yaml.org,2002:str", value, style=None if plain else '"')


_MapDumper.add_representer(str, _quoted_if_needed)


def write_ros(
    grid: Grid,
    yaml_path: str | os.PathLike[str],
    *,
    image_name: str | None = None,
    force: bool = False,
) -> tuple[Path, Path]:
    """Save ``grid`` as a ROS map: an 8-bit P5 PGM plus a trinary YAML, both written atomically.

    Pixels are 254 for free cells, 205 for unknown ones and 0 for the rest, like nav2's
    map_saver; a cell marked both free and unknown (a map loaded with ``unknown_free``) is written
    as unknown. The YAML declares ``mode: trinary``, the grid's resolution (1.0 if it has none) and
    origin (``[0, 0, 0]`` if none), ``negate: 0``, ``occupied_thresh: 0.65`` and
    ``free_thresh: 0.196``, so :func:`read_ros` returns the same ``free`` and ``unknown`` masks
    (for a grid whose unknown cells are blocked) and the same resolution and origin, exactly.

    Args:
        grid: the map to save.
        yaml_path: the YAML file to write.
        image_name: the image's file name, relative to the YAML's folder (or absolute);
            by default the YAML's stem plus ``.pgm``.
        force: replace existing files.

    Returns:
        ``(yaml_path, image_path)``.

    Raises:
        MapFormatError: a file exists and ``force`` is false, or a file cannot be written.
    """
    yaml_file = Path(yaml_path)
    image_ref = image_name if image_name is not None else yaml_file.stem + ".pgm"
    if not image_ref:
        raise MapFormatError(f"{yaml_file}: image_name must not be empty")
    image_file = Path(image_ref) if Path(image_ref).is_absolute() else yaml_file.parent / image_ref
    if not force:
        for target in (yaml_file, image_file):
            if target.exists():
                raise MapFormatError(f"{target} exists; pass force=True (CLI: --force) to overwrite")

    raster = np.full(grid.shape, OCCUPIED_PIXEL, dtype=np.uint8)
    raster[grid.free] = FREE_PIXEL
    if grid.unknown is not None:
        raster[grid.unknown] = UNKNOWN_PIXEL
    resolution = grid.resolution if grid.resolution is not None else 1.0
    origin = grid.origin if grid.origin is not None else (0.0, 0.0, 0.0)
    meta = {
        "image": image_ref,
        "mode": "trinary",
        "resolution": float(resolution),
        "origin": [float(v) for v in origin],
        "negate": 0,
        "occupied_thresh": WRITE_OCCUPIED_THRESH,
        "free_thresh": WRITE_FREE_THRESH,
    }
    # PyYAML writes each float as its repr (made a YAML 1.1 float), so it reads back exactly;
    # the origin stays a one-line flow list as map_saver writes it.
    text = yaml.dump(meta, Dumper=_MapDumper, sort_keys=False, default_flow_style=None, allow_unicode=True)
    header = pgm_header(grid.width, grid.height, 255, comment=f"CREATOR: qnav {float(resolution)!r} m/pix")
    # Both files were checked above; the image goes first so the YAML never names a missing one.
    atomic_write_bytes(image_file, header + raster.tobytes(), force=True, error=MapFormatError)
    atomic_write_bytes(yaml_file, text.encode("utf-8"), force=True, error=MapFormatError)
    return yaml_file, image_file


# -- metadata -------------------------------------------------------------------------------


def _load_yaml(yaml_path: str | os.PathLike[str]) -> dict[str, Any]:
    """Parse and validate the YAML; return image (a Path), resolution, origin, thresholds, ..."""
    where = str(yaml_path)
    text = read_text(yaml_path, limit=MAX_YAML_BYTES)
    doc = load_yaml(text, where)
    if not isinstance(doc, dict):
        kind = "empty" if doc is None else f"a {type(doc).__name__}"
        raise MapFormatError(f"{where}: expected a mapping of map_server keys, the YAML is {kind}")
    for key in REQUIRED_KEYS:
        if key not in doc:
            raise MapFormatError(f"{where}: missing required key '{key}'")

    image = doc["image"]
    if not isinstance(image, str) or not image.strip():
        raise MapFormatError(f"{where}: 'image' must be a file name, got {image!r}")
    image_path = Path(image)
    if not image_path.is_absolute():
        image_path = Path(yaml_path).parent / image_path

    resolution = _number(doc["resolution"], "resolution", where)
    if resolution <= 0:
        raise MapFormatError(f"{where}: 'resolution' must be positive, got {resolution}")

    origin = doc["origin"]
    if not isinstance(origin, list) or len(origin) != 3:
        raise MapFormatError(f"{where}: 'origin' must be a list [x, y, yaw], got {origin!r}")
    origin_xyz = tuple(_number(v, "origin", where) for v in origin)

    thresholds = {}
    for key in ("occupied_thresh", "free_thresh"):
        value = _number(doc[key], key, where)
        if not 0.0 <= value <= 1.0:
            raise MapFormatError(f"{where}: '{key}' must be in [0, 1], got {value}")
        thresholds[key] = value
    if thresholds["free_thresh"] > thresholds["occupied_thresh"]:
        raise MapFormatError(
            f"{where}: thresholds out of order: free_thresh {thresholds['free_thresh']} > "
            f"occupied_thresh {thresholds['occupied_thresh']}"
        )

    negate = doc.get("negate", 0)  # nav2 requires it; the ROS 1 docs treat 0 as the default
    if isinstance(negate, bool):
        negate = int(negate)
    if not isinstance(negate, int) or negate not in (0, 1):
        raise MapFormatError(f"{where}: 'negate' must be 0, 1, true or false, got {negate!r}")

    mode = doc.get("mode", "trinary")
    if not isinstance(mode, str) or mode.strip().lower() not in MODES:
        raise MapFormatError(f"{where}: unknown mode {mode!r}; expected one of {', '.join(MODES)}")
    return {
        "image": image_path,
        "resolution": resolution,
        "origin": origin_xyz,
        "negate": bool(negate),
        "mode": mode.strip().lower(),
        **thresholds,
    }


def _number(value: object, key: str, where: str) -> float:
    """A finite float from a YAML scalar (int, float, or a numeric string such as ``1e-3``)."""
    numeric = isinstance(value, (int, float)) and not isinstance(value, bool)
    text = isinstance(value, str) and _NUMBER.match(value.strip()) is not None
    number = float(value) if numeric or text else None  # type: ignore[arg-type]
    if number is None or not math.isfinite(number):
        raise MapFormatError(f"{where}: '{key}' must be a finite number, got {value!r}")
    return number


# -- pixels ---------------------------------------------------------------------------------


def _occupancy(pixels: Pixels, meta: dict[str, Any], strict: bool) -> np.ndarray:
    """nav2's OccupancyGrid values for every pixel: ``int8`` ``(H, W)`` of -1, 0 or 100.

    Scale-mode costs strictly between 0 and 100 are reported as unknown (-1); raw-mode costs
    1..99 as occupied (100). See the module docstring.
    """
    mode = meta["mode"]
    total, count = pixels.channel_sum()
    if mode == "trinary" and pixels.alpha is not None:
        # nav2 averages the opacity in with the colour channels in trinary mode.
        total = total + pixels.alpha
        count += 1
    full = float(count * pixels.maxval)
    out = np.full(total.shape, _UNKNOWN, dtype=np.int8)

    if mode == "raw":
        value = np.round(total * (255.0 / full))
        out[value == 0] = _FREE
        out[(value >= 1) & (value <= 100)] = _OCCUPIED
        return out

    # One correctly rounded division of exact integers, rather than nav2's 1.0 - shade, so that
    # e.g. v = 204 gives occ = 51/255 == 0.2 exactly and meets a 0.2 threshold as it should.
    occ = total / full if meta["negate"] else (full - total) / full
    occ_t, free_t = meta["occupied_thresh"], meta["free_thresh"]
    if strict:
        occupied, free = occ > occ_t, occ < free_t
    else:
        occupied, free = occ >= occ_t, occ <= free_t
    free &= ~occupied  # the occupied test comes first, as in nav2
    out[occupied] = _OCCUPIED
    out[free] = _FREE
    if mode == "scale":
        between = ~(occupied | free)
        if occ_t > free_t:
            cost = np.rint((occ[between] - free_t) / (occ_t - free_t) * 100.0)
            band = out[between]
            band[cost <= 0] = _FREE
            band[cost >= 100] = _OCCUPIED
            out[between] = band
        if pixels.alpha is not None:
            out[pixels.alpha < pixels.maxval] = _UNKNOWN
    return out
