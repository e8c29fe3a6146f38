"""The world: occupancy grids, their file formats (one registry, :mod:`qnav.world.formats`),
built-in maps, generators and moving obstacles."""

from __future__ import annotations

from qnav.world.builtin import builtin_entry, builtin_names, builtin_scen_path, load_builtin
from qnav.world.formats import FORMATS, LoaderOption, MapFormat
from qnav.world.generators.maze import perfect_maze
from qnav.world.generators.random_field import random_field
from qnav.world.generators.registry import MAP_KINDS, MapKind, generate, parse_kind_spec
from qnav.world.grid import Cell, Grid
from qnav.world.load import load_map, load_map_file
from qnav.world.movingai import ScenarioLine, read_map, read_scen, write_map

__all__ = [
    "FORMATS",
    "MAP_KINDS",
    "Cell",
    "Grid",
    "LoaderOption",
    "MapFormat",
    "MapKind",
    "ScenarioLine",
    "builtin_entry",
    "builtin_names",
    "builtin_scen_path",
    "generate",
    "load_builtin",
    "load_map",
    "load_map_file",
    "parse_kind_spec",
    "perfect_maze",
    "random_field",
    "read_map",
    "read_scen",
    "write_map",
]
