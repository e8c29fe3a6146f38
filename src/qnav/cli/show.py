"""``qnav show``: a picture of a map."""

from __future__ import annotations

import argparse

from qnav.cli.args import (
    add_endpoint_options,
    add_map_options,
    check_force,
    endpoints,
    load_map_arg,
)
from qnav.cli.notes import wrote
from qnav.errors import ArgumentError


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("show")
    p.add_argument("map_file", nargs="?", metavar="MAP", help="map file or builtin:NAME (or --map MAP)")
    add_map_options(p, required=False)
    add_endpoint_options(p, required=False)
    p.add_argument("--out", metavar="PNG", help="output picture (default: NAME.png)")
    p.add_argument("--force", action="store_true", help="overwrite --out if it exists")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from qnav.plot.figure import save_figure
    from qnav.plot.map_drawing import plot_map

    if (args.map_file is None) == (args.map is None):
        raise ArgumentError("show: give the map once, as MAP or as --map MAP")
    grid = load_map_arg(args, args.map_file if args.map_file is not None else args.map)
    out = args.out or f"{grid.name}.png"
    check_force(out, args.force, "--out")
    start, goal = endpoints(args, grid)
    path = save_figure(plot_map(grid, start=start, goal=goal), out, force=args.force)
    wrote(args, path)
    print(f"{grid.name}: {grid.width}x{grid.height}, {grid.free_count} free cells -> {path}")
    return 0
