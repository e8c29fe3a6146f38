"""``qnav evaluate``: every planner on every start/goal pair of a map, against A*."""

from __future__ import annotations

import argparse
import json

from qnav.cli.args import (
    add_map_options,
    add_seed_option,
    add_spacing_option,
    bounded_int,
    file_name,
    load_map_arg,
    load_model_arg,
    spacing_arg,
)
from qnav.cli.notes import note
from qnav.errors import ArgumentError
from qnav.evaluate.compare import MAX_PAIRS
from qnav.planners.registry import MODEL_HINT, model_lacks, planner_names
from qnav.world.movingai import MAX_SCEN_LINES

#: The planners ``evaluate`` runs unless told: the learned ones, global-local (when the model
#: has its network), their floor ``rule`` and the yardstick ``astar``.
DEFAULT_PLANNERS = ("hybrid", "qlearning", "ann", "global-local", "rule", "astar")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "evaluate", help="all planners on many start/goal pairs: success, length ratio to A*, ..."
    )
    p.add_argument(
        "--model",
        type=file_name,
        metavar="MODEL",
        help="trained model (.npz); needed unless every planner needs none (rule, astar, dijkstra)",
    )
    add_map_options(p, required=False)
    src = p.add_mutually_exclusive_group()
    src.add_argument(
        "--scen",
        type=file_name,
        metavar="FILE.scen",
        help="take the pairs from a MovingAI scenario file, or builtin:NAME for a built-in map's own "
        "(which is then the default --map)",
    )
    src.add_argument(
        "--pairs",
        type=bounded_int(1, MAX_PAIRS),
        default=100,
        metavar="N",
        help=f"N random joined pairs, 1..{MAX_PAIRS} (default 100)",
    )
    p.add_argument(
        "--limit",
        type=bounded_int(1, MAX_SCEN_LINES),
        metavar="N",
        help="with --scen: only the first N lines",
    )
    p.add_argument(
        "--planners",
        nargs="+",
        choices=planner_names(static=True),
        metavar="PLANNER",
        help=f"any of {', '.join(planner_names(static=True))} (default: {', '.join(DEFAULT_PLANNERS)}; "
        "global-local only when the model has a network trained on its table, which it needs)",
    )
    add_spacing_option(p)
    add_seed_option(p, "seed of the pairs and start headings (default 0)")
    p.add_argument("--json", action="store_true", help="print JSON keyed by planner")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from qnav.evaluate.compare import evaluate, format_table, random_pairs
    from qnav.learn.model import check_model_fits
    from qnav.planners.registry import make_planner, planner_spec
    from qnav.world.builtin import scen_source
    from qnav.world.movingai import check_scen_fits, read_scen

    spacing = spacing_arg(args)
    if args.limit is not None and args.scen is None:
        raise ArgumentError("--limit: applies only with --scen (it counts the scenario's lines)")
    given = args.planners
    if given is not None:
        repeated = sorted({name for name in given if given.count(name) > 1})
        if repeated:
            raise ArgumentError(f"--planners: {', '.join(repeated)} given more than once")
    names = list(given or DEFAULT_PLANNERS)
    needing = [n for n in names if planner_spec(n).needs_model]
    if needing and args.model is None:
        raise ArgumentError(f"--model: the planners {', '.join(needing)} need a trained model: {MODEL_HINT}")
    model = load_model_arg(args.model)
    if given is None and model is not None:
        # The default list runs what the model can serve and says what it skipped (a planner
        # asked for by --planners is refused instead, naming what the model lacks).
        lacking = {n: model_lacks(n, model) for n in names}
        skipped = [n for n, why in lacking.items() if why is not None]
        for why in dict.fromkeys(lacking[n] for n in skipped):
            these = [n for n in skipped if lacking[n] == why]
            note(args, f"skipped {', '.join(these)}: the model {args.model} has {why}")
        names = [n for n in names if n not in skipped]
    scen, brought = scen_source(args.scen) if args.scen is not None else (None, None)
    if args.map is None and brought is None:
        raise ArgumentError("--map: required (or --scen builtin:NAME, which brings its map)")
    grid = load_map_arg(args, args.map or brought)
    if model is not None:
        check_model_fits(model, grid)
    if scen is not None:
        lines = read_scen(scen)
        if args.limit is not None:
            lines = lines[: args.limit]
        check_scen_fits(lines, grid, str(scen))
        headings = np.random.default_rng(args.seed).integers(8, size=len(lines))
        pairs = [(s.start, s.goal, int(h)) for s, h in zip(lines, headings, strict=True)]
    else:
        cc = model.config.learning.corner_cutting if model is not None else False
        pairs = random_pairs(grid, args.pairs, args.seed, cc)
    planners = [make_planner(name, model, spacing=spacing, model_file=args.model) for name in names]
    from qnav.progress import meter_for

    meter = meter_for(enabled=not (args.log_quiet or args.json), prefix="evaluate: ")
    with meter.stage(f"{len(pairs)} pairs x {len(planners)} planners", len(pairs), "pairs") as stage:
        result = evaluate(grid, planners, pairs, progress=stage.update)
    if args.json:
        print(json.dumps(result.to_dict()))
    else:
        print(format_table(result))
    return 0
