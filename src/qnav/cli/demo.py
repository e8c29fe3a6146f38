"""``qnav demo``: the main job on an embedded map, end to end, with its pictures."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from qnav.errors import ArgumentError
from qnav.fileio import atomic_write_bytes

MARKER = ".qnav-demo"


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("demo", help="run the demo on a built-in map and write its pictures")
    p.add_argument("--out", default="demo-out", metavar="DIR", help="output folder (default demo-out)")
    p.add_argument("--map", default="builtin:paper-20x20", help="map (default builtin:paper-20x20)")
    p.add_argument("--json", action="store_true", help="print the metrics as JSON")
    p.add_argument("--force", action="store_true", help="write into a folder qnav did not make")
    p.set_defaults(run=run)


def prepare_out_dir(out: Path, force: bool) -> None:
    """Make ``out``; refuse a non-empty folder that an earlier demo did not make (unless ``force``)."""
    if out.exists() and not out.is_dir():
        raise ArgumentError(f"--out: {out} exists and is not a folder")
    if out.exists() and any(out.iterdir()) and not (out / MARKER).exists() and not force:
        raise ArgumentError(
            f"--out: {out} holds files qnav did not write; pass --force or pick another folder"
        )
    atomic_write_bytes(
        out / MARKER,
        b"written by qnav demo; files here are replaced on the next run\n",
        force=True,
        error=ArgumentError,
    )


def run(args: argparse.Namespace) -> int:
    from qnav.planners.astar import AStar
    from qnav.plot.maps import plot_map, save_figure
    from qnav.world.load import load_map

    out = Path(args.out)
    # The map first: a bad --map must not leave an empty output folder behind.
    grid = load_map(args.map)
    start, goal = grid.start, grid.goal
    if start is None or goal is None:
        cells = grid.free_cells()
        if len(cells) == 0:
            raise ArgumentError(f"--map: the map {grid.name} has no free cell to plan between")
        # Plain ints: numpy integers would not go into metrics.json.
        start = (int(cells[0][0]), int(cells[0][1]))
        goal = (int(cells[-1][0]), int(cells[-1][1]))
    prepare_out_dir(out, args.force)
    result = AStar(grid).plan(start, goal)
    picture = save_figure(
        plot_map(
            grid,
            start=start,
            goal=goal,
            paths={"astar": result.cells},
            title=f"A* on {grid.name}: length {result.length:.2f}",
        ),
        out / "astar.png",
        force=True,
    )
    metrics = {
        "map": grid.name,
        "start": list(start),
        "goal": list(goal),
        "planners": {"astar": result.to_dict()},
    }
    atomic_write_bytes(out / "metrics.json", (json.dumps(metrics, indent=2) + "\n").encode(), force=True)
    if args.json:
        print(json.dumps(metrics))
    else:
        print(
            f"A* on {grid.name} ({grid.width}x{grid.height}) from {start} to {goal}: "
            f"length {result.length:.3f}, {result.expansions} expansions, {result.seconds * 1000:.2f} ms"
        )
        print(f"wrote {picture} and {out / 'metrics.json'}")
    return 0 if result.success else 1
