"""ROS map_server maps: the shipped maps, every mode, round trips and every bad input."""

from __future__ import annotations

import math
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from PIL import Image

import qnav
from qnav.errors import MapFormatError
from qnav.world.grid import Grid
from qnav.world.pgm import read_pgm, write_pgm
from qnav.world.ros import read_ros, write_ros

DATA = Path(qnav.__file__).parent / "world" / "data" / "ros"


def _counts(grid: Grid) -> tuple[int, int, int]:
    """(free, occupied, unknown) for a grid read with unknown cells blocked."""
    assert grid.unknown is not None
    occupied = ~grid.free & ~grid.unknown
    return grid.free_count, int(occupied.sum()), int(grid.unknown.sum())


def _map_yaml(folder: Path, image: str, name: str = "m.yaml", **keys: object) -> Path:
    meta: dict[str, object] = {
        "image": image,
        "resolution": 0.05,
        "origin": [0.0, 0.0, 0.0],
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
    }
    meta.update(keys)
    meta = {k: v for k, v in meta.items() if v is not None}
    path = folder / name
    path.write_text(yaml.safe_dump(meta))
    return path


# -- the shipped maps -----------------------------------------------------------------------


@pytest.mark.parametrize(
    "name, counts, shape, resolution, origin",
    [
        ("TenByTen", (78, 20, 2), (10, 10), 1.0, (0.0, 0.0, 0.0)),
        ("map", (7939, 795, 138722), (384, 384), 0.05, (-10.0, -10.0, 0.0)),
        ("depot", (179481, 5947, 0), (307, 604), 0.05, (0.0, 0.0, 0.0)),
    ],
)
@pytest.mark.parametrize("strict", [False, True])
def test_shipped_maps(
    name: str,
    counts: tuple[int, int, int],
    shape: tuple[int, int],
    resolution: float,
    origin: tuple[float, float, float],
    strict: bool,
) -> None:
    grid = read_ros(DATA / f"{name}.yaml", strict=strict)
    assert _counts(grid) == counts
    assert grid.shape == shape
    assert grid.resolution == resolution
    assert grid.origin == origin
    assert grid.name == name
    assert grid.source == str(DATA / f"{name}.yaml")


def test_unknown_free_frees_exactly_the_unknown_cells() -> None:
    blocked = read_ros(DATA / "map.yaml")
    opened = read_ros(DATA / "map.yaml", unknown_free=True)
    assert opened.unknown is not None
    np.testing.assert_array_equal(opened.unknown, blocked.unknown)
    np.testing.assert_array_equal(opened.free, blocked.free | blocked.unknown)
    assert opened.free_count == 7939 + 138722


def test_image_row_zero_is_the_top() -> None:
    samples, _ = read_pgm(DATA / "TenByTen.pgm")
    grid = read_ros(DATA / "TenByTen.yaml")
    np.testing.assert_array_equal(grid.free, samples >= 254)  # free pixels are the white ones


# -- the metric frame -----------------------------------------------------------------------

_TURTLEBOT = read_ros(DATA / "map.yaml")


def test_corner_cells_of_the_turtlebot_map() -> None:
    grid = _TURTLEBOT
    assert grid.cell_to_world((0, 383)) == pytest.approx((-9.975, -9.975))
    assert grid.cell_to_world((0, 0)) == pytest.approx((-9.975, 9.175))
    assert grid.cell_to_world((383, 0)) == pytest.approx((9.175, 9.175))
    assert grid.world_to_cell((-10.0, -10.0)) == (0, 383)
    assert grid.world_to_cell((-9.951, 9.199)) == (0, 0)


@given(st.integers(0, 383), st.integers(0, 383))
def test_cell_world_cell_round_trip(x: int, y: int) -> None:
    point = _TURTLEBOT.cell_to_world((x, y))
    assert _TURTLEBOT.world_to_cell(point) == (x, y)


@given(st.floats(-10.0, 9.19), st.floats(-10.0, 9.19))
def test_world_cell_world_lands_within_half_a_cell(px: float, py: float) -> None:
    cx, cy = _TURTLEBOT.cell_to_world(_TURTLEBOT.world_to_cell((px, py)))
    assert abs(cx - px) <= 0.025 + 1e-9 and abs(cy - py) <= 0.025 + 1e-9


@settings(deadline=None)
@given(st.integers(0, 19), st.integers(0, 9), st.floats(-math.pi, math.pi))
def test_round_trip_with_yaw(x: int, y: int, yaw: float) -> None:
    grid = Grid(np.ones((10, 20), bool), resolution=0.1, origin=(2.0, -3.0, yaw))
    point = grid.cell_to_world((x, y))
    assert grid.world_to_cell(point) == (x, y)
    # The lower-left cell's centre is half a cell along the rotated axes from the origin.
    ll = grid.cell_to_world((0, 9))
    c, s = math.cos(yaw), math.sin(yaw)
    assert ll == pytest.approx((2.0 + 0.05 * (c - s), -3.0 + 0.05 * (s + c)))


def test_yaw_is_read_from_yaml(tmp_path: Path) -> None:
    path = _map_yaml(tmp_path, str(DATA / "TenByTen.pgm"), origin=[1.5, -2, 0.5])
    grid = read_ros(path)
    assert grid.origin == (1.5, -2.0, 0.5)
    x, y = grid.cell_to_world((0, 9))
    assert (x, y) == pytest.approx(
        (
            1.5 + 0.025 * (math.cos(0.5) - math.sin(0.5)),
            -2.0 + 0.025 * (math.sin(0.5) + math.cos(0.5)),
        )
    )
    assert grid.world_to_cell((x, y)) == (0, 9)


# -- write_ros round trips ------------------------------------------------------------------


@st.composite
def _grids(draw: st.DrawFn) -> Grid:
    shape = draw(st.tuples(st.integers(1, 40), st.integers(1, 40)))
    free = draw(hnp.arrays(bool, shape))
    unknown = draw(hnp.arrays(bool, shape)) & ~free
    finite = {"allow_nan": False, "allow_infinity": False}
    resolution = draw(
        st.one_of(
            st.floats(1e-6, 1e3, **finite),
            st.sampled_from([0.05, 1.0, 1e-5, 2.5e-7, 123456789.0]),
        )
    )
    coordinate = st.one_of(st.floats(-1e6, 1e6, **finite), st.sampled_from([0.0, -0.0, 1e-9, -1e20, 5e-324]))
    origin = (draw(coordinate), draw(coordinate), draw(st.floats(-math.pi, math.pi)))
    return Grid(free, name="r", resolution=resolution, origin=origin, unknown=unknown)


@settings(max_examples=80, deadline=None)
@given(_grids())
def test_write_then_read_gives_the_same_grid(grid: Grid) -> None:
    with tempfile.TemporaryDirectory() as folder:
        yaml_path, image_path = write_ros(grid, Path(folder) / "round.yaml")
        assert image_path == Path(folder) / "round.pgm"
        back = read_ros(yaml_path)
        strict = read_ros(yaml_path, strict=True)
        assert sorted(p.name for p in Path(folder).iterdir()) == ["round.pgm", "round.yaml"]
    for result in (back, strict):
        np.testing.assert_array_equal(result.free, grid.free)
        assert result.unknown is not None and grid.unknown is not None
        np.testing.assert_array_equal(result.unknown, grid.unknown)
        assert result.resolution == grid.resolution
        assert result.origin == grid.origin
        assert result.name == "round"


def test_round_trip_of_a_map_read_with_unknown_free(tmp_path: Path) -> None:
    grid = read_ros(DATA / "TenByTen.yaml", unknown_free=True)
    yaml_path, _ = write_ros(grid, tmp_path / "ten.yaml")
    back = read_ros(yaml_path, unknown_free=True)
    np.testing.assert_array_equal(back.free, grid.free)
    np.testing.assert_array_equal(back.unknown, grid.unknown)
    # Unknown wins over free when writing, so a default read blocks those cells again.
    assert read_ros(yaml_path).free_count == 78


def test_shipped_map_survives_write_and_read(tmp_path: Path) -> None:
    grid = read_ros(DATA / "map.yaml")
    _, image = write_ros(grid, tmp_path / "copy.yaml")
    # The same pixels as map_saver wrote: 254 free, 205 unknown, 0 occupied.
    np.testing.assert_array_equal(read_pgm(image)[0], read_pgm(DATA / "map.pgm")[0])


def test_written_files(tmp_path: Path) -> None:
    grid = Grid(np.array([[True, False], [False, False]]), unknown=np.array([[0, 1], [0, 0]]))
    yaml_path, image_path = write_ros(grid, tmp_path / "plain.yaml")
    meta = yaml.safe_load(yaml_path.read_text())
    assert meta == {
        "image": "plain.pgm",
        "mode": "trinary",
        "resolution": 1.0,
        "origin": [0.0, 0.0, 0.0],
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
    }
    samples, maxval = read_pgm(image_path)
    assert maxval == 255
    np.testing.assert_array_equal(samples, [[254, 205], [0, 0]])
    with Image.open(image_path) as image:  # an independent reader agrees
        np.testing.assert_array_equal(np.asarray(image), samples)


def test_custom_and_absolute_image_names(tmp_path: Path) -> None:
    grid = read_ros(DATA / "TenByTen.yaml")
    (tmp_path / "img").mkdir()
    yaml_path, image_path = write_ros(grid, tmp_path / "a.yaml", image_name="img/ten 10.pgm")
    assert image_path == tmp_path / "img" / "ten 10.pgm"
    np.testing.assert_array_equal(read_ros(yaml_path).free, grid.free)
    absolute = tmp_path / "abs.pgm"
    yaml_path, image_path = write_ros(grid, tmp_path / "b.yaml", image_name=str(absolute))
    assert image_path == absolute
    assert yaml.safe_load(yaml_path.read_text())["image"] == str(absolute)
    np.testing.assert_array_equal(read_ros(yaml_path).free, grid.free)


def test_tricky_image_names_are_quoted(tmp_path: Path) -> None:
    grid = read_ros(DATA / "TenByTen.yaml")
    for index, name in enumerate(["true", "1.5", "a: b.pgm", "#x.pgm", "[x].pgm", "- y.pgm"]):
        yaml_path, image_path = write_ros(grid, tmp_path / f"q{index}.yaml", image_name=name)
        assert image_path.name == name
        assert yaml.safe_load(yaml_path.read_text())["image"] == name
        np.testing.assert_array_equal(read_ros(yaml_path).free, grid.free)


def test_write_refuses_to_overwrite_without_force(tmp_path: Path) -> None:
    grid = read_ros(DATA / "TenByTen.yaml")
    yaml_path, image_path = write_ros(grid, tmp_path / "w.yaml")
    before = (yaml_path.read_bytes(), image_path.read_bytes())
    other = grid.with_free(np.zeros(grid.shape, bool))
    with pytest.raises(MapFormatError) as info:
        write_ros(other, yaml_path)
    assert str(info.value) == f"{yaml_path} exists; pass force=True (CLI: --force) to overwrite"
    assert (yaml_path.read_bytes(), image_path.read_bytes()) == before
    # The image alone existing is refused too, and nothing is written.
    yaml_path.unlink()
    with pytest.raises(MapFormatError, match=r"w\.pgm exists; pass force=True"):
        write_ros(other, yaml_path)
    assert not yaml_path.exists()
    write_ros(other, yaml_path, force=True)
    assert read_ros(yaml_path).free_count == 0


# -- image kinds and modes ------------------------------------------------------------------


def test_16_bit_pgm(tmp_path: Path) -> None:
    # p = (maxval - v) / maxval with maxval 1000: 0 -> 1.0, 300 -> 0.7, 700 -> 0.3, 900 -> 0.1.
    write_pgm(tmp_path / "deep.pgm", np.array([[0, 300, 700, 900, 1000]], np.uint16), 1000)
    grid = read_ros(_map_yaml(tmp_path, "deep.pgm"))
    np.testing.assert_array_equal(grid.free, [[0, 0, 0, 1, 1]])
    np.testing.assert_array_equal(grid.unknown, [[0, 0, 1, 0, 0]])
    write_pgm(tmp_path / "full.pgm", np.array([[0, 30000, 65535]], np.uint16))
    grid = read_ros(_map_yaml(tmp_path, "full.pgm", name="full.yaml"))
    np.testing.assert_array_equal(grid.free, [[0, 0, 1]])
    np.testing.assert_array_equal(grid.unknown, [[0, 1, 0]])


@pytest.mark.parametrize("negate", [1, True, "true"])
def test_negate(tmp_path: Path, negate: object) -> None:
    write_pgm(tmp_path / "n.pgm", np.array([[0, 128, 255]], np.uint8))
    path = _map_yaml(tmp_path, "n.pgm")
    text = path.read_text().replace("negate: 0", f"negate: {negate}")
    path.write_text(text)
    grid = read_ros(path)
    # With negate, occ = v / 255: black is free, white occupied.
    np.testing.assert_array_equal(grid.free, [[1, 0, 0]])
    np.testing.assert_array_equal(grid.unknown, [[0, 1, 0]])


def test_negate_missing_means_zero(tmp_path: Path) -> None:
    write_pgm(tmp_path / "n.pgm", np.array([[0, 255]], np.uint8))
    grid = read_ros(_map_yaml(tmp_path, "n.pgm", negate=None))
    np.testing.assert_array_equal(grid.free, [[0, 1]])


def test_strict_comparisons_at_the_threshold(tmp_path: Path) -> None:
    # occ of 51 is exactly 0.8 and of 204 exactly 0.2.
    write_pgm(tmp_path / "t.pgm", np.array([[51, 204]], np.uint8))
    path = _map_yaml(tmp_path, "t.pgm", occupied_thresh=0.8, free_thresh=0.2)
    inclusive = read_ros(path)
    np.testing.assert_array_equal(inclusive.free, [[0, 1]])
    np.testing.assert_array_equal(inclusive.unknown, [[0, 0]])
    strict = read_ros(path, strict=True)
    np.testing.assert_array_equal(strict.free, [[0, 0]])
    np.testing.assert_array_equal(strict.unknown, [[1, 1]])


def test_scale_mode(tmp_path: Path) -> None:
    # Opaque: 0 occupied, 254 free, 128 in between (cost 67: unknown); 205 is just past
    # free_thresh but its nav2 cost rounds to 0, so it is free. Any transparency: unknown.
    rgba = np.array(
        [
            [
                [0, 0, 0, 255],
                [254, 254, 254, 255],
                [128, 128, 128, 255],
                [205, 205, 205, 255],
                [254, 254, 254, 254],
                [0, 0, 0, 0],
            ]
        ],
        np.uint8,
    )
    Image.fromarray(rgba, "RGBA").save(tmp_path / "s.png")
    grid = read_ros(_map_yaml(tmp_path, "s.png", mode="scale"))
    np.testing.assert_array_equal(grid.free, [[0, 1, 0, 1, 0, 0]])
    np.testing.assert_array_equal(grid.unknown, [[0, 0, 1, 0, 1, 1]])
    # The same map in trinary mode: 205 is unknown there.
    trinary = read_ros(DATA / "map.yaml")
    scaled = read_ros(_map_yaml(tmp_path, str(DATA / "map.pgm"), name="sm.yaml", mode="scale"))
    assert scaled.free_count == trinary.free_count + 138722
    assert int(scaled.unknown.sum()) == 0


def test_scale_mode_cost_rounding_to_100_is_occupied(tmp_path: Path) -> None:
    # Thresholds 0 and 0.99: v = 90 has occ 0.647, cost rint(65.4) = 65 -> unknown;
    # v = 3 has occ 0.988 (below 0.99), but cost rint(99.8) = 100, which nav2 calls occupied.
    write_pgm(tmp_path / "c.pgm", np.array([[90, 3]], np.uint8))
    grid = read_ros(_map_yaml(tmp_path, "c.pgm", mode="scale", free_thresh=0.0, occupied_thresh=0.99))
    assert grid.unknown.tolist() == [[True, False]]
    assert grid.free.tolist() == [[False, False]]


def test_raw_mode(tmp_path: Path) -> None:
    values = np.array([[0, 1, 50, 100, 101, 205, 254, 255]], np.uint8)
    write_pgm(tmp_path / "r.pgm", values)
    for negate in (0, 1):  # raw mode ignores negate
        grid = read_ros(_map_yaml(tmp_path, "r.pgm", mode="raw", negate=negate))
        np.testing.assert_array_equal(grid.free, [[1, 0, 0, 0, 0, 0, 0, 0]])
        np.testing.assert_array_equal(grid.unknown, [[0, 0, 0, 0, 1, 1, 1, 1]])
    opened = read_ros(_map_yaml(tmp_path, "r.pgm", mode="raw"), unknown_free=True)
    np.testing.assert_array_equal(opened.free, [[1, 0, 0, 0, 1, 1, 1, 1]])


def test_plain_p2_pgm(tmp_path: Path) -> None:
    (tmp_path / "a.pgm").write_bytes(b"P2\n# plain\n3 1\n255\n0 205\n254\n")
    grid = read_ros(_map_yaml(tmp_path, "a.pgm"))
    assert _counts(grid) == (1, 1, 1)
    np.testing.assert_array_equal(grid.free, [[0, 0, 1]])


@pytest.mark.parametrize("suffix", [".png", ".bmp", ".tif"])
def test_lossless_image_formats_match_the_pgm(tmp_path: Path, suffix: str) -> None:
    with Image.open(DATA / "map.pgm") as image:
        image.save(tmp_path / f"map{suffix}")
    grid = read_ros(_map_yaml(tmp_path, f"map{suffix}", origin=[-10, -10, 0]))
    reference = read_ros(DATA / "map.yaml")
    np.testing.assert_array_equal(grid.free, reference.free)
    np.testing.assert_array_equal(grid.unknown, reference.unknown)


def test_jpeg_image(tmp_path: Path) -> None:
    array = np.full((16, 16), 255, np.uint8)
    array[:, :8] = 0
    Image.fromarray(array).save(tmp_path / "m.jpg", quality=95)
    grid = read_ros(_map_yaml(tmp_path, "m.jpg"))
    assert grid.free[:, 10:].all() and not grid.free[:, :6].any()


def test_colour_png_uses_the_mean_of_rgb(tmp_path: Path) -> None:
    # Means: white 255 free; (255,255,0) 170 -> occ 0.33 unknown; red 85 -> occ 0.67 occupied;
    # green 85 too (luminance would make it lighter); (250,255,255) 253.3 free.
    rgb = np.array([[[255, 255, 255], [255, 255, 0], [255, 0, 0], [0, 255, 0], [250, 255, 255]]], np.uint8)
    Image.fromarray(rgb, "RGB").save(tmp_path / "c.png")
    grid = read_ros(_map_yaml(tmp_path, "c.png"))
    np.testing.assert_array_equal(grid.free, [[1, 0, 0, 0, 1]])
    np.testing.assert_array_equal(grid.unknown, [[0, 1, 0, 0, 0]])


def test_trinary_mode_averages_alpha_in_like_nav2(tmp_path: Path) -> None:
    # White opaque: free. White transparent: shade (3*255 + 0) / 4 = 0.75, occ 0.25: unknown.
    # Black transparent: occupied. Grey+alpha images behave the same.
    rgba = np.array([[[255, 255, 255, 255], [255, 255, 255, 0], [0, 0, 0, 0]]], np.uint8)
    Image.fromarray(rgba, "RGBA").save(tmp_path / "a.png")
    grid = read_ros(_map_yaml(tmp_path, "a.png"))
    np.testing.assert_array_equal(grid.free, [[1, 0, 0]])
    np.testing.assert_array_equal(grid.unknown, [[0, 1, 0]])
    la = np.array([[[255, 255], [255, 0], [0, 0]]], np.uint8)
    Image.fromarray(la, "LA").save(tmp_path / "la.png")
    grid = read_ros(_map_yaml(tmp_path, "la.png", name="la.yaml"))
    np.testing.assert_array_equal(grid.free, [[1, 0, 0]])
    np.testing.assert_array_equal(grid.unknown, [[0, 1, 0]])


def test_colour_ppm(tmp_path: Path) -> None:
    (tmp_path / "c.ppm").write_bytes(b"P6 3 1 255\n" + bytes([255] * 3 + [255, 255, 0] + [0] * 3))
    grid = read_ros(_map_yaml(tmp_path, "c.ppm"))
    np.testing.assert_array_equal(grid.free, [[1, 0, 0]])
    np.testing.assert_array_equal(grid.unknown, [[0, 1, 0]])


def test_yaml_details_that_are_accepted(tmp_path: Path) -> None:
    shutil.copy(DATA / "TenByTen.pgm", tmp_path / "ten.pgm")
    path = tmp_path / "ok.yaml"
    path.write_text(
        "# a comment\nimage: ten.pgm\nresolution: 1e-3\norigin: [1, 2, 3]\nnegate: false\n"
        "occupied_thresh: 1\nfree_thresh: 0\nmode: Trinary\nfuture_key: {a: 1}\n"
    )
    grid = read_ros(path)
    assert grid.resolution == 0.001  # PyYAML reads "1e-3" as a string; it is still a number
    assert grid.origin == (1.0, 2.0, 3.0)
    # Thresholds 1 and 0: only pure black is occupied, only pure white free.
    assert _counts(grid) == (78, 6, 16)


# -- bad input ------------------------------------------------------------------------------

_GOOD = (
    "image: ten.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\n"
    "occupied_thresh: 0.65\nfree_thresh: 0.196\n"
)


def _without(key: str) -> str:
    return "".join(line + "\n" for line in _GOOD.splitlines() if not line.startswith(key))


def _with(key: str, value: str) -> str:
    return _without(key) + f"{key}: {value}\n"


_BAD_YAML = {
    "unparsable": ("image: [unclosed\n", "not valid YAML"),
    "tab indentation": ("image: a\n\tresolution: 1\n", "not valid YAML"),
    "a list": ("- image\n- resolution\n", "expected a mapping"),
    "a string": ("just text\n", "expected a mapping"),
    "empty": ("", "the YAML is empty"),
    **{
        f"missing {key}": (_without(key), f"missing required key '{key}'")
        for key in ("image", "resolution", "origin", "occupied_thresh", "free_thresh")
    },
    "empty image": (_with("image", "''"), "'image' must be a file name"),
    "image a list": (_with("image", "[a, b]"), "'image' must be a file name"),
    "zero resolution": (_with("resolution", "0"), "'resolution' must be positive"),
    "negative resolution": (_with("resolution", "-0.05"), "'resolution' must be positive"),
    "text resolution": (_with("resolution", "fine"), "'resolution' must be a finite number"),
    "bool resolution": (_with("resolution", "true"), "'resolution' must be a finite number"),
    "nan resolution": (_with("resolution", ".nan"), "'resolution' must be a finite number"),
    "inf resolution": (_with("resolution", ".inf"), "'resolution' must be a finite number"),
    "origin of two": (_with("origin", "[0, 0]"), "'origin' must be a list [x, y, yaw]"),
    "origin of four": (_with("origin", "[0, 0, 0, 0]"), "'origin' must be a list"),
    "origin a number": (_with("origin", "0"), "'origin' must be a list"),
    "origin a mapping": (_with("origin", "{x: 0}"), "'origin' must be a list"),
    "origin with text": (_with("origin", "[0, a, 0]"), "'origin' must be a finite number"),
    "origin with null": (_with("origin", "[0, null, 0]"), "'origin' must be a finite number"),
    "text threshold": (_with("occupied_thresh", "high"), "'occupied_thresh' must be a finite"),
    "list threshold": (_with("free_thresh", "[0.1]"), "'free_thresh' must be a finite number"),
    "threshold above 1": (_with("occupied_thresh", "1.5"), "'occupied_thresh' must be in [0, 1]"),
    "threshold below 0": (_with("free_thresh", "-0.1"), "'free_thresh' must be in [0, 1]"),
    "thresholds swapped": (
        _with("occupied_thresh", "0.1"),
        "thresholds out of order: free_thresh 0.196 > occupied_thresh 0.1",
    ),
    "unknown mode": (_with("mode", "fancy"), "unknown mode 'fancy'"),
    "numeric mode": (_with("mode", "3"), "unknown mode 3"),
    "negate 2": (_with("negate", "2"), "'negate' must be 0, 1, true or false"),
    "negate text": (_with("negate", "maybe"), "'negate' must be 0, 1, true or false"),
    "negate float": (_with("negate", "0.5"), "'negate' must be 0, 1, true or false"),
}


@pytest.mark.parametrize("text, fragment", list(_BAD_YAML.values()), ids=list(_BAD_YAML))
def test_bad_yaml_raises_map_format_error(tmp_path: Path, text: str, fragment: str) -> None:
    shutil.copy(DATA / "TenByTen.pgm", tmp_path / "ten.pgm")
    path = tmp_path / "bad-map.yaml"
    path.write_text(text)
    with pytest.raises(MapFormatError) as info:
        read_ros(path)
    message = str(info.value)
    assert message.startswith(str(path) + ": ")
    assert fragment in message
    assert "\n" not in message


def test_the_good_yaml_above_is_good(tmp_path: Path) -> None:
    shutil.copy(DATA / "TenByTen.pgm", tmp_path / "ten.pgm")
    (tmp_path / "good.yaml").write_text(_GOOD)
    assert _counts(read_ros(tmp_path / "good.yaml")) == (78, 20, 2)


@pytest.mark.parametrize(
    "image_bytes, fragment",
    [
        (None, "no such file"),
        (b"this is not an image at all", "not a readable image"),
        (b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\x00\x00", "not a readable image"),
        (b"P5\n10 10\n255\n" + bytes(50), "truncated"),
        (b"P5\n10 ten\n255\n", "height as a number"),
    ],
    ids=["missing", "text", "truncated png", "truncated pgm", "bad pgm header"],
)
def test_bad_image_raises_map_format_error(tmp_path: Path, image_bytes: bytes | None, fragment: str) -> None:
    image = tmp_path / "bad-image.png"
    if image_bytes is not None:
        image.write_bytes(image_bytes)
    with pytest.raises(MapFormatError) as info:
        read_ros(_map_yaml(tmp_path, "bad-image.png"))
    message = str(info.value)
    assert str(image) in message and fragment in message and "\n" not in message


def test_truncated_png_pixel_data(tmp_path: Path) -> None:
    Image.fromarray(np.random.default_rng(0).integers(0, 255, (64, 64), np.uint8)).save(tmp_path / "full.png")
    data = (tmp_path / "full.png").read_bytes()
    (tmp_path / "cut.png").write_bytes(data[: len(data) // 2])
    with pytest.raises(MapFormatError, match=r"cut\.png: not a readable image"):
        read_ros(_map_yaml(tmp_path, "cut.png"))


def test_missing_yaml_and_directory(tmp_path: Path) -> None:
    with pytest.raises(MapFormatError, match=r"none\.yaml: no such file"):
        read_ros(tmp_path / "none.yaml")
    (tmp_path / "d.yaml").mkdir()
    with pytest.raises(MapFormatError, match=r"d\.yaml: is a folder"):
        read_ros(tmp_path / "d.yaml")
    (tmp_path / "bin.yaml").write_bytes(b"image: \xff\xfe\n")
    with pytest.raises(MapFormatError, match=r"bin\.yaml: not a text file"):
        read_ros(tmp_path / "bin.yaml")


def test_image_that_is_a_directory(tmp_path: Path) -> None:
    (tmp_path / "folder.pgm").mkdir()
    with pytest.raises(MapFormatError, match=r"folder\.pgm: is a folder"):
        read_ros(_map_yaml(tmp_path, "folder.pgm"))
