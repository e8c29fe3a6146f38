"""The world: occupancy grids, their file formats, built-in maps and generators."""

from __future__ import annotations

from qnav.world.builtin import builtin_entry, builtin_names, builtin_scen_path, load_builtin
from qnav.world.generators import perfect_maze, random_field
from qnav.world.grid import Cell, Grid
from qnav.world.load import load_map, load_map_file
from qnav.world.movingai import ScenarioLine, read_map, read_scen, write_map

__all__ = [
    "Cell",
    "Grid",
    "ScenarioLine",
    "builtin_entry",
    "builtin_names",
    "builtin_scen_path",
    "load_builtin",
    "load_map",
    "load_map_file",
    "perfect_maze",
    "random_field",
    "read_map",
    "read_scen",
    "write_map",
]
