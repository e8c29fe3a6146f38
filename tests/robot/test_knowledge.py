"""What the robot knows: the known map's states, its update from one window, the changed cells it
reports and the share of the map seen."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from qnav.errors import ArgumentError
from qnav.robot.knowledge import BLOCKED, FREE, UNSEEN, Knowledge
from qnav.robot.sensing import WINDOW_RADIUS
from qnav.world.grid import Grid
from qnav.world.load import load_map

from ..strategies import grids

ROOM = load_map("builtin:room-32-32-4")


def test_sensed_starts_unseen_and_full_starts_as_the_true_map() -> None:
    unseen = Knowledge.for_mode("sensed", ROOM)
    assert unseen.known.dtype == np.int8 and unseen.known.shape == ROOM.shape == unseen.shape
    assert (unseen.known == UNSEEN).all()
    assert unseen.radius == WINDOW_RADIUS == 2
    full = Knowledge.for_mode("full", ROOM)
    assert np.array_equal(full.known == FREE, ROOM.free)
    assert np.array_equal(full.known == BLOCKED, ~ROOM.free)
    assert full.seen_share(ROOM.free) == 1.0
    assert full.sense(ROOM.free, (5, 5)).size == 0  # the true map holds nothing new


def test_one_window_in_the_open_reports_its_25_cells_once() -> None:
    k = Knowledge.unseen(ROOM.shape)
    x, y = 10, 10
    changed = k.sense(ROOM.free, (x, y))
    ys, xs = np.divmod(changed, ROOM.width)
    assert sorted(zip(xs.tolist(), ys.tolist(), strict=True)) == [
        (xx, yy) for xx in range(x - 2, x + 3) for yy in range(y - 2, y + 3)
    ]
    window = k.known[y - 2 : y + 3, x - 2 : x + 3]
    assert np.array_equal(window == FREE, ROOM.free[y - 2 : y + 3, x - 2 : x + 3])
    assert (np.delete(k.known.ravel(), changed) == UNSEEN).all()
    assert k.sense(ROOM.free, (x, y)).size == 0  # nothing new the second time
    assert k.seen_share(ROOM.free) == pytest.approx(np.count_nonzero(window == FREE) / ROOM.free_count)


def test_a_window_at_the_corner_is_clipped_to_the_map() -> None:
    k = Knowledge.unseen(ROOM.shape, radius=3)
    assert k.sense(ROOM.free, (0, 0)).size == 16  # 4 x 4 of the 7 x 7 lie on the map
    assert (k.known[:4, :4] != UNSEEN).all() and (k.known[4:, :] == UNSEEN).all()


def test_a_moving_obstacle_is_seen_coming_and_going() -> None:
    world = np.ones((9, 9), dtype=bool)
    k = Knowledge.unseen(world.shape)
    k.sense(world, (4, 4))
    world[5, 3] = False
    assert k.sense(world, (4, 4)).tolist() == [5 * 9 + 3]
    assert k.known[5, 3] == BLOCKED
    world[5, 3] = True
    assert k.sense(world, (4, 4)).tolist() == [5 * 9 + 3]
    assert k.known[5, 3] == FREE
    assert k.passable().all()  # the rest is unseen: passable under the freespace assumption


@given(grids(max_side=20), st.lists(st.tuples(st.integers(0, 19), st.integers(0, 19)), max_size=8),
       st.integers(1, 4))  # fmt: skip
def test_known_is_the_true_map_on_the_windows_seen_and_unseen_elsewhere(grid: Grid, poses, radius) -> None:
    k = Knowledge.unseen(grid.shape, radius)
    seen = np.zeros(grid.shape, dtype=bool)
    for x, y in poses:
        x, y = x % grid.width, y % grid.height
        before = k.known.copy()
        changed = k.sense(grid.free, (x, y))
        assert sorted(changed.tolist()) == np.flatnonzero(before != k.known).tolist()
        seen[max(0, y - radius) : y + radius + 1, max(0, x - radius) : x + radius + 1] = True
    assert np.array_equal(k.known == UNSEEN, ~seen)
    assert np.array_equal(k.known[seen] == FREE, grid.free[seen])
    if grid.free_count:
        assert k.seen_share(grid.free) == np.count_nonzero(seen & grid.free) / grid.free_count


@pytest.mark.parametrize(
    ("make", "words"),
    [
        (lambda: Knowledge.unseen((4, 4), radius=0), "1..4096"),
        (lambda: Knowledge.unseen((4, 4), radius=True), "whole number"),
        (lambda: Knowledge.for_mode("partial", ROOM), "full, sensed"),
        (lambda: Knowledge(np.zeros((3, 3), dtype=np.int16)), "int8"),
        (lambda: Knowledge(np.full((3, 3), 5, dtype=np.int8)), "unseen"),
        (lambda: Knowledge.unseen((4, 4)).sense(np.ones((5, 4), dtype=bool), (0, 0)), "shape"),
    ],
)
def test_bad_knowledge_is_refused_in_one_line(make, words: str) -> None:
    with pytest.raises(ArgumentError, match=words):
        make()
