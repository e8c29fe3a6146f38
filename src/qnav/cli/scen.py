"""``qnav scen``: check a planner against every optimal length of a MovingAI ``.scen`` file."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from qnav.cli.args import add_map_options, bounded_int, file_name, load_map_arg
from qnav.errors import ArgumentError, ScenarioError
from qnav.evaluate.scenarios import run_scenarios
from qnav.fileio.jsontext import json_text
from qnav.planners.registry import SEARCH_PLANNERS
from qnav.progress import meter_for
from qnav.world.builtin import BUILTINS, PREFIX, scen_source
from qnav.world.movingai import MAX_SCEN_LINES, check_one_map, check_scen_fits, read_scen


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("scen")
    p.add_argument(
        "scen",
        type=file_name,
        metavar="FILE.scen",
        help="scenario file, or builtin:NAME for a built-in map's own scenarios",
    )
    add_map_options(p, required=False)
    p.add_argument("--planner", choices=SEARCH_PLANNERS, default="astar")
    p.add_argument(
        "--limit", type=bounded_int(1, MAX_SCEN_LINES), metavar="N", help="run only the first N lines"
    )
    p.add_argument("--last", action="store_true", help="with --limit: the last N lines instead")
    p.add_argument(
        "--tolerance",
        type=float,
        help="allowed length error (default: half the last printed decimal + 1e-8 relative)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(run=run)


def _find_map(scen: Path, map_name: str) -> str:
    """The map a .scen names: beside the file, else a built-in of that name."""
    base = Path(map_name.replace("\\", "/")).name
    beside = scen.parent / base
    if beside.exists():
        return str(beside)
    stem = base[: -len(".map")] if base.endswith(".map") else base
    if stem in BUILTINS:
        return PREFIX + stem
    raise ScenarioError(f"{scen}: its map {base} is not beside it nor built in; pass --map")


def run(args: argparse.Namespace) -> int:
    from qnav.planners.registry import SearchPlanner

    path, brought = scen_source(args.scen)
    map_spec = args.map or brought
    if args.last and args.limit is None:
        raise ArgumentError("--last: give --limit N too (the last N lines)")
    if args.tolerance is not None and not (math.isfinite(args.tolerance) and args.tolerance >= 0):
        # A NaN or infinite tolerance would pass every line, failed plans included.
        raise ArgumentError(f"--tolerance: {args.tolerance} must be a finite number >= 0")
    lines = read_scen(path)
    if not lines:
        raise ScenarioError(f"{path}: no scenario lines after the version line")
    check_one_map(lines, str(path))
    if args.limit is not None:
        lines = lines[-args.limit :] if args.last else lines[: args.limit]
    grid = load_map_arg(args, map_spec or _find_map(path, lines[0].map_name))
    check_scen_fits(lines, grid, str(path))
    planner = SearchPlanner(args.planner)
    meter = meter_for(enabled=not (args.log_quiet or args.json), prefix="scen: ")
    with meter.stage(f"{path.name} on {grid.name}", len(lines), "lines") as stage:
        report = run_scenarios(lambda s, g: planner.plan(grid, s, g), lines, args.tolerance, stage.update)
    if args.json:
        print(json_text({"scen": str(path), "map": grid.name, "planner": args.planner, **report.to_dict()}))
        return 0 if report.ok else 1
    print(f"{path.name} on {grid.name} ({grid.width}x{grid.height}), planner {args.planner}")
    print(f"{'bucket':>6} {'lines':>6} {'mismatch':>8} {'max |error|':>12}")
    for b in sorted(report.buckets.values(), key=lambda b: b.bucket):
        print(f"{b.bucket:>6} {b.lines:>6} {b.mismatches:>8} {b.max_abs_error:>12.3g}")
    per = report.seconds / max(report.lines, 1) * 1000
    print(
        f"{report.lines} lines, {len(report.mismatches)} mismatches, worst |error| "
        f"{report.max_abs_error:.3g}, {report.seconds:.3f} s ({per:.3f} ms per query)"
    )
    for m in report.mismatches[:20]:
        print(
            f"  line {m['line']}: {m['start']} -> {m['goal']}: expected {m['expected']}, "
            f"got {m['got']} {m['reason']}"
        )
    return 0 if report.ok else 1
