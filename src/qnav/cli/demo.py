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
    p.add_argument("--seed", type=int, default=0, help="seed of every random choice (default 0)")
    p.add_argument("--episodes", type=int, default=20_000, help="Q-learning episode cap (default 20000)")
    p.add_argument("--pairs", type=int, default=50, help="random pairs for the evaluation (default 50)")
    p.add_argument("--cycles", type=int, default=20, help="cap on hybrid cycles (default 20)")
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
    import sys

    from qnav.report.demo import format_report, run_demo
    from qnav.world.load import load_map

    if args.seed < 0 or args.episodes < 1 or args.pairs < 1 or args.cycles < 1:
        raise ArgumentError("--seed must be >= 0, --episodes, --pairs and --cycles >= 1")
    out = Path(args.out)
    from qnav.robot.maps import MapSet

    try:  # a bad or unusable --map fails before anything is written
        MapSet.build([load_map(args.map)])
    except ArgumentError as exc:
        raise ArgumentError(f"--map: {exc}") from None
    prepare_out_dir(out, args.force)
    bar = None
    if not args.json:
        from tqdm import tqdm

        bar = tqdm(total=None, bar_format="{desc} [{elapsed}]", file=sys.stderr, leave=False, disable=None)

    def progress(message: str) -> None:
        if bar is not None:
            bar.set_description_str(f"demo: {message}")

    result = run_demo(out, args.map, args.seed, args.episodes, args.pairs, args.cycles, progress)
    if bar is not None:
        bar.close()
    metrics = result.metrics()
    if args.json:
        print(json.dumps(metrics))
        return 0
    print(format_report(result))
    print()
    print("wrote " + ", ".join(sorted(result.files.values())))
    return 0  # a planner that failed is a finding, shown in the tables, not an error of the demo
