"""``qnav demo``: the main job on an embedded map, end to end, with its pictures."""

from __future__ import annotations

import argparse
from pathlib import Path

from qnav.errors import ArgumentError
from qnav.evaluate.compare import MAX_PAIRS
from qnav.fileio.jsontext import json_text
from qnav.fileio.writing import OutputClaim, atomic_write_bytes, claim_folder, folder_entries

MARKER = ".qnav-demo"
#: The largest ``--pairs`` accepted (each pair is planned by four planners, twice).


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("demo")
    p.add_argument("--out", default="demo-out", metavar="DIR", help="output folder (default demo-out)")
    p.add_argument("--map", default="builtin:paper-20x20", help="map (default builtin:paper-20x20)")
    p.add_argument("--seed", type=int, default=0, help="seed of every random choice (default 0)")
    p.add_argument("--episodes", type=int, default=20_000, help="Q-learning episode cap (default 20000)")
    p.add_argument("--pairs", type=int, default=50, help="random pairs for the evaluation (default 50)")
    p.add_argument("--cycles", type=int, default=20, help="cap on hybrid cycles (default 20)")
    p.add_argument("--json", action="store_true", help="print the metrics as JSON")
    p.add_argument("--force", action="store_true", help="write into a folder qnav did not make")
    p.set_defaults(run=run)


def prepare_out_dir(out: Path, force: bool) -> OutputClaim:
    """Make and lock ``out``; refuse a non-empty folder that an earlier demo did not make (unless
    ``force``), a folder where one of the demo's files goes, or a folder another run holds. The
    caller releases the returned claim when the demo is done."""
    from qnav.report.demo import OUTPUT_NAMES

    if out.exists() and not out.is_dir():
        raise ArgumentError(f"--out: {out} exists and is not a folder")
    if out.is_dir() and folder_entries(out) and not (out / MARKER).exists() and not force:
        raise ArgumentError(
            f"--out: {out} holds files qnav did not write; pass --force or pick another folder"
        )
    for name in OUTPUT_NAMES:
        if (out / name).is_dir():
            raise ArgumentError(f"--out: {out / name} is a folder, where the demo writes a file")
    claim = claim_folder(out, "--out")
    try:
        atomic_write_bytes(
            out / MARKER,
            b"written by qnav demo; files here are replaced on the next run\n",
            force=True,
            error=ArgumentError,
        )
    except BaseException:
        claim.release()
        raise
    return claim


def run(args: argparse.Namespace) -> int:

    from qnav.learn.settings import MAX_CYCLES, MAX_EPISODES
    from qnav.world.load import load_map

    if args.seed < 0 or args.episodes < 1 or args.pairs < 1 or args.cycles < 1:
        raise ArgumentError("--seed must be >= 0, --episodes, --pairs and --cycles >= 1")
    for option, value, most in (
        ("--episodes", args.episodes, MAX_EPISODES),
        ("--pairs", args.pairs, MAX_PAIRS),
        ("--cycles", args.cycles, MAX_CYCLES),
    ):
        if value > most:
            raise ArgumentError(f"{option}: {value} is more than the maximum of {most:,}")
    out = Path(args.out)
    from qnav.robot.map_arrays import MapSet

    try:  # a bad or unusable --map fails before anything is written
        MapSet.build([load_map(args.map)])
    except ArgumentError as exc:
        raise ArgumentError(f"--map: {exc}") from None
    with prepare_out_dir(out, args.force):
        return _run_demo(args, out)


def _run_demo(args: argparse.Namespace, out: Path) -> int:
    from qnav.cli.notes import wrote
    from qnav.progress import meter_for
    from qnav.report.demo import format_report, run_demo

    # A line as each stage starts and a bar (a terminal) or status lines (a pipe) within it;
    # -q and --json: none (stdout is then the JSON alone, stderr quiet).
    meter = meter_for(enabled=not (args.log_quiet or args.json), prefix="demo: ")
    result = run_demo(out, args.map, args.seed, args.episodes, args.pairs, args.cycles, meter)
    for path in result.files.values():
        wrote(args, path)
    if args.json:
        print(json_text(result.metrics()))
        return 0
    print(format_report(result))
    return 0  # a planner that failed is a finding, shown in the tables, not an error of the demo
