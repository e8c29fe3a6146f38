"""Netpbm reader and writer: exact round trips, header syntax, and every malformed-file error."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from PIL import Image

from qnav.errors import MapFormatError
from qnav.world.grid import MAX_CELLS
from qnav.world.pgm import read_pgm, read_pnm, write_pgm


def _write(path: Path, data: bytes) -> Path:
    path.write_bytes(data)
    return path


# -- round trips ----------------------------------------------------------------------------


@st.composite
def _images(draw: st.DrawFn) -> tuple[np.ndarray, int]:
    maxval = draw(st.one_of(st.sampled_from([1, 255, 256, 65535]), st.integers(1, 65535)))
    dtype = np.uint8 if maxval <= 255 else np.uint16
    shape = draw(st.tuples(st.integers(1, 30), st.integers(1, 30)))
    array = draw(hnp.arrays(dtype, shape, elements=st.integers(0, maxval)))
    return array, maxval


@settings(max_examples=60, deadline=None)
@given(_images())
def test_write_then_read_is_exact(image: tuple[np.ndarray, int]) -> None:
    import tempfile

    array, maxval = image
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "img.pgm"
        write_pgm(path, array, maxval)
        back, back_maxval = read_pgm(path)
        assert sorted(p.name for p in Path(folder).iterdir()) == ["img.pgm"]  # no temp left
    assert back_maxval == maxval
    assert back.dtype == (np.uint8 if maxval <= 255 else np.uint16)
    assert back.shape == array.shape
    np.testing.assert_array_equal(back, array)


def test_written_header_and_16_bit_byte_order(tmp_path: Path) -> None:
    path = write_pgm(tmp_path / "a.pgm", np.array([[1, 258]], dtype=np.uint16), maxval=1000)
    assert path.read_bytes() == b"P5\n2 1\n1000\n\x00\x01\x01\x02"


@pytest.mark.parametrize("maxval", [255, 65535])
def test_pillow_agrees_with_what_we_write(tmp_path: Path, maxval: int) -> None:
    rng = np.random.default_rng(1)
    dtype = np.uint8 if maxval == 255 else np.uint16
    array = rng.integers(0, maxval + 1, size=(7, 11)).astype(dtype)
    path = write_pgm(tmp_path / "p.pgm", array)
    with Image.open(path) as image:
        np.testing.assert_array_equal(np.asarray(image).astype(np.int64), array)


def test_default_maxval(tmp_path: Path) -> None:
    assert read_pgm(write_pgm(tmp_path / "a.pgm", np.zeros((2, 2), np.uint8)))[1] == 255
    assert read_pgm(write_pgm(tmp_path / "b.pgm", np.zeros((2, 2), np.uint16)))[1] == 65535
    assert read_pgm(write_pgm(tmp_path / "c.pgm", np.full((2, 2), 300)))[1] == 65535
    back, maxval = read_pgm(write_pgm(tmp_path / "d.pgm", np.eye(2, dtype=bool)))
    assert maxval == 255
    np.testing.assert_array_equal(back, np.eye(2))


def test_write_replaces_an_existing_file(tmp_path: Path) -> None:
    path = tmp_path / "a.pgm"
    write_pgm(path, np.zeros((3, 3), np.uint8))
    write_pgm(path, np.full((1, 2), 7, np.uint8))
    np.testing.assert_array_equal(read_pgm(path)[0], [[7, 7]])
    assert [p.name for p in tmp_path.iterdir()] == ["a.pgm"]


# -- header syntax --------------------------------------------------------------------------


def test_comments_and_odd_whitespace_in_the_header(tmp_path: Path) -> None:
    header = b"P5# right after the magic\n \t3# after the width\r\n#\n\x0b2\x0c# c\n  255\n"
    # The raster starts with bytes that look like whitespace and '#': they are data.
    raster = bytes([10, 32, 35, 9, 0, 255])
    path = _write(tmp_path / "c.pgm", header + raster)
    array, maxval = read_pgm(path)
    assert maxval == 255
    np.testing.assert_array_equal(array, [[10, 32, 35], [9, 0, 255]])


def test_trailing_bytes_after_the_raster_are_ignored(tmp_path: Path) -> None:
    path = _write(tmp_path / "t.pgm", b"P5 1 1 255 \x05P5 1 1 255 \x06")
    np.testing.assert_array_equal(read_pgm(path)[0], [[5]])


def test_plain_p2_with_comments_8_and_16_bit(tmp_path: Path) -> None:
    path = _write(tmp_path / "a.pgm", b"P2\n# x\n3 2\n255\n0 1 2\n# row two\n253\t254 255\n")
    array, maxval = read_pgm(path)
    assert (maxval, array.dtype) == (255, np.uint8)
    np.testing.assert_array_equal(array, [[0, 1, 2], [253, 254, 255]])
    path = _write(tmp_path / "b.pgm", b"P2 2 1 65535 65535 000300")
    array, maxval = read_pgm(path)
    assert (maxval, array.dtype) == (65535, np.uint16)
    np.testing.assert_array_equal(array, [[65535, 300]])


def test_binary_16_bit_is_big_endian(tmp_path: Path) -> None:
    path = _write(tmp_path / "a.pgm", b"P5 2 1 65535\n\x12\x34\xff\xfe")
    array, _ = read_pgm(path)
    assert array.dtype == np.uint16
    np.testing.assert_array_equal(array, [[0x1234, 0xFFFE]])


def test_colour_p6_and_p3(tmp_path: Path) -> None:
    p6 = _write(tmp_path / "c.ppm", b"P6 2 1 255\n" + bytes([255, 0, 0, 10, 20, 31]))
    rgb, maxval = read_pnm(p6)
    assert rgb.shape == (1, 2, 3) and maxval == 255
    np.testing.assert_array_equal(rgb[0, 1], [10, 20, 31])
    grey, _ = read_pgm(p6)  # mean of R, G, B rounded: 85, 20.33 -> 20
    np.testing.assert_array_equal(grey, [[85, 20]])
    p3 = _write(tmp_path / "c3.ppm", b"P3 1 1 1000 900 0 0")
    rgb, maxval = read_pnm(p3)
    assert maxval == 1000 and rgb.dtype == np.uint16
    np.testing.assert_array_equal(read_pgm(p3)[0], [[300]])


# -- malformed files ------------------------------------------------------------------------

_BAD = {
    "bad magic": (b"P9\n1 1\n255\n\x00", "magic"),
    "not netpbm": (b"\x89PNG\r\n\x1a\n....", "not a PGM"),
    "bitmap": (b"P4\n8 1\n\x00", "PBM"),
    "empty": (b"", "magic"),
    "no space after magic": (b"P51 1 255 \x00", "whitespace after the magic"),
    "missing height": (b"P5\n10\n", "before the height"),
    "missing maxval": (b"P5 10 10 # comment to the end", "before the maxval"),
    "non-numeric width": (b"P5\nten 10\n255\n", "width as a number"),
    "width with junk": (b"P5\n10x 10\n255\n", "width as a number"),
    "negative height": (b"P5\n10 -1\n255\n", "height as a number"),
    "zero width": (b"P5\n0 10\n255\n", "must be positive"),
    "absurd size": (b"P5\n100000 100000\n255\n\x00", "exceeds the limit"),
    "absurd digits": (b"P5\n1 1000000000000000000000\n255\n", "absurd"),
    "maxval zero": (b"P5 1 1 0 \x00", "maxval 0"),
    "maxval too big": (b"P5 1 1 65536 \x00\x00", "maxval 65536"),
    "nothing after maxval": (b"P5 1 1 255", "single whitespace"),
    "comment after maxval": (b"P5 1 1 255#c\n\x00", "single whitespace"),
    "too short": (b"P5\n4 4\n255\n" + bytes(15), "truncated"),
    "truncated 16-bit": (b"P5\n2 2\n65535\n" + bytes(7), "truncated"),
    "sample above maxval": (b"P5 2 1 100\n\x05\xc8", "exceeds maxval 100"),
    "16-bit above maxval": (b"P5 1 1 1000\n\x03\xe9", "exceeds maxval 1000"),
    "plain too few": (b"P2 3 3 255\n1 2 3 4 5 6 7 8", "truncated"),
    "plain too short": (b"P2 100 100 255\n1 2 3", "truncated"),
    "plain not a number": (b"P2 2 1 255\n1 x", "not a number"),
    "plain above maxval": (b"P2 2 1 15\n1 16", "exceeds maxval 15"),
    "plain huge sample": (b"P2 2 1 65535\n1 1234567", "exceeds 65535"),
}


@pytest.mark.parametrize("content, fragment", list(_BAD.values()), ids=list(_BAD))
def test_malformed_files_raise_map_format_error(tmp_path: Path, content: bytes, fragment: str) -> None:
    path = _write(tmp_path / "broken-file.pgm", content)
    with pytest.raises(MapFormatError) as info:
        read_pgm(path)
    message = str(info.value)
    assert "broken-file.pgm" in message
    assert fragment in message
    assert "\n" not in message


def test_absurd_size_is_refused_before_allocating(tmp_path: Path) -> None:
    # Just over the cell limit, with a 1-byte raster: must fail on the size, not on memory.
    side = int(MAX_CELLS**0.5) + 1
    path = _write(tmp_path / "huge.pgm", f"P5 {side} {side} 255\n".encode() + b"\x00")
    with pytest.raises(MapFormatError, match=r"huge\.pgm.*exceeds the limit"):
        read_pgm(path)


def test_missing_file_and_directory(tmp_path: Path) -> None:
    with pytest.raises(MapFormatError, match=r"nope\.pgm: no such file"):
        read_pgm(tmp_path / "nope.pgm")
    (tmp_path / "dir.pgm").mkdir()
    with pytest.raises(MapFormatError, match=r"dir\.pgm: is a folder"):
        read_pgm(tmp_path / "dir.pgm")


@pytest.mark.parametrize(
    "array, maxval, fragment",
    [
        (np.zeros((2, 2, 2), np.uint8), None, "2-D"),
        (np.zeros((2, 2), np.float64), None, "integers"),
        (np.full((2, 2), 300, np.uint16), 255, "outside 0..255"),
        (np.full((2, 2), -1), None, "outside"),
        (np.zeros((2, 2), np.uint8), 0, "maxval 0"),
        (np.zeros((2, 2), np.uint8), 70000, "maxval 70000"),
        (np.zeros((0, 2), np.uint8), None, "must be positive"),
    ],
)
def test_write_refuses_bad_arrays(
    tmp_path: Path, array: np.ndarray, maxval: int | None, fragment: str
) -> None:
    path = tmp_path / "out.pgm"
    with pytest.raises(MapFormatError) as info:
        write_pgm(path, array, maxval)
    assert "out.pgm" in str(info.value) and fragment in str(info.value)
    assert not path.exists()


def test_write_makes_missing_folders(tmp_path: Path) -> None:
    target = tmp_path / "no" / "such" / "a.pgm"
    write_pgm(target, np.full((1, 2), 7, np.uint8))
    assert read_pgm(target)[0].tolist() == [[7, 7]]


def test_write_where_a_file_blocks_the_folder(tmp_path: Path) -> None:
    (tmp_path / "plain").write_text("x")
    with pytest.raises(MapFormatError, match="cannot write"):
        write_pgm(tmp_path / "plain" / "a.pgm", np.zeros((1, 1), np.uint8))
