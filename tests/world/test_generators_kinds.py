"""The generated map kinds: exact size, one 4-connected free region, reproducible, and each
kind looking like what it claims (rooms split by walls with doors, mazes of their corridor
width, halls of their obstacle share, corridor buildings of long runs)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy import ndimage

from qnav.errors import ArgumentError
from qnav.planners.astar import AStar
from qnav.world.generators.registry import MAP_KINDS, generate, generate_spec, kind_names, parse_kind_spec
from qnav.world.generators.rooms import room_layout

KINDS = st.sampled_from(sorted(MAP_KINDS))
SIDES = st.integers(16, 80)
SEEDS = st.integers(0, 2**31)


def components(free: np.ndarray) -> int:
    return int(ndimage.label(free)[1])  # scipy's default structure is 4-connectivity


@given(KINDS, SIDES, SIDES, SEEDS)
def test_every_kind_is_exactly_its_size_and_one_region(kind: str, width: int, height: int, seed: int) -> None:
    grid = generate(kind, width, height, seed)
    assert grid.shape == (height, width)
    assert grid.free_count >= 2
    assert components(grid.free) == 1
    assert grid.name == f"{kind}-{width}x{height}-s{seed}"


@pytest.mark.parametrize("kind", kind_names())
def test_far_corners_of_the_free_region_are_joined_by_a_plan(kind: str) -> None:
    grid = generate(kind, 40, 32, 7)
    cells = grid.free_cells()
    a, b = cells[np.argmin(cells.sum(axis=1))], cells[np.argmax(cells.sum(axis=1))]
    assert AStar(grid).plan(tuple(a), tuple(b)).success


@pytest.mark.parametrize("kind", kind_names())
def test_same_seed_same_map_other_seeds_other_maps(kind: str) -> None:
    a, b = generate(kind, 48, 40, 5), generate(kind, 48, 40, 5)
    assert np.array_equal(a.free, b.free)
    others = {generate(kind, 48, 40, s).digest() for s in range(6, 11)}
    assert a.digest() not in others and len(others) == 5


@given(SIDES, SIDES, SEEDS)
def test_rooms_are_walled_apart_and_joined_only_by_doors(width: int, height: int, seed: int) -> None:
    layout = room_layout(width, height, seed)
    assert len(layout.rooms) >= 3
    # Shut the doors: the floor falls apart into one region per room (furniture never splits one).
    assert components(layout.free & ~layout.doors) == len(layout.rooms)
    assert components(layout.free) == 1
    door_labels, n_doors = ndimage.label(layout.doors)
    widths = np.bincount(door_labels.ravel())[1:]
    assert n_doors >= len(layout.rooms) - 1  # a spanning tree of rooms needs that many
    assert widths.min() >= 1 and widths.max() <= 3
    for _x, _y, w, h in layout.rooms:
        assert w >= 6 and h >= 6


@given(SIDES, SIDES, SEEDS, st.integers(1, 4), st.sampled_from([0.0, 0.3]))
def test_maze_corridors_are_as_wide_as_asked(
    width: int, height: int, seed: int, corridor: int, loops: float
) -> None:
    if min(width, height) < 2 * corridor + 3:
        with pytest.raises(ArgumentError, match="too small"):
            generate("maze", width, height, seed, corridor=corridor, loops=loops)
        return
    free = generate("maze", width, height, seed, corridor=corridor, loops=loops).free
    wider = np.ones((corridor + 1, corridor + 1), dtype=bool)
    # No free square one cell wider than the corridor: walls stand between every passage.
    assert not ndimage.binary_erosion(free, wider, border_value=0).any()
    square = np.ones((corridor, corridor), dtype=bool)
    assert ndimage.binary_erosion(free, square, border_value=0).any()


def test_braided_maze_has_more_free_cells_than_the_perfect_one() -> None:
    perfect = generate("maze", 64, 64, 3, corridor=1)
    braided = generate("maze", 64, 64, 3, corridor=1, loops=0.5)
    # A perfect 31x31 maze has 2n-1 free cells; knocking down walls only adds cells.
    assert perfect.free_count == 2 * 31 * 31 - 1
    assert braided.free_count > perfect.free_count + 100


@given(SIDES, SIDES, SEEDS)
def test_hall_is_mostly_free_with_sparse_obstacles(width: int, height: int, seed: int) -> None:
    grid = generate("hall", width, height, seed)
    inside = grid.free[1:-1, 1:-1]
    share = 1 - inside.mean()
    assert 0.015 <= share <= 0.2
    assert not grid.free[0].any() and not grid.free[:, 0].any()


@pytest.mark.parametrize("style", ["pillars", "shelves", "blocks"])
def test_hall_density_is_met_for_each_style(style: str) -> None:
    grid = generate("hall", 80, 80, 1, density=0.12, style=style)
    share = 1 - grid.free[1:-1, 1:-1].mean()
    assert 0.09 <= share <= 0.15


@given(SIDES, SIDES, SEEDS)
def test_corridors_are_long_narrow_runs_in_blocked_rock(width: int, height: int, seed: int) -> None:
    free = generate("corridors", width, height, seed).free
    assert 0.05 <= free.mean() <= 0.6
    longest = max(_longest_run(free), _longest_run(free.T))
    assert longest >= 0.5 * min(width, height)


def _longest_run(free: np.ndarray) -> int:
    best = 0
    for row in free:
        run = 0
        for v in row:
            run = run + 1 if v else 0
            best = max(best, run)
    return best


def test_names_carry_the_parameters_given() -> None:
    assert generate("maze", 48, 48, 2, corridor=2).name == "maze-48x48-corridor2-s2"
    assert generate("rooms", 64, 64, 3).name == "rooms-64x64-s3"
    assert generate("random", 32, 32, 0, density=0.2).name == "random-32x32-s0"  # the default


def test_spec_strings_parse_to_kind_size_and_typed_params() -> None:
    assert parse_kind_spec("rooms:64x64") == ("rooms", 64, 64, {})
    assert parse_kind_spec("maze:48x32:corridor=2") == ("maze", 48, 32, {"corridor": 2})
    *_, params = parse_kind_spec("hall:64x64:density=0.1,style=shelves:border=false")
    assert params == {"density": 0.1, "style": "shelves", "border": False}
    assert generate_spec("maze:48x48:corridor=2", seed=2).name == "maze-48x48-corridor2-s2"


@pytest.mark.parametrize(
    ("spec", "fault"),
    [
        ("rooms", "must be KIND:WxH"),
        ("castle:64x64", "known kinds: random, rooms, maze, corridors, hall"),
        ("rooms:64by64", "WIDTHxHEIGHT"),
        ("maze:48x48:corridor=wide", "must be an integer"),
        ("maze:48x48:corridor=9", "must be in 1..4"),
        ("maze:48x48:width=2", "its parameters: corridor, loops"),
        ("maze:48x48:corridor", "must be name=value"),
        ("maze:48x48:corridor=1,corridor=2", "given twice"),
        ("hall:48x48:style=forest", "not one of pillars, shelves, blocks"),
    ],
)
def test_bad_specs_are_refused_naming_the_spec(spec: str, fault: str) -> None:
    with pytest.raises(ArgumentError, match=fault) as info:
        parse_kind_spec(spec)
    assert repr(spec) in str(info.value)


@pytest.mark.parametrize(
    ("args", "params", "fault"),
    [
        (("castle", 64, 64), {}, "known kinds"),
        (("rooms", 10, 64), {}, "too small"),
        (("corridors", 64, 8), {}, "too small"),
        (("random", 2, 2), {}, "too small"),
        (("rooms", 64, 64), {"doors": 2}, "its parameters"),
        (("hall", 64, 64), {"density": True}, "must be a number"),
        (("random", 64, 64, -1), {}, "seed"),
        (("random", 64.0, 64), {}, "must be an integer"),
    ],
)
def test_bad_calls_are_refused(args: tuple, params: dict, fault: str) -> None:
    with pytest.raises(ArgumentError, match=fault):
        generate(*args, **params)


def test_seeded_defaults_vary_with_the_seed() -> None:
    widths = set()
    for seed in range(12):
        free = generate("maze", 64, 64, seed).free
        widths.add(
            max(c for c in (1, 2, 3) if ndimage.binary_erosion(free, np.ones((c, c)), border_value=0).any())
        )
    assert widths == {1, 2, 3}
    styles = {generate("hall", 48, 48, seed).source.split("style=")[1].split(",")[0] for seed in range(12)}
    assert styles == {"pillars", "shelves", "blocks"}
