"""``qnav bench ...``: speed benchmarks, printed as ratios against peers run alongside."""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import asdict

from qnav.errors import ArgumentError


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bench", help="benchmarks against peer implementations")
    bsub = p.add_subparsers(dest="bench", metavar="BENCH", required=True)
    a = bsub.add_parser("astar", help="A* against pyastar2d and scipy's Dijkstra on .scen queries")
    a.add_argument(
        "--maps", nargs="+", metavar="NAME", help="built-in maps with .scen files (default: all)"
    )
    a.add_argument(
        "--queries", type=int, default=200, help="last N lines of each .scen (default 200)"
    )
    a.add_argument(
        "--rounds", type=int, default=3, help="timed rounds; the best counts (default 3)"
    )
    a.add_argument("--json", action="store_true", help="print JSON")
    a.set_defaults(run=run_astar)


def run_astar(args: argparse.Namespace) -> int:
    from qnav.bench.astar import DEFAULT_MAPS, bench_astar

    maps = args.maps or list(DEFAULT_MAPS)
    unknown = [m for m in maps if m.removeprefix("builtin:") not in DEFAULT_MAPS]
    if unknown:
        raise ArgumentError(
            f"--maps: {', '.join(unknown)} not among the built-in maps with .scen files: "
            f"{', '.join(DEFAULT_MAPS)}"
        )
    if args.queries < 1 or args.rounds < 1:
        raise ArgumentError("--queries and --rounds must be at least 1")
    results = bench_astar(
        [m.removeprefix("builtin:") for m in maps],
        args.queries,
        args.rounds,
        progress=None if args.json else lambda n: print(f"  timing {n} ...", file=sys.stderr),
    )
    if args.json:
        print(json.dumps([asdict(r) for r in results], indent=2))
        return 0
    print(
        f"{'map':24} {'size':>9} {'queries':>7} {'planner':16} {'ms/query':>9} {'exact':>9} "
        f"{'setup ms':>9} {'ours faster by':>14}"
    )
    for r in results:
        ours = r.peer("qnav-astar")
        for p in r.peers:
            ratio = (
                ""
                if p.name == "qnav-astar" or ours is None or p.ms_per_query != p.ms_per_query
                else f"{p.ms_per_query / ours.ms_per_query:.2f}x"
            )
            ms = "-" if p.ms_per_query != p.ms_per_query else f"{p.ms_per_query:.3f}"
            print(
                f"{r.map:24} {r.size:>9} {r.queries:>7} {p.name:16} {ms:>9} "
                f"{p.exact:>4}/{p.queries:<4} {p.setup_ms:>9.1f} {ratio:>14}  {p.note}"
            )
    return 0
