"""``qnav bench scaling``: training rate, episodes to converge, plan time and memory against the
map side, with fitted growth exponents and a log-log figure."""

from __future__ import annotations

import argparse
import math
import sys

from qnav.cli.args import check_force
from qnav.cli.notes import wrote
from qnav.errors import ArgumentError
from qnav.fileio.jsontext import json_text


def define(parser: argparse.ArgumentParser) -> None:
    """The options of ``qnav bench scaling``."""
    from qnav.bench.scaling_sides import DEFAULT_SIDES

    s = parser
    s.add_argument(
        "--sides",
        nargs="+",
        type=int,
        default=list(DEFAULT_SIDES),
        metavar="N",
        help=f"square map sides (default {' '.join(map(str, DEFAULT_SIDES))})",
    )
    s.add_argument(
        "--steps", type=int, default=1_000_000, help="training-rate steps per side (default 1,000,000)"
    )
    s.add_argument(
        "--episodes", type=int, default=20_000, help="episode cap of the convergence runs (default 20,000)"
    )
    s.add_argument(
        "--pairs", type=int, default=20, help="random start/goal pairs timed per side (default 20)"
    )
    s.add_argument("--seed", type=int, default=0, help="seed of the maps, pairs and training (default 0)")
    s.add_argument("--out", default="scaling.png", metavar="PNG", help="figure (default scaling.png)")
    s.add_argument("--force", action="store_true", help="overwrite --out if it exists")
    s.add_argument("--json", action="store_true", help="print JSON")
    s.set_defaults(run=run_scaling)


def _check(args: argparse.Namespace) -> list[int]:
    from qnav.bench.scaling_sides import check_sides

    sides = check_sides(args.sides)
    if args.steps < 1000:
        raise ArgumentError(f"--steps: {args.steps} must be at least 1000")
    for option, value in (("--episodes", args.episodes), ("--pairs", args.pairs)):
        if value < 1:
            raise ArgumentError(f"{option}: {value} must be at least 1")
    if args.seed < 0:
        raise ArgumentError(f"--seed: {args.seed} must be >= 0")
    check_force(args.out, args.force, "--out")
    return sides


def _num(value: float, fmt: str) -> str:
    return "-" if not math.isfinite(value) else format(value, fmt)


def run_scaling(args: argparse.Namespace) -> int:
    """Check and claim ``--out`` (locked against a second writer), then measure."""
    from qnav.fileio.writing import claim_outputs

    sides = _check(args)
    with claim_outputs([("--out", args.out)], args.force):
        return _measure(args, sides)


def _measure(args: argparse.Namespace, sides: list[int]) -> int:
    from qnav.bench.scaling import PLANNERS, bench_scaling
    from qnav.plot.scaling import save_scaling

    result = bench_scaling(
        sides,
        args.steps,
        args.episodes,
        args.pairs,
        args.seed,
        progress=None if args.json else lambda n: print(f"  measuring {n} ...", file=sys.stderr),
    )
    path = save_scaling(result, args.out, force=args.force)
    wrote(args, path)
    if args.json:
        print(json_text({**result.to_dict(), "out": str(path)}, indent=2))
        return 0
    plan_heads = " ".join(f"{name + ' ms':>12}" for name in PLANNERS)
    head = f"{'side':>5} {'cells':>8} {'steps/s':>12} {'episodes':>16} {'A* len':>7} {'states':>8}"
    print(f"{head} {plan_heads} {'peak MiB':>9}")
    for s in result.sizes:
        episodes = f"{s.episodes:,} ({'converged' if s.converged else 'capped'})"
        plans = " ".join(
            f"{_num(p.seconds_per_plan * 1000, '.3f') + f' {p.success_rate:>4.0%}':>12}"
            if p.planner != "astar"
            else f"{_num(p.seconds_per_plan * 1000, '.3f'):>12}"
            for p in s.plans
        )
        print(
            f"{s.side:>5} {s.cells:>8,} {_num(s.steps_per_second, ',.0f'):>12} {episodes:>16} "
            f"{s.converge_distance:>7.1f} {s.states:>8,} {plans} {s.peak_mb:>9.1f}"
        )
    print(
        "(A* len: the distance of the one start/goal the convergence run learned.\n"
        " learned planners: ms per plan, then success rate; failures count in the time)"
    )
    print()
    print(f"{'growth exponent':26} {'vs side':>8} {'R²':>5} {'vs cells':>9}  note")
    for quantity in dict.fromkeys(f.quantity for f in result.fits):
        by_side, by_cells = result.fit(quantity, "side"), result.fit(quantity, "cells")
        assert by_side is not None and by_cells is not None
        line = (
            f"{quantity:26} {_num(by_side.slope, '+.2f'):>8} {_num(by_side.r2, '.2f'):>5} "
            f"{_num(by_cells.slope, '+.2f'):>9}  {by_side.note}"
        )
        print(line.rstrip())
    print(f"whole run {result.seconds:.0f} s; figure: {path}")
    return 0
