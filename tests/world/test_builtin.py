"""Built-in maps: every one loads, has a sane shape, and the learning maps are solvable."""

from __future__ import annotations

import pytest

from qnav.errors import MapFormatError
from qnav.planners.astar import AStar
from qnav.world import builtin_names, builtin_scen_path, load_map
from qnav.world.builtin import BUILTINS, data_path

EXPECTED_SIZES = {
    "arena": (49, 49),
    "maze512-32-9": (512, 512),
    "warehouse-10-20-10-2-1": (161, 63),
    "turtlebot3-world": (384, 384),
    "depot": (604, 307),
    "ten-by-ten": (10, 10),
    "paper-20x20": (20, 20),
}


def test_at_least_six_drawn_maps_and_all_real_ones() -> None:
    kinds = [e.kind for e in BUILTINS.values()]
    assert kinds.count("ascii") >= 6
    assert kinds.count("movingai") == 9
    assert kinds.count("ros") == 3


@pytest.mark.parametrize("name", builtin_names())
def test_builtin_loads(name: str) -> None:
    grid = load_map(f"builtin:{name}")
    assert grid.name == name
    assert grid.source == f"builtin:{name}"
    assert 0 < grid.free_count <= grid.width * grid.height
    if name in EXPECTED_SIZES:
        assert (grid.width, grid.height) == EXPECTED_SIZES[name]
    entry = BUILTINS[name]
    assert data_path(entry.file).is_file()
    if entry.scen:
        assert builtin_scen_path(name) is not None and builtin_scen_path(name).is_file()


@pytest.mark.parametrize("name", [n for n, e in BUILTINS.items() if e.kind == "ascii"])
def test_drawn_maps_have_a_reachable_goal(name: str) -> None:
    grid = load_map(f"builtin:{name}")
    assert grid.start is not None and grid.goal is not None
    result = AStar(grid).plan(grid.start, grid.goal)
    assert result.success, result.reason


def test_ros_builtins_keep_their_frame() -> None:
    grid = load_map("builtin:turtlebot3-world")
    assert grid.resolution == pytest.approx(0.05)
    assert grid.origin == pytest.approx((-10.0, -10.0, 0.0))


def test_unknown_builtin() -> None:
    with pytest.raises(MapFormatError, match="builtin:nope: no such built-in map"):
        load_map("builtin:nope")


def test_shipped_sources_file_names_every_data_file() -> None:
    sources = data_path("SOURCES.md").read_text()
    for entry in BUILTINS.values():
        assert entry.file.split("/")[-1] in sources, entry.file
        if entry.scen:
            assert entry.scen.split("/")[-1].split("-even")[0] in sources
