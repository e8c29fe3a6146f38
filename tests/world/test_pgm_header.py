"""One PGM header writer (:func:`pgm_header`) for :func:`write_pgm` and the ROS map images; what
it writes reads back identically, by qnav's reader and by Pillow."""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from PIL import Image

from qnav.errors import MapFormatError
from qnav.world.grid import Grid
from qnav.world.pgm import pgm_header, read_pgm, read_pnm, write_pgm
from qnav.world.ros import write_ros

comments = st.none() | st.text(st.characters(min_codepoint=32, max_codepoint=126), max_size=30)


@settings(max_examples=60, deadline=None)
@given(
    st.integers(1, 30),
    st.integers(1, 30),
    st.sampled_from([1, 7, 255, 256, 1000, 65535]),
    comments,
    st.integers(0, 2**32 - 1),
)
def test_a_header_and_raster_read_back_identically(width, height, maxval, comment, seed):
    samples = np.random.default_rng(seed).integers(0, maxval, (height, width), endpoint=True)
    raster = samples.astype(">u2" if maxval > 255 else np.uint8).tobytes()
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "h.pgm"
        path.write_bytes(pgm_header(width, height, maxval, comment=comment) + raster)
        back, back_max = read_pnm(path)
        if maxval == 255:
            with Image.open(path) as image:  # an independent reader agrees
                np.testing.assert_array_equal(np.asarray(image), samples)
    assert back_max == maxval
    np.testing.assert_array_equal(back, samples)


@settings(max_examples=60, deadline=None)
@given(
    st.integers(1, 30),
    st.integers(1, 30),
    st.sampled_from([np.uint8, np.uint16, np.int64, bool]),
    st.integers(0, 2**32 - 1),
)
def test_write_pgm_round_trips(width, height, dtype, seed):
    top = {np.uint8: 255, np.uint16: 65535, np.int64: 300, bool: 1}[dtype]
    samples = np.random.default_rng(seed).integers(0, top, (height, width), endpoint=True).astype(dtype)
    with tempfile.TemporaryDirectory() as folder:
        path = write_pgm(Path(folder) / "w.pgm", samples)
        data = path.read_bytes()
        back, maxval = read_pgm(path)
    # other integer types get the smaller of 255 and 65535 that holds the data
    wide = dtype is np.uint16 or (dtype is np.int64 and samples.max() > 255)
    expected_max = 65535 if wide else 255
    assert maxval == expected_max
    assert data.startswith(pgm_header(width, height, expected_max))
    np.testing.assert_array_equal(back, samples.astype(np.int64))


def test_the_header_bytes():
    assert pgm_header(3, 2, 255) == b"P5\n3 2\n255\n"
    assert pgm_header(3, 2, 65535, comment="made by qnav") == b"P5\n# made by qnav\n3 2\n65535\n"


def test_ros_images_use_the_same_header(tmp_path):
    grid = Grid(np.ones((2, 3), bool), resolution=0.05, origin=(0.0, 0.0, 0.0))
    _, image = write_ros(grid, tmp_path / "m.yaml")
    assert image.read_bytes() == pgm_header(3, 2, 255, comment="CREATOR: qnav 0.05 m/pix") + bytes([254] * 6)


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        ((0, 2, 255, None), "must be positive"),
        ((2, 2, 0, None), "outside 1..65535"),
        ((2, 2, 65536, None), "outside 1..65535"),
        ((2, 2, 255, "two\nlines"), "one line"),
        ((2, 2, 255, "caf\u00e9"), "printable ASCII"),
    ],
)
def test_a_header_a_reader_would_misparse_is_refused(args, fragment):
    with pytest.raises(MapFormatError, match=fragment):
        pgm_header(*args[:3], comment=args[3])
