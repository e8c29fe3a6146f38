"""The YAML :func:`write_ros` writes (through ``yaml.safe_dump``) loads back as what was written,
whatever the image name and however extreme the numbers."""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import example, given, settings
from hypothesis import strategies as st

from qnav.world.grid import Grid
from qnav.world.pgm import read_pgm
from qnav.world.ros import WRITE_FREE_THRESH, WRITE_OCCUPIED_THRESH, read_ros, write_ros

# A file name a POSIX file system takes: no '/', no NUL, not '.' or '..', not blank (read_ros
# refuses a blank image name); any other character, quotes, colons, '#', newlines and all.
letters = st.characters(blacklist_characters="/\x00", blacklist_categories=("Cs",))
names = (
    st.text(letters, min_size=1, max_size=40)
    .filter(lambda s: s not in (".", "..") and s.strip() != "")
    .filter(lambda s: len(s.encode("utf-8")) <= 200)
)
floats = st.floats(allow_nan=False, allow_infinity=False)


@settings(max_examples=60, deadline=None)
@given(names, st.floats(1e-300, 1e300), floats, floats, st.floats(-math.pi, math.pi))
@example("0\x85", 1.0, 0.0, 0.0, 0.0)  # NEL, a line break to YAML: folded unless double-quoted
@example("a\u2028b c", 0.05, -1.0, 2.0, 0.5)
def test_the_written_yaml_loads_back_as_written(name, resolution, ox, oy, yaw):
    grid = Grid(np.array([[True, False, True]]), name="g", resolution=resolution, origin=(ox, oy, yaw))
    with tempfile.TemporaryDirectory() as folder:
        yaml_path, image_path = write_ros(grid, Path(folder) / "m.yaml", image_name=name)
        text = yaml_path.read_text(encoding="utf-8")
        back = read_ros(yaml_path)
        samples, _ = read_pgm(image_path)
    assert yaml.safe_load(text) == {
        "image": name,
        "mode": "trinary",
        "resolution": resolution,
        "origin": [ox, oy, yaw],
        "negate": 0,
        "occupied_thresh": WRITE_OCCUPIED_THRESH,
        "free_thresh": WRITE_FREE_THRESH,
    }
    assert back.resolution == resolution and back.origin == (ox, oy, yaw)
    assert [math.copysign(1, v) for v in back.origin] == [math.copysign(1, v) for v in (ox, oy, yaw)]
    np.testing.assert_array_equal(back.free, grid.free)
    np.testing.assert_array_equal(samples, [[254, 0, 254]])


def test_the_yaml_looks_like_map_savers(tmp_path):
    grid = Grid(np.ones((2, 2), bool), resolution=0.05, origin=(-10.0, -10.0, 0.0))
    yaml_path, _ = write_ros(grid, tmp_path / "m.yaml")
    assert yaml_path.read_text().splitlines() == [
        "image: m.pgm",
        "mode: trinary",
        "resolution: 0.05",
        "origin: [-10.0, -10.0, 0.0]",
        "negate: 0",
        "occupied_thresh: 0.65",
        "free_thresh: 0.196",
    ]


@pytest.mark.parametrize("value", [1e-20, 5e-324, 1e20, -0.0, 123456789.0])
def test_floats_yaml_1_1_might_read_as_strings_come_back_as_floats(tmp_path, value):
    grid = Grid(np.ones((1, 1), bool), resolution=abs(value) or 1.0, origin=(value, value, 0.0))
    yaml_path, _ = write_ros(grid, tmp_path / "f.yaml")
    back = yaml.safe_load(yaml_path.read_text())
    assert all(isinstance(v, float) for v in [back["resolution"], *back["origin"]])
    assert back["origin"][0] == value and math.copysign(1, back["origin"][0]) == math.copysign(1, value)
