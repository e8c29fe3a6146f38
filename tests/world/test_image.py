"""Drawn maps from ordinary images: light is floor, dark is wall."""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from PIL import Image

import qnav
from qnav.errors import MapFormatError
from qnav.world.image import read_image, read_pixels
from qnav.world.pgm import write_pgm

DATA = Path(qnav.__file__).parent / "world" / "data" / "ros"


@settings(max_examples=40, deadline=None)
@given(
    hnp.arrays(bool, st.tuples(st.integers(1, 40), st.integers(1, 40))),
    st.sampled_from([".png", ".bmp", ".pgm", ".gif", ".tif"]),
)
def test_black_and_white_round_trip(free: np.ndarray, suffix: str) -> None:
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / f"plan{suffix}"
        Image.fromarray(np.where(free, 255, 0).astype(np.uint8)).save(path)
        grid = read_image(path)
        dark = read_image(path, negate=True)
    np.testing.assert_array_equal(grid.free, free)
    np.testing.assert_array_equal(dark.free, ~free)


def test_grid_metadata(tmp_path: Path) -> None:
    Image.fromarray(np.full((3, 5), 255, np.uint8)).save(tmp_path / "floor-plan.png")
    grid = read_image(tmp_path / "floor-plan.png")
    assert grid.shape == (3, 5)
    assert grid.name == "floor-plan"
    assert grid.source == str(tmp_path / "floor-plan.png")
    assert grid.resolution is None and grid.origin is None and grid.unknown is None


def test_threshold_and_negate(tmp_path: Path) -> None:
    # Brightness 0, 0.2, 0.502, 0.8, 1.
    Image.fromarray(np.array([[0, 51, 128, 204, 255]], np.uint8)).save(tmp_path / "g.png")
    path = tmp_path / "g.png"
    assert read_image(path).free.tolist() == [[False, False, True, True, True]]  # >= 0.5
    # 204 / 255 is 0.8 and 51 / 255 is 0.2 exactly: a pixel on the threshold is free.
    assert read_image(path, threshold=0.8).free.tolist() == [[False, False, False, True, True]]
    assert read_image(path, threshold=1.0).free.tolist() == [[False, False, False, False, True]]
    # negate: free when 1 - brightness >= threshold (128 is 0.498 dark).
    assert read_image(path, negate=True).free.tolist() == [[True, True, False, False, False]]
    assert read_image(path, negate=True, threshold=0.8).free.tolist() == [[True, True, False, False, False]]
    assert read_image(path, negate=True, threshold=0.81).free.tolist() == [[True, False, False, False, False]]


def test_row_zero_is_the_top(tmp_path: Path) -> None:
    array = np.zeros((4, 3), np.uint8)
    array[0, 2] = 255
    Image.fromarray(array).save(tmp_path / "top.png")
    grid = read_image(tmp_path / "top.png")
    assert grid.free_cells().tolist() == [[2, 0]]  # (x, y)


def test_colour_is_the_mean_of_rgb(tmp_path: Path) -> None:
    # Means 170, 85, 85, 255: pure green is as dark as pure red (no luminance weighting).
    rgb = np.array([[[255, 255, 0], [255, 0, 0], [0, 255, 0], [255, 255, 255]]], np.uint8)
    Image.fromarray(rgb, "RGB").save(tmp_path / "c.png")
    assert read_image(tmp_path / "c.png").free.tolist() == [[True, False, False, True]]
    assert read_image(tmp_path / "c.png", threshold=0.7).free.tolist() == [[False, False, False, True]]


def test_alpha_is_ignored_except_full_transparency(tmp_path: Path) -> None:
    rgba = np.array(
        [[[255, 255, 255, 255], [255, 255, 255, 1], [255, 255, 255, 0], [0, 0, 0, 255]]],
        np.uint8,
    )
    Image.fromarray(rgba, "RGBA").save(tmp_path / "a.png")
    assert read_image(tmp_path / "a.png").free.tolist() == [[True, True, False, False]]
    la = np.array([[[255, 1], [255, 0]]], np.uint8)
    Image.fromarray(la, "LA").save(tmp_path / "la.png")
    assert read_image(tmp_path / "la.png").free.tolist() == [[True, False]]


def test_palette_with_a_transparent_colour(tmp_path: Path) -> None:
    image = Image.fromarray(np.array([[0, 1, 2]], np.uint8), "P")
    image.putpalette([255, 255, 255, 0, 0, 0, 255, 255, 255] + [0] * (256 * 3 - 9))
    image.save(tmp_path / "p.png", transparency=2)
    pixels = read_pixels(tmp_path / "p.png")
    assert pixels.alpha is not None
    assert read_image(tmp_path / "p.png").free.tolist() == [[True, False, False]]


def test_sixteen_bit_images(tmp_path: Path) -> None:
    values = np.array([[0, 32767, 32768, 65535]], np.uint16)
    Image.fromarray(values).save(tmp_path / "deep.png")
    pixels = read_pixels(tmp_path / "deep.png")
    assert pixels.maxval == 65535
    np.testing.assert_array_equal(pixels.samples, values)
    assert read_image(tmp_path / "deep.png").free.tolist() == [[False, False, True, True]]
    # A 16-bit PGM keeps its own maxval: 600 of 1000 is 0.6 bright.
    write_pgm(tmp_path / "deep.pgm", np.array([[400, 600]], np.uint16), maxval=1000)
    assert read_image(tmp_path / "deep.pgm").free.tolist() == [[False, True]]
    assert read_image(tmp_path / "deep.pgm", threshold=0.6).free.tolist() == [[False, True]]


def test_one_bit_and_jpeg_and_ppm(tmp_path: Path) -> None:
    bits = np.zeros((8, 16), bool)
    bits[:, 8:] = True
    Image.fromarray(bits).save(tmp_path / "b.png")
    np.testing.assert_array_equal(read_image(tmp_path / "b.png").free, bits)
    Image.fromarray(bits).save(tmp_path / "b.pbm")
    np.testing.assert_array_equal(read_image(tmp_path / "b.pbm").free, bits)
    Image.fromarray(np.where(bits, 255, 0).astype(np.uint8)).save(tmp_path / "b.jpg")
    grid = read_image(tmp_path / "b.jpg")
    assert grid.free[:, 10:].all() and not grid.free[:, :6].any()
    (tmp_path / "c.ppm").write_bytes(b"P6 2 1 255\n" + bytes([255, 255, 0, 255, 0, 0]))
    assert read_image(tmp_path / "c.ppm").free.tolist() == [[True, False]]


def test_the_shipped_pgm_as_a_drawing() -> None:
    grid = read_image(DATA / "map.pgm")
    # 254 and 205 are light (free), 0 is dark.
    assert grid.free_count == 7939 + 138722
    assert read_image(DATA / "map.pgm", threshold=0.9).free_count == 7939


@pytest.mark.parametrize("threshold", [0, -0.5, 1.01, math.nan, math.inf, "0.5", True, None])
def test_bad_threshold(tmp_path: Path, threshold: object) -> None:
    Image.fromarray(np.zeros((2, 2), np.uint8)).save(tmp_path / "t.png")
    with pytest.raises(MapFormatError) as info:
        read_image(tmp_path / "t.png", threshold=threshold)  # type: ignore[arg-type]
    assert "t.png" in str(info.value) and "threshold" in str(info.value)


@pytest.mark.parametrize(
    "content, fragment",
    [
        (None, "no such file"),
        (b"", "not a readable image"),
        (b"hello, I am text", "not a readable image"),
        (b"BM\x00\x00", "not a readable image"),
        (b"\xff\xd8\xff\xe0garbage", "not a readable image"),
        (b"P5 2 2 255\n\x00", "truncated"),
        (b"P2 1 1 255\nx", "not a number"),
    ],
    ids=["missing", "empty", "text", "bad bmp", "bad jpeg", "truncated pgm", "bad plain pgm"],
)
def test_bad_files(tmp_path: Path, content: bytes | None, fragment: str) -> None:
    path = tmp_path / "broken-drawing.png"
    if content is not None:
        path.write_bytes(content)
    with pytest.raises(MapFormatError) as info:
        read_image(path)
    message = str(info.value)
    assert str(path) in message and fragment in message and "\n" not in message


def test_truncated_png(tmp_path: Path) -> None:
    rng = np.random.default_rng(3)
    Image.fromarray(rng.integers(0, 256, (50, 50, 3), np.uint8)).save(tmp_path / "full.png")
    data = (tmp_path / "full.png").read_bytes()
    (tmp_path / "cut.png").write_bytes(data[: len(data) // 3])
    with pytest.raises(MapFormatError, match=r"cut\.png: not a readable image"):
        read_image(tmp_path / "cut.png")


def test_directory_and_float_images(tmp_path: Path) -> None:
    (tmp_path / "dir.png").mkdir()
    with pytest.raises(MapFormatError, match=r"dir\.png: is a folder"):
        read_image(tmp_path / "dir.png")
    Image.fromarray(np.ones((2, 2), np.float32)).save(tmp_path / "f.tif")
    with pytest.raises(MapFormatError, match=r"f\.tif: unsupported pixel type 'F'"):
        read_image(tmp_path / "f.tif")


def test_absurd_declared_size_is_refused_before_decoding(tmp_path: Path) -> None:
    import struct
    import zlib

    def chunk(kind: bytes, data: bytes) -> bytes:
        crc = struct.pack(">I", zlib.crc32(kind + data))
        return struct.pack(">I", len(data)) + kind + data + crc

    header = struct.pack(">IIBBBBB", 100_000, 100_000, 8, 0, 0, 0, 0)
    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IEND", b"")
    (tmp_path / "bomb.png").write_bytes(png)
    with pytest.raises(MapFormatError, match=r"bomb\.png: image is absurdly large"):
        read_image(tmp_path / "bomb.png")
