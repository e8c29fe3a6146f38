"""The 28-value state and its integer keys, on hand-made maps with hand-computed values."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from qnav.errors import ArgumentError
from qnav.learn.state import (
    ROTATION_NAMES,
    Encoder,
    StateConfig,
    describe,
    encode,
    features,
    features_batch,
)
from qnav.robot.headings import HEADING_DX, HEADING_DY
from qnav.robot.sensing import bearing, window_masks
from qnav.world.ascii import parse_ascii
from qnav.world.grid import Grid

OPEN = parse_ascii("\n".join(["." * 11] * 11), name="open")
CENTRE = (5, 5)
NONE, LEFT90, RIGHT90, BEHIND = (1, 1), (1, 0), (0, 1), (0, 0)
DISTANCE_EDGES = (1.5, 3.0, 6.0, 12.0, 24.0)
ANGLE_EDGES = (11.25, 33.75, 67.5, 112.5, 157.5)


def key_at(grid: Grid, x: int, y: int, heading: int, goal: tuple[int, int], encoder: str = "paper") -> int:
    """The learner's key of a robot at ``(x, y, heading)`` heading for ``goal`` on ``grid``."""
    kind, dist_edges, angle_edges = StateConfig(encoder=encoder).arrays()
    window = int(window_masks(grid.free)[y, x])
    return int(
        encode(
            kind, window, x, y, heading, goal[0], goal[1], grid.width, grid.height, dist_edges, angle_edges
        )
    )


def values_at(grid: Grid, x: int, y: int, heading: int, goal: tuple[int, int]) -> np.ndarray:
    return features(key_at(grid, x, y, heading, goal))


def reference(x: int, y: int, heading: int, gx: int, gy: int) -> tuple[tuple[int, int], int, int]:
    """Rotation bits, distance level and angle level written out from the module's table."""
    dx, dy = gx - x, y - gy
    rel = 0.0 if dx == dy == 0 else math.degrees(math.atan2(dy, dx)) - 45 * heading
    while rel <= -180:
        rel += 360
    while rel > 180:
        rel -= 360
    if abs(rel) <= 45:
        bits = NONE
    elif 45 < rel <= 135:
        bits = LEFT90
    elif -135 <= rel < -45:
        bits = RIGHT90
    else:
        bits = BEHIND
    distance = math.hypot(dx, dy)
    return bits, sum(distance >= e for e in DISTANCE_EDGES), sum(abs(rel) >= e for e in ANGLE_EDGES)


# -- rotation bits and the angle level ------------------------------------------------------


@pytest.mark.parametrize("heading", range(8))
@pytest.mark.parametrize(
    ("turn", "bits", "angle_level"),
    [
        (0, NONE, 0),  # straight ahead
        (2, LEFT90, 3),  # 90 to the left (counter-clockwise)
        (-2, RIGHT90, 3),  # 90 to the right
        (4, BEHIND, 5),  # behind
        (1, NONE, 2),  # exactly +45: rounds to "none" (ties go to the smaller rotation)
        (-1, NONE, 2),  # exactly -45
        (3, LEFT90, 4),  # exactly +135: rounds to a 90-degree turn, not to 180
        (-3, RIGHT90, 4),  # exactly -135
    ],
)
def test_rotation_bits_for_every_heading(heading: int, turn: int, bits: tuple[int, int], angle_level: int):
    direction = (heading + turn) % 8
    x, y = CENTRE
    goal = (x + 3 * int(HEADING_DX[direction]), y + 3 * int(HEADING_DY[direction]))
    assert bearing(x, y, heading, *goal) == 45.0 * turn  # behind is +180, never -180
    v = values_at(OPEN, x, y, heading, goal)
    assert (v[0], v[1]) == bits
    assert v[27] == angle_level
    assert v[26] == 2  # 3 cells, or 3*sqrt(2) = 4.24 cells on a diagonal: in [3, 6)


def test_left_is_counter_clockwise_on_the_screen():
    # Facing east with the goal straight up the screen (a smaller row): a left turn.
    assert bearing(5, 5, 0, 5, 2) == 90.0
    assert tuple(values_at(OPEN, 5, 5, 0, (5, 2))[:2]) == LEFT90
    assert tuple(values_at(OPEN, 5, 5, 0, (5, 8))[:2]) == RIGHT90


@pytest.mark.parametrize(
    ("heading", "offset", "rel", "bits", "angle_level"),
    [
        # Facing south-east (315 deg), goal at 325 deg: raw difference -350, really 10 deg left.
        (7, (10, 7), 10.0, NONE, 0),
        # Facing south-west (225 deg), goal at about -80 deg: raw -305, really 55 deg left.
        (5, (2, 11), 55.3, LEFT90, 2),
        # Facing south (270 deg), goal at about -100 deg: raw -370, really -10 deg.
        (6, (-2, 11), -10.3, NONE, 0),
    ],
)
def test_bearing_wraps_before_its_size_is_taken(heading, offset, rel, bits, angle_level):
    grid = parse_ascii("\n".join(["." * 30] * 30))
    x, y = 15, 5
    goal = (x + offset[0], y + offset[1])
    assert bearing(x, y, heading, *goal) == pytest.approx(rel, abs=0.05)
    v = values_at(grid, x, y, heading, goal)
    assert (v[0], v[1]) == bits
    assert v[27] == angle_level  # not 5, the level of a 350-degree turn


@pytest.mark.parametrize("heading", range(8))
def test_at_the_goal_the_bearing_is_zero(heading: int):
    assert bearing(4, 4, heading, 4, 4) == 0.0
    v = values_at(OPEN, 4, 4, heading, (4, 4))
    assert (v[0], v[1], v[26], v[27]) == (1, 1, 0, 0)


@given(
    st.integers(0, 7),
    st.integers(-40, 40),
    st.integers(-40, 40),
)
def test_rotation_distance_and_angle_match_the_table(heading: int, dx: int, dy: int):
    x, y = 50, 50
    kind, dist_edges, angle_edges = StateConfig().arrays()
    v = features(int(encode(kind, 0, x, y, heading, x + dx, y + dy, 101, 101, dist_edges, angle_edges)))
    bits, dist, angle = reference(x, y, heading, x + dx, y + dy)
    assert ((v[0], v[1]), v[26], v[27]) == (bits, dist, angle)
    assert v[2:26].sum() == 0


# -- the window ---------------------------------------------------------------------------------

WINDOW_MAP = parse_ascii(
    """
.......
.#.#...
..##.#.
.......
.#...#.
..#.##.
.......
"""
)
# The 5x5 window around (3, 3) of WINDOW_MAP, row by row from the top, centre left out:
#   # . # . .
#   . # # . #
#   . . R . .
#   # . . . #
#   . # . # #
WINDOW_BITS = [0, 1, 0, 1, 1, 1, 0, 0, 1, 0, 1, 1, 1, 1, 0, 1, 1, 1, 0, 1, 0, 1, 0, 0]


@pytest.mark.parametrize("heading", range(8))
def test_window_bits_row_by_row_in_map_orientation(heading: int):
    v = values_at(WINDOW_MAP, 3, 3, heading, (6, 0))
    assert v[2:26].tolist() == WINDOW_BITS
    assert describe(key_at(WINDOW_MAP, 3, 3, heading, (6, 0)))["window"] == [
        "#.#..",
        ".##.#",
        "..R..",
        "#...#",
        ".#.##",
    ]


def window_bits(rows: str) -> list[int]:
    """``"##... ##... ##R.. ..."`` as the 24 window bits (``.`` free, ``R`` the robot, skipped)."""
    return [int(c == ".") for c in rows.replace(" ", "") if c != "R"]


def test_outside_the_map_is_blocked():
    grid = parse_ascii("....\n....\n....\n....\n")
    top_left = values_at(grid, 0, 0, 0, (3, 3))[2:26].tolist()
    assert top_left == window_bits("##### ##### ##R.. ##... ##...")
    bottom_right = values_at(grid, 3, 3, 0, (0, 0))[2:26].tolist()
    assert bottom_right == window_bits("...## ...## ..R## ##### #####")
    assert window_bits("#.#.. .##.# ..R.. #...# .#.##") == WINDOW_BITS


# -- distance levels ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("offset", "level"),
    [
        ((1, 0), 0),
        ((1, 1), 0),  # sqrt(2): still a neighbour
        ((2, 0), 1),
        ((2, 2), 1),  # 2.83, the window's far corner
        ((3, 0), 2),  # exactly the edge 3
        ((5, 3), 2),  # 5.83
        ((6, 0), 3),  # exactly 6
        ((11, 4), 3),  # 11.70
        ((12, 0), 4),
        ((23, 6), 4),  # 23.77
        ((24, 0), 5),
        ((300, 400), 5),
    ],
)
def test_distance_levels_at_the_edges(offset: tuple[int, int], level: int):
    kind, dist_edges, angle_edges = StateConfig().arrays()
    key = encode(kind, 0, 0, 0, 0, offset[0], offset[1], 1000, 1000, dist_edges, angle_edges)
    assert features(int(key))[26] == level


@given(st.integers(-30, 30), st.integers(-30, 30), st.integers(0, 7))
def test_near_levels_exactly_inside_the_window(dx: int, dy: int, heading: int):
    kind, dist_edges, angle_edges = StateConfig().arrays()
    key = encode(kind, 0, 40, 40, heading, 40 + dx, 40 + dy, 81, 81, dist_edges, angle_edges)
    inside = max(abs(dx), abs(dy)) <= 2
    assert (features(int(key))[26] <= 1) == inside


# -- views of a key ---------------------------------------------------------------------------------


@given(st.lists(st.integers(0, 2**35 - 1), min_size=1, max_size=50))
def test_features_and_features_batch_agree(keys: list[int]):
    for encoder in ("paper", "paper-heading"):
        batch = features_batch(np.array(keys, dtype=np.int64), encoder)
        assert batch.shape == (len(keys), 28)
        assert np.array_equal(batch, np.stack([features(k, encoder) for k in keys]))
    assert features(keys[0]).dtype == np.int8


def test_full_keys_have_no_28_values():
    with pytest.raises(ArgumentError):
        features(5, "full")
    with pytest.raises(ArgumentError):
        features_batch(np.array([5]), "full")
    with pytest.raises(ArgumentError, match="shape"):
        describe(5, "full")


def test_describe_names_every_field_of_a_paper_key():
    key = key_at(WINDOW_MAP, 3, 3, 4, (6, 0))  # facing west, goal up and to the right
    d = describe(key)
    assert set(d) == {"encoder", "rotation", "rotation_bits", "window", "distance_level", "angle_level"}
    # Bearing to (6, 0) from (3, 3) is +45 deg absolute; facing west (180) it is -135: right 90.
    assert d["encoder"] == "paper"
    assert (d["rotation"], d["rotation_bits"]) == ("right90", (0, 1))
    assert d["distance_level"] == 2  # 4.24 cells
    assert d["angle_level"] == 4  # 135 deg
    assert ROTATION_NAMES[2 * d["rotation_bits"][0] + d["rotation_bits"][1]] == d["rotation"]


@pytest.mark.parametrize("heading", range(8))
def test_describe_paper_heading_key(heading: int):
    key = key_at(WINDOW_MAP, 3, 3, heading, (6, 0), "paper-heading")
    d = describe(key, "paper-heading")
    assert d["encoder"] == "paper-heading"
    assert d["heading"] == heading
    assert d["window"][2] == "..R.."
    paper = describe(key_at(WINDOW_MAP, 3, 3, heading, (6, 0)))
    assert {k: v for k, v in d.items() if k not in ("heading", "encoder")} == {
        k: v for k, v in paper.items() if k != "encoder"
    }


@given(
    st.integers(1, 300),
    st.integers(1, 300),
    st.integers(0, 7),
    st.data(),
)
def test_describe_full_key_round_trip(width: int, height: int, heading: int, data: st.DataObject):
    cell = (data.draw(st.integers(0, width - 1)), data.draw(st.integers(0, height - 1)))
    goal = (data.draw(st.integers(0, width - 1)), data.draw(st.integers(0, height - 1)))
    kind, dist_edges, angle_edges = StateConfig(encoder="full").arrays()
    key = encode(kind, 0, *cell, heading, *goal, width, height, dist_edges, angle_edges)
    assert describe(int(key), Encoder.FULL, (height, width)) == {
        "encoder": "full",
        "cell": cell,
        "heading": heading,
        "goal": goal,
    }


# -- keys are distinct -------------------------------------------------------------------------------


@given(
    st.integers(0, 2**24 - 1), st.integers(0, 23), st.integers(0, 7), st.integers(-9, 9), st.integers(-9, 9)
)
def test_one_window_cell_changes_the_key(window: int, bit: int, heading: int, dx: int, dy: int):
    for encoder in ("paper", "paper-heading"):
        kind, dist_edges, angle_edges = StateConfig(encoder=encoder).arrays()
        a = encode(kind, window, 10, 10, heading, 10 + dx, 10 + dy, 21, 21, dist_edges, angle_edges)
        b = encode(
            kind, window ^ (1 << bit), 10, 10, heading, 10 + dx, 10 + dy, 21, 21, dist_edges, angle_edges
        )
        assert a != b
        diff = np.flatnonzero(features(int(a)) != features(int(b)))
        assert diff.tolist() == [2 + bit]


@given(
    st.integers(0, 2**24 - 1),
    st.tuples(st.integers(0, 7), st.integers(-30, 30), st.integers(-30, 30)),
    st.tuples(st.integers(0, 7), st.integers(-30, 30), st.integers(-30, 30)),
)
def test_keys_equal_exactly_when_the_values_are(window: int, first, second):
    x, y = 40, 40
    for encoder in ("paper", "paper-heading"):
        kind, dist_edges, angle_edges = StateConfig(encoder=encoder).arrays()
        keys, values = [], []
        for heading, dx, dy in (first, second):
            keys.append(
                int(encode(kind, window, x, y, heading, x + dx, y + dy, 81, 81, dist_edges, angle_edges))
            )
            value = reference(x, y, heading, x + dx, y + dy)
            values.append((value, heading) if encoder == "paper-heading" else value)
        assert (keys[0] == keys[1]) == (values[0] == values[1])


def test_full_keys_of_one_map_are_all_distinct():
    grid = parse_ascii("....\n.#..\n....\n")
    keys = {
        key_at(grid, x, y, h, (gx, gy), "full")
        for x, y in grid.free_cells().tolist()
        for gx, gy in grid.free_cells().tolist()
        for h in range(8)
    }
    assert len(keys) == grid.free_count**2 * 8


# -- configuration ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("changes", "fault"),
    [
        ({"distance_edges": (1.5, 3, 6, 12)}, "needs 5 thresholds"),
        ({"distance_edges": (1.5, 3, 6, 12, 24, 48)}, "needs 5 thresholds"),
        ({"distance_edges": (1.5, 3, 3, 12, 24)}, "strictly increasing"),
        ({"distance_edges": (3, 1.5, 6, 12, 24)}, "strictly increasing"),
        ({"distance_edges": (0, 3, 6, 12, 24)}, "positive"),
        ({"distance_edges": (-1, 3, 6, 12, 24)}, "positive"),
        ({"distance_edges": (1.5, float("nan"), 6, 12, 24)}, "increasing"),
        ({"angle_edges": (10, 20, 30, 40, 200)}, "must not exceed 180"),
        ({"angle_edges": (10, 20, 30, 40)}, "needs 5 thresholds"),
        ({"encoder": "bogus"}, "bogus"),
    ],
)
def test_state_config_rejects_bad_settings(changes, fault):
    with pytest.raises(ArgumentError, match=fault):
        StateConfig(**changes)


def test_state_config_keeps_good_edges_as_floats():
    config = StateConfig(
        encoder="paper_heading", distance_edges=(1, 2, 4, 8, 16), angle_edges=(10, 30, 60, 120, 180)
    )
    assert config.kind is Encoder.PAPER_HEADING
    assert config.distance_edges == (1.0, 2.0, 4.0, 8.0, 16.0)
    kind, dist_edges, _ = config.arrays()
    assert kind == 1 and dist_edges.dtype == np.float64
