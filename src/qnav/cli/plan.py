"""``qnav plan``: plan one start/goal query."""

from __future__ import annotations

import argparse
import json

from qnav.cli.args import (
    add_endpoint_options,
    add_map_options,
    check_force,
    endpoints,
    load_map_arg,
)
from qnav.errors import ArgumentError

PLANNERS = ("astar", "dijkstra")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("plan", help="plan a path from --start to --goal on --map")
    p.add_argument("--planner", choices=PLANNERS, default="astar", help="planner (default: astar)")
    add_map_options(p)
    add_endpoint_options(p, required=False)
    p.add_argument("--connectivity", type=int, choices=(4, 8), default=8, help="4 or 8 (default) moves")
    p.add_argument(
        "--corner-cutting",
        action="store_true",
        help="allow diagonal steps past a blocked side cell (off: the MovingAI rule)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plot", metavar="PNG", help="also draw the path to this picture")
    p.add_argument("--force", action="store_true", help="overwrite --plot if it exists")
    p.set_defaults(run=run)


def make_planner(name: str, grid, connectivity: int, corner_cutting: bool):  # type: ignore[no-untyped-def]
    if name == "astar":
        from qnav.planners.astar import AStar

        return AStar(grid, connectivity, corner_cutting)
    from qnav.planners.dijkstra import Dijkstra

    return Dijkstra(grid, connectivity, corner_cutting)


def run(args: argparse.Namespace) -> int:
    grid = load_map_arg(args)
    check_force(args.plot, args.force, "--plot")
    start, goal = endpoints(args, grid)
    if start is None or goal is None:
        raise ArgumentError(f"--start and --goal are required: the map {grid.name} stores none")
    result = make_planner(args.planner, grid, args.connectivity, args.corner_cutting).plan(start, goal)
    if args.plot:
        from qnav.plot.maps import plot_map, save_figure

        save_figure(
            plot_map(grid, start=start, goal=goal, paths={args.planner: result.cells}),
            args.plot,
            force=args.force,
        )
    if args.json:
        out = {"map": grid.name, "start": list(start), "goal": list(goal), **result.to_dict()}
        print(json.dumps(out))
    elif result.success:
        print(
            f"{args.planner} on {grid.name}: {start} -> {goal}: length {result.length:.6f}, "
            f"{len(result.cells)} cells, {result.expansions} expansions, "
            f"{result.seconds * 1000:.2f} ms"
        )
    else:
        print(f"{args.planner} on {grid.name}: {start} -> {goal}: FAILED: {result.reason}")
    return 0 if result.success else 1
