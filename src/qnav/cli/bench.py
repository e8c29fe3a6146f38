"""``qnav bench ...``: speed benchmarks, printed as ratios against peers run alongside."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Sequence
from dataclasses import asdict
from pathlib import Path

from qnav.bench.suite_names import SHIPPED
from qnav.cli import bench_rl, bench_scaling
from qnav.cli.notes import wrote
from qnav.errors import ArgumentError
from qnav.fileio.jsontext import json_text


def register(sub: argparse._SubParsersAction) -> None:
    """``qnav bench`` and its benches. Only the bench the command line names is defined in full
    (a bench's defaults import the bench, and with it numba, scipy or torch); the others are a
    name and a line, enough for ``qnav bench --help`` and for argparse to route. Without a
    command line to read (``words`` absent: the full parser), every bench is defined."""
    p = sub.add_parser("bench")
    bsub = p.add_subparsers(dest="bench", metavar="BENCH", required=True)
    words = getattr(sub, "words", None)
    chosen = set(BENCHES) if words is None else {_bench_of(words)}
    for name, (help_line, define) in BENCHES.items():
        if name in chosen:
            define(bsub.add_parser(name, help=help_line))
        else:
            bsub.add_parser(name, help=help_line, add_help=False)


def _bench_of(words: Sequence[str]) -> str | None:
    """The bench ``words`` name: the first word after ``bench`` that is not an option."""
    after = list(words)[list(words).index("bench") + 1 :] if "bench" in words else []
    return next((w for w in after if not w.startswith("-")), None)


def _define_astar(a: argparse.ArgumentParser) -> None:
    a.add_argument("--maps", nargs="+", metavar="NAME", help="built-in maps with .scen files (default: all)")
    a.add_argument("--queries", type=int, default=200, help="last N lines of each .scen (default 200)")
    a.add_argument("--rounds", type=int, default=3, help="timed rounds; the best counts (default 3)")
    a.add_argument("--json", action="store_true", help="print JSON")
    a.set_defaults(run=run_astar)


def _define_suite(su: argparse.ArgumentParser) -> None:
    su.add_argument(
        "--suite",
        required=True,
        metavar="NAME|FILE",
        help=f"a shipped suite ({', '.join(SHIPPED)}) or a suite .toml file",
    )
    su.add_argument("--out", metavar="DIR", help="results folder (default bench-NAME); a re-run resumes it")
    su.add_argument(
        "--backend",
        choices=("local", "serial", "ray"),
        default="local",
        help="local: a process pool (default); serial: in this process; ray: a Ray cluster",
    )
    su.add_argument(
        "--workers", type=int, help="processes (local) or CPUs of a local Ray (default: all cores)"
    )
    su.add_argument("--address", help="with --backend ray: the cluster, e.g. ray://head:10001 or auto")
    su.add_argument("--json", action="store_true", help="print the summary as JSON")
    _add_force(su)
    su.set_defaults(run=run_suite_cmd)


def _define_reproduce(rp: argparse.ArgumentParser) -> None:
    rp.add_argument("--out", default="reproduction", metavar="DIR", help="folder (default reproduction)")
    _add_force(rp)
    rp.set_defaults(run=run_reproduce_cmd)


def _add_force(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--force",
        action="store_true",
        help="take over a results folder another suite (or other settings) made",
    )


def _define_train(t: argparse.ArgumentParser) -> None:
    t.add_argument("--steps", type=int, default=5_000_000, help="training steps per map (default 5,000,000)")
    t.add_argument("--env-steps", type=int, default=20_000, help="steps for the Python environments")
    t.add_argument("--small", default="builtin:paper-20x20", help="small map (default builtin:paper-20x20)")
    t.add_argument("--large", default="builtin:maze512-32-9", help="large map (default builtin:maze512-32-9)")
    t.add_argument(
        "--rounds", type=int, default=3, help="interleaved timed rounds; the best counts (default 3)"
    )
    t.add_argument("--json", action="store_true", help="print JSON")
    t.set_defaults(run=run_train)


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
        print(json_text([asdict(r) for r in results], indent=2))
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


def run_train(args: argparse.Namespace) -> int:
    from qnav.bench.train import bench_train, process_peak_mb

    if args.steps < 1000 or args.env_steps < 100 or args.rounds < 1:
        raise ArgumentError("--steps must be at least 1000, --env-steps at least 100 and --rounds at least 1")
    rates = bench_train(
        args.small,
        args.large,
        args.steps,
        args.env_steps,
        args.rounds,
        progress=None if args.json else lambda n: print(f"  {n} ...", file=sys.stderr),
    )
    peer = rates[0]
    if args.json:
        rows = [None if r is None else {**asdict(r), "steps_per_second": r.steps_per_second} for r in rates]
        print(json_text({"rates": rows, "process_peak_mb": process_peak_mb()}, indent=2))
        return 0
    print(f"{'loop':44} {'steps':>10} {'steps/s':>13} {'x MiniGrid':>10} {'peak MiB':>9}  note")
    for r in rates:
        if r is None:
            print(
                f"{'MiniGrid-Empty-16x16-v0':44} {'-':>10} {'-':>13} {'-':>10} {'-':>9}  "
                "not installed: pip install 'qnav[bench]'"
            )
            continue
        ratio = "" if peer is None else f"{r.steps_per_second / peer.steps_per_second:,.0f}x"
        print(
            f"{r.name:44} {r.steps:>10,} {r.steps_per_second:>13,.0f} {ratio:>10} {r.peak_mb:>9.1f}  {r.note}"
        )
    print(f"process peak resident memory: {process_peak_mb():.0f} MiB")
    return 0


def check_results_out(out: Path) -> None:
    """Refuse, before any work, a ``--out`` that is a file, lies under a file, cannot be written,
    or holds files that are not a suite run."""
    from qnav.fileio.writing import check_parent, folder_entries

    if out.exists() and not out.is_dir():
        raise ArgumentError(f"--out: {out} exists and is not a folder")
    if not out.exists():
        check_parent(out, "--out")
        return
    if folder_entries(out) and not (out / "jobs").is_dir():
        raise ArgumentError(f"--out: {out} holds files that are not a suite run; pick another folder")


def run_suite_cmd(args: argparse.Namespace) -> int:
    from qnav.bench.stats import format_summary
    from qnav.bench.suite import load_suite, run_suite
    from qnav.progress import meter_for
    from qnav.report.suite import draw_suite_figures, write_report

    suite = load_suite(args.suite)
    out = Path(args.out or f"bench-{suite.name}")
    check_results_out(out)
    if args.workers is not None and args.workers < 1:
        raise ArgumentError(f"--workers: {args.workers} must be at least 1")
    if args.address and args.backend != "ray":
        raise ArgumentError("--address needs --backend ray")
    run = run_suite(
        suite,
        out,
        backend=args.backend,
        workers=args.workers,
        address=args.address,
        force=args.force,
        meter=meter_for(enabled=not (args.log_quiet or args.json), prefix="bench: "),
    )
    figures = draw_suite_figures(run, out)
    figures += write_report(suite, out)
    for path in (out / "results.csv", out / "summary.json", *figures):
        wrote(args, path)
    summary = json.loads((out / "summary.json").read_text())
    if args.json:
        print(json_text({**summary, "ran": run.ran, "skipped": run.skipped, "failed": run.failed}))
    else:
        print(format_summary(summary))
        print(
            f"\n{len(run.ran)} jobs run, {len(run.skipped)} already finished, {len(run.failed)} failed; "
            f"results in {out}/ (results.csv, summary.json, {', '.join(p.name for p in figures)})"
        )
    return 1 if run.failed else 0


def run_reproduce_cmd(args: argparse.Namespace) -> int:
    from qnav.report.reproduce import run_reproduce

    out = Path(args.out)
    check_results_out(out)
    found, path = run_reproduce(out, lambda key: print(f"  job {key}", file=sys.stderr), force=args.force)
    width = max(len(c.claim) for c in found)
    for c in found:
        print(f"{c.claim:{width}}  paper {c.paper:8}  qnav {c.qnav}  -> {c.reached}")
    wrote(args, path)
    return 0


def _define_plan(pl: argparse.ArgumentParser) -> None:
    from qnav.cli.args import add_map_options, add_seed_option, bounded_int, file_name

    pl.add_argument("--model", required=True, type=file_name, metavar="MODEL", help="trained model (.npz)")
    add_map_options(pl, required=False)
    pl.add_argument(
        "--pairs", type=bounded_int(1, 10_000), default=50, metavar="N", help="timed pairs (default 50)"
    )
    pl.add_argument(
        "--rounds",
        type=bounded_int(1, 100),
        default=3,
        metavar="R",
        help="rounds per pair; each pair's fastest counts (default 3)",
    )
    add_seed_option(pl, "seed of the default map and of the pairs (default 0)")
    pl.add_argument("--json", action="store_true", help="print JSON")
    pl.epilog = "default map: a 256x256 random field of density 0.2 (one component) from --seed"
    pl.set_defaults(run=run_plan_bench)


def run_plan_bench(args: argparse.Namespace) -> int:
    from qnav.bench.plan import DEFAULT_DENSITY, DEFAULT_SIDE, bench_plan, far_pairs, format_plan_bench
    from qnav.cli.args import load_map_arg, load_model_arg
    from qnav.learn.model import check_model_fits
    from qnav.world.generators.random_field import random_field

    model = load_model_arg(args.model)
    assert model is not None  # --model is required
    if args.map is None:
        side, density = DEFAULT_SIDE, DEFAULT_DENSITY
        grid = random_field(side, side, density, seed=args.seed, single_component=True)
    else:
        grid = load_map_arg(args)
    check_model_fits(model, grid)
    pairs = far_pairs(grid, args.pairs, args.seed, model.config.learning.corner_cutting)
    from qnav.progress import meter_for

    meter = meter_for(enabled=not (args.log_quiet or args.json), prefix="bench: ")
    with meter.stage(f"plan timing on {grid.name}", len(pairs), "pairs") as stage:
        result = bench_plan(grid, model, pairs, progress=stage.update, seed=args.seed, rounds=args.rounds)
    if args.json:
        print(json_text(result.to_dict(), indent=2))
    else:
        print(file=sys.stderr)
        print(format_plan_bench(result))
    return 0


def _define_dstar(d: argparse.ArgumentParser) -> None:
    from qnav.bench.dstar import DEFAULT_MAPS
    from qnav.cli.args import add_seed_option, bounded_int
    from qnav.robot.known_modes import MAX_SENSE_RADIUS, WINDOW_RADIUS

    d.add_argument(
        "--maps", nargs="+", metavar="NAME", help=f"built-in maps (default: {', '.join(DEFAULT_MAPS)})"
    )
    d.add_argument(
        "--pairs", type=bounded_int(1, 10_000), default=20, metavar="N", help="pairs per map (default 20)"
    )
    d.add_argument(
        "--rounds",
        type=bounded_int(1, 100),
        default=3,
        metavar="R",
        help="rounds; each pair's fastest counts (default 3)",
    )
    d.add_argument(
        "--sense-radius",
        type=bounded_int(1, MAX_SENSE_RADIUS),
        default=WINDOW_RADIUS,
        metavar="R",
        help=f"the window's radius (default {WINDOW_RADIUS}: 5x5)",
    )
    add_seed_option(d, "seed of the pairs (default 0)")
    d.add_argument("--json", action="store_true", help="print JSON")
    d.set_defaults(run=run_dstar_bench)


def run_dstar_bench(args: argparse.Namespace) -> int:
    from qnav.bench.dstar import DEFAULT_MAPS, bench_dstar, format_dstar, to_json
    from qnav.world.builtin import BUILTINS

    maps = [m.removeprefix("builtin:") for m in (args.maps or DEFAULT_MAPS)]
    unknown = [m for m in maps if m not in BUILTINS]
    if unknown:
        raise ArgumentError(
            f"--maps: {', '.join(unknown)} not among the built-in maps: {', '.join(BUILTINS)}"
        )
    results = bench_dstar(
        maps,
        args.pairs,
        args.seed,
        args.rounds,
        args.sense_radius,
        progress=None if args.json else lambda n: print(f"  timing {n} ...", file=sys.stderr),
    )
    print(json_text(to_json(results), indent=2) if args.json else format_dstar(results))
    return 0


def _define_startup(st: argparse.ArgumentParser) -> None:
    st.add_argument(
        "--rounds", type=int, default=5, help="interleaved rounds; each command's fastest counts (default 5)"
    )
    st.add_argument("--json", action="store_true", help="print JSON")
    st.set_defaults(run=run_startup)


def run_startup(args: argparse.Namespace) -> int:
    from qnav.bench.startup import PEER_TEXT, bench_startup

    if args.rounds < 1:
        raise ArgumentError(f"--rounds: {args.rounds} must be at least 1")
    progress = None if args.json else lambda r: print(f"  round {r}/{args.rounds}", file=sys.stderr)
    peer, times = bench_startup(rounds=args.rounds, progress=progress)
    if args.json:
        rows = [asdict(t) for t in times]
        print(json_text({"peer": PEER_TEXT, "peer_seconds": peer, "commands": rows}, indent=2))
        return 0
    print(f"{'command':28} {'seconds':>8} {'x import numpy':>15}")
    print(f"{PEER_TEXT:28} {peer:>8.3f} {'1.00x':>15}")
    for t in times:
        print(f"{t.command:28} {t.seconds:>8.3f} {t.ratio:>14.2f}x")
    return 0


#: Every bench: its line in ``qnav bench --help`` and what defines its options, in that order.
BENCHES: dict[str, tuple[str, Callable[[argparse.ArgumentParser], None]]] = {
    "astar": ("A* against pyastar2d and scipy's Dijkstra on .scen queries", _define_astar),
    "suite": ("a benchmark suite: maps x regimes x planners x seeds, resumable", _define_suite),
    "reproduce": ("run the paper suite and write REPRODUCTION.md: claims vs measured", _define_reproduce),
    "train": ("training steps per second against MiniGrid's random stepping", _define_train),
    "scaling": ("training and planning figures against map size, 16 to 512 a side", bench_scaling.define),
    "plan": (
        "per-plan time of astar, hybrid, global-local and rule as ratios to A*'s, same run",
        _define_plan,
    ),
    "dstar": (
        "sensed drives: dstar-lite against A* from scratch and python-motion-planning's D* Lite",
        _define_dstar,
    ),
    "rl": ("qnav's learner against SB3 PPO, DQN and MaskablePPO on unseen random fields", bench_rl.define),
    "startup": ("how fast commands answer, as ratios to python -c 'import numpy'", _define_startup),
}
