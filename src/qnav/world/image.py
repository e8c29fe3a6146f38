"""Occupancy grids from ordinary images (PNG, BMP, JPEG, GIF, TIFF, PGM, ...).

:func:`read_pixels` decodes any image into integer samples plus an optional alpha channel; Netpbm
greymaps and pixmaps go through :mod:`qnav.world.pgm` (exact, 16-bit aware), everything else
through Pillow. :func:`read_image` thresholds the result into a :class:`~qnav.world.grid.Grid`
for a drawn floor plan: light pixels are floor, dark pixels are walls. The ROS loader
(:mod:`qnav.world.ros`) uses :func:`read_pixels` too.
"""

from __future__ import annotations

import math
import os
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image

from qnav.errors import MapFormatError
from qnav.fileio.reading import check_regular
from qnav.world.grid import Grid, check_size
from qnav.world.pgm import read_pnm

__all__ = ["Pixels", "read_image", "read_pixels"]

_NETPBM_MAGIC = (b"P2", b"P3", b"P5", b"P6")
#: Pillow modes that are converted before reading, to the mode given.
_CONVERT = {
    "1": "L",
    "La": "LA",
    "PA": "RGBA",
    "RGBa": "RGBA",
    "RGBX": "RGB",
    "CMYK": "RGB",
    "YCbCr": "RGB",
    "LAB": "RGB",
    "HSV": "RGB",
}
_SIXTEEN_BIT = ("I;16", "I;16L", "I;16B", "I;16N")


@dataclass(frozen=True)
class Pixels:
    """Decoded image samples.

    Attributes:
        samples: integer array of shape ``(H, W)`` (grey) or ``(H, W, 3)`` (RGB), row 0 at the
            top, values in ``0..maxval``.
        alpha: ``(H, W)`` opacity in ``0..maxval`` (``maxval`` = opaque), or ``None`` if the image
            has no alpha channel.
        maxval: the value of full intensity (255 for 8-bit images, 65535 for 16-bit ones, or a
            PGM's own maxval).
    """

    samples: np.ndarray
    alpha: np.ndarray | None
    maxval: int

    @property
    def shape(self) -> tuple[int, int]:
        """``(H, W)``."""
        return (int(self.samples.shape[0]), int(self.samples.shape[1]))

    def channel_sum(self) -> tuple[np.ndarray, int]:
        """The sum of the colour samples per pixel (``float64``, ``(H, W)``) and how many there are.

        A grey image counts as three equal channels, so ``sum / count`` is the mean of R, G and B
        for every image, the way ROS map_server turns colour into grey.
        """
        if self.samples.ndim == 3:
            return self.samples.sum(axis=2, dtype=np.float64), 3
        return self.samples.astype(np.float64) * 3.0, 3


def read_pixels(path: str | os.PathLike[str]) -> Pixels:
    """Decode the image at ``path`` (any format Pillow reads, plus exact PGM/PPM).

    Palette images are expanded to RGB (RGBA when they have a transparent colour), bitmaps to 0 and
    255, and CMYK/YCbCr/... to RGB. 16-bit greyscale images keep their 16 bits (``maxval`` 65535).
    Sizes are checked with :func:`~qnav.world.grid.check_size` before decoding; Pillow's own
    decompression-bomb limit (about 179 M pixels) is stricter and applies to non-Netpbm files.

    Raises:
        MapFormatError: the file is missing, not an image, truncated, of an unsupported pixel type
            (floating point) or absurdly large.
    """
    where = str(path)
    file = check_regular(path)
    try:
        with file.open("rb") as handle:
            magic = handle.read(2)
    except OSError as exc:
        raise MapFormatError(f"{where}: cannot read: {exc.strerror or exc}") from exc
    if magic in _NETPBM_MAGIC:
        samples, maxval = read_pnm(file)
        return Pixels(samples, None, maxval)
    return _read_with_pillow(file, where)


def read_image(path: str | os.PathLike[str], *, threshold: float = 0.5, negate: bool = False) -> Grid:
    """Load a drawn map: a cell is free when its pixel is light enough.

    Each pixel's brightness is the mean of its R, G and B samples over the full-scale value
    (``[0, 1]``; alpha does not count). A pixel is free when ``brightness >= threshold``, or with
    ``negate=True`` when ``1 - brightness >= threshold`` (dark floor, light walls). A fully
    transparent pixel is always blocked. Row 0 of the image is row 0 (the top) of the grid.

    Args:
        path: the image file.
        threshold: in ``(0, 1]``.
        negate: swap the meaning of light and dark.

    Returns:
        A :class:`Grid` of the image's shape ``(H, W)``, named after the file's stem, without a
        metric frame (``resolution`` and ``origin`` are ``None``) or unknown mask.

    Raises:
        MapFormatError: bad threshold, or see :func:`read_pixels`.
    """
    where = str(path)
    if isinstance(threshold, bool) or not isinstance(threshold, (int, float)):
        raise MapFormatError(f"{where}: threshold must be a number in (0, 1], got {threshold!r}")
    if not (math.isfinite(threshold) and 0.0 < threshold <= 1.0):
        raise MapFormatError(f"{where}: threshold {threshold} is outside (0, 1]")
    pixels = read_pixels(path)
    total, count = pixels.channel_sum()
    full = float(count * pixels.maxval)
    # One correctly rounded division each way, so a pixel exactly at the threshold is free.
    level = (full - total) / full if negate else total / full
    free = level >= threshold
    if pixels.alpha is not None:
        free &= pixels.alpha > 0
    return Grid(free, name=Path(path).stem, source=where)


# -- helpers --------------------------------------------------------------------------------


def _read_with_pillow(file: Path, where: str) -> Pixels:
    try:
        # We enforce our own size limit (check_size) before decoding, so Pillow's
        # decompression-bomb warning would only be noise; its hard error is still caught below.
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            with Image.open(file) as image:
                width, height = image.size
                check_size(height, width, where)
                image.load()
                return _pixels_from_pillow(image, where)
    except MapFormatError:
        raise
    except Image.DecompressionBombError as exc:
        raise MapFormatError(f"{where}: image is absurdly large ({exc})") from exc
    except (OSError, SyntaxError, ValueError, EOFError) as exc:
        # UnidentifiedImageError is an OSError; truncated files raise OSError or SyntaxError.
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise MapFormatError(f"{where}: not a readable image ({reason})") from exc


def _pixels_from_pillow(image: Image.Image, where: str) -> Pixels:
    mode = image.mode
    if mode == "P":
        image = image.convert("RGBA" if "transparency" in image.info else "RGB")
    elif mode in _CONVERT:
        image = image.convert(_CONVERT[mode])
    mode = image.mode
    if mode in _SIXTEEN_BIT:
        return Pixels(np.asarray(image).astype(np.uint16), None, 65535)
    if mode == "I":
        # Pillow opens 16-bit greyscale PNGs (and 32-bit TIFFs) as 32-bit integers.
        samples = np.asarray(image)
        if samples.min() < 0 or samples.max() > 65535:
            raise MapFormatError(f"{where}: 32-bit integer samples are not supported")
        return Pixels(samples.astype(np.uint16), None, 65535)
    if mode == "L":
        return Pixels(np.asarray(image).astype(np.uint8), None, 255)
    if mode == "LA":
        grey_alpha = np.asarray(image)
        return Pixels(grey_alpha[:, :, 0].copy(), grey_alpha[:, :, 1].copy(), 255)
    if mode == "RGB":
        return Pixels(np.asarray(image).astype(np.uint8), None, 255)
    if mode == "RGBA":
        rgba = np.asarray(image)
        return Pixels(rgba[:, :, :3].copy(), rgba[:, :, 3].copy(), 255)
    raise MapFormatError(f"{where}: unsupported pixel type {mode!r}; save it as 8-bit grey or RGB")
