"""Maps shipped inside the package, addressed as ``builtin:NAME``.

Hand-drawn ASCII maps for the paper's settings and classic traps, plus real benchmark maps:
MovingAI grids with their ``.scen`` files and ROS map_server maps. Origins and licences are in
``qnav/world/data/SOURCES.md``.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from qnav.errors import MapFormatError, ScenarioError
from qnav.world.formats import read_as
from qnav.world.grid import Grid

PREFIX = "builtin:"


@dataclass(frozen=True)
class BuiltinMap:
    """One shipped map: its file (inside ``qnav/world/data``), kind and optional scenarios."""

    name: str
    kind: str  # a kind of qnav.world.formats.FORMATS
    file: str
    description: str
    scen: str | None = None


_MOVINGAI = [
    ("empty-16-16", "empty-16-16-even-10.scen", "MovingAI MAPF: empty 16x16"),
    ("empty-32-32", "empty-32-32-even-10.scen", "MovingAI MAPF: empty 32x32"),
    ("random-32-32-10", "random-32-32-10-random-1.scen", "MovingAI MAPF: 10% random obstacles"),
    ("room-32-32-4", "room-32-32-4-even-10.scen", "MovingAI MAPF: rooms with doors"),
    ("maze-32-32-2", "maze-32-32-2-even-10.scen", "MovingAI MAPF: maze, corridors 2 wide"),
    ("arena", "arena.map.scen", "MovingAI: Dragon Age: Origins arena"),
    ("random-64-64-20", "random-64-64-20-even-10.scen", "MovingAI MAPF: 20% random obstacles"),
    ("warehouse-10-20-10-2-1", "warehouse-10-20-10-2-1-even-10.scen", "MovingAI MAPF: warehouse"),
    ("maze512-32-9", "maze512-32-9.map.scen", "MovingAI: 512x512 maze, corridors 32 wide"),
]

BUILTINS: dict[str, BuiltinMap] = {
    m.name: m
    for m in [
        BuiltinMap("empty-room", "ascii", "ascii/empty-room.txt", "empty 16x16 walled room"),
        BuiltinMap("paper-20x20", "ascii", "ascii/paper-20x20.txt", "20x20 obstacle field like the paper's"),
        BuiltinMap("u-trap", "ascii", "ascii/u-trap.txt", "U-shaped trap between start and goal"),
        BuiltinMap("small-maze", "ascii", "ascii/small-maze.txt", "small perfect maze"),
        BuiltinMap("four-rooms", "ascii", "ascii/four-rooms.txt", "four rooms joined by doorways"),
        BuiltinMap("corridor", "ascii", "ascii/corridor.txt", "two halls and a narrow corridor"),
        *(
            BuiltinMap(name, "movingai", f"movingai/{name}.map", desc, f"movingai/{scen}")
            for name, scen, desc in _MOVINGAI
        ),
        BuiltinMap("turtlebot3-world", "ros", "ros/map.yaml", "ROS: TurtleBot3 world, 0.05 m cells"),
        BuiltinMap("depot", "ros", "ros/depot.yaml", "ROS Nav2: depot, 0.05 m cells"),
        BuiltinMap("ten-by-ten", "ros", "ros/TenByTen.yaml", "ROS Nav2 costmap test map, 1 m cells"),
    ]
}


def data_path(relative: str) -> Path:
    """The path of a file shipped in ``qnav/world/data``."""
    return Path(str(resources.files("qnav") / "world" / "data" / relative))


def builtin_names() -> list[str]:
    """Names of all built-in maps, in listing order."""
    return list(BUILTINS)


def builtin_entry(name: str) -> BuiltinMap:
    """The :class:`BuiltinMap` called ``name`` (with or without the ``builtin:`` prefix)."""
    key = name[len(PREFIX) :] if name.startswith(PREFIX) else name
    try:
        return BUILTINS[key]
    except KeyError:
        raise MapFormatError(
            f"{PREFIX}{key}: no such built-in map (see 'qnav maps'; known: {', '.join(BUILTINS)})"
        ) from None


def load_builtin(name: str, **options: object) -> Grid:
    """Load the built-in map ``name``; ``options`` go to the format's loader."""
    entry = builtin_entry(name)
    grid = read_as(entry.kind, data_path(entry.file), options)
    return _renamed(grid, entry.name)


def builtin_scen_path(name: str) -> Path | None:
    """The shipped ``.scen`` file of the built-in map ``name``, if it has one."""
    entry = builtin_entry(name)
    return data_path(entry.scen) if entry.scen else None


def scen_source(spec: str) -> tuple[Path, str | None]:
    """The ``.scen`` file that ``spec`` names, and the map it brings: a path brings none;
    ``builtin:NAME`` is the built-in map's shipped scenarios, and brings ``builtin:NAME``. The
    one resolver of every option that takes a ``.scen`` (a built-in map without one is a
    :class:`~qnav.errors.ScenarioError`)."""
    if not spec.startswith(PREFIX):
        return Path(spec), None
    path = builtin_scen_path(spec)
    if path is None:
        have = ", ".join(PREFIX + n for n, e in BUILTINS.items() if e.scen)
        raise ScenarioError(f"{spec}: this built-in map has no .scen file (those with one: {have})")
    return path, PREFIX + builtin_entry(spec).name


def _renamed(grid: Grid, name: str) -> Grid:
    return Grid(
        grid.free,
        name=name,
        source=PREFIX + name,
        resolution=grid.resolution,
        origin=grid.origin,
        unknown=grid.unknown,
        start=grid.start,
        goal=grid.goal,
    )
