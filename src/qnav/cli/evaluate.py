"""``qnav evaluate``: every planner on every start/goal pair of a map, against A*."""

from __future__ import annotations

import argparse

from qnav.cli.args import (
    add_known_options,
    add_map_options,
    add_obstacle_options,
    add_seed_option,
    add_spacing_option,
    bounded_int,
    file_name,
    known_args,
    load_map_arg,
    load_model_arg,
    moving_settings_arg,
    obstacle_args,
    planner_options_arg,
    spacing_arg,
)
from qnav.cli.notes import note
from qnav.errors import ArgumentError
from qnav.evaluate.compare import MAX_PAIRS
from qnav.fileio.jsontext import json_text
from qnav.planners.registry import MODEL_HINT, PLANNERS, model_lacks
from qnav.world.movingai import MAX_SCEN_LINES

#: The planners ``evaluate`` runs unless told: the learned ones, global-local (when the model
#: has its network), their floor ``rule`` and the yardstick ``astar``.
DEFAULT_PLANNERS = ("hybrid", "qlearning", "ann", "global-local", "rule", "astar")
#: Added to them with ``--known sensed``: the classical planners for unknown terrain.
SENSED_PLANNERS = ("dstar-lite", "astar-replan")
#: The planners ``evaluate --obstacles`` runs unless told: every one that can.
MOVING_PLANNERS = tuple(n for n, s in PLANNERS.items() if s.dynamic)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("evaluate")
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
        choices=tuple(PLANNERS),
        metavar="PLANNER",
        help=f"any of {', '.join(PLANNERS)} (default: {', '.join(DEFAULT_PLANNERS)}; "
        "global-local only when the model has a network trained on its table, which it needs; "
        f"with --known sensed also {', '.join(SENSED_PLANNERS)}; with --obstacles "
        f"{', '.join(MOVING_PLANNERS)}; a default planner that cannot run so is skipped, saying so)",
    )
    add_spacing_option(p)
    add_known_options(p)
    add_obstacle_options(p)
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
    known, sense_radius = known_args(args)
    obstacles = obstacle_args(args)
    if args.limit is not None and args.scen is None:
        raise ArgumentError("--limit: applies only with --scen (it counts the scenario's lines)")
    given = args.planners
    if given is not None:
        repeated = sorted({name for name in given if given.count(name) > 1})
        if repeated:
            raise ArgumentError(f"--planners: {', '.join(repeated)} given more than once")
    names = _runnable(args, given, known, sense_radius, obstacles is not None)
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
    settings = (planner_options_arg if obstacles is None else moving_settings_arg)(args, names)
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
    from qnav.progress import meter_for

    meter = meter_for(enabled=not (args.log_quiet or args.json), prefix="evaluate: ")
    sensing = {"known": known, "sense_radius": sense_radius if known == "sensed" else None}
    if obstacles is not None:
        from qnav.evaluate.moving import evaluate_dynamic, format_dynamic

        with meter.stage(f"{len(pairs)} runs x {len(names)} planners", len(pairs), "runs") as stage:
            moving = evaluate_dynamic(
                grid,
                names,
                pairs,
                obstacles,
                model=model,
                seed=args.seed,
                progress=stage.update,
                known=known,
                settings=settings,
            )
        if args.json:
            summary = moving.summary()
            out = {
                "map": grid.name,
                "pairs": len(pairs),
                **sensing,
                "obstacles": obstacles.to_dict(),
                "impossible_pairs": moving.impossible,
            }
            print(json_text({**out, "planners": summary}))
        else:
            print(format_dynamic(moving))
        return 0
    options = {"spacing": spacing, "model_file": args.model, "known": known, "sense_radius": sense_radius}
    planners = [make_planner(name, model, **options, settings=settings.get(name)) for name in names]
    with meter.stage(f"{len(pairs)} pairs x {len(planners)} planners", len(pairs), "pairs") as stage:
        result = evaluate(grid, planners, pairs, progress=stage.update)
    # astar is the yardstick: planned on the true map whatever --known says
    yardstick = [n for n in names if known not in planner_spec(n).known]
    if args.json:
        print(json_text({**result.to_dict(), **sensing, "yardstick": yardstick}))
    else:
        print(format_table(result))
        if known == "sensed":
            print(
                f"known sensed ({2 * sense_radius + 1}x{2 * sense_radius + 1} window); lengths are "
                "against the true map's A* optimum"
                + (f"; {', '.join(yardstick)}: the yardstick, planned on the true map" if yardstick else "")
            )
    return 0


def _runnable(
    args: argparse.Namespace, given: list[str] | None, known: str, sense_radius: int, moving: bool
) -> list[str]:
    """The planners to run: those ``given`` (one that cannot run with these settings is refused,
    naming why), else the defaults of the mode, leaving out, with a note on stderr, those that
    cannot run so."""
    from qnav.planners.registry import unsupported

    if given is not None:
        for name in given:
            refused = unsupported(name, known, sense_radius, moving)
            if refused:
                raise ArgumentError(f"--planners: {refused}")
        return list(given)
    if moving:
        names = list(MOVING_PLANNERS)
    else:
        names = list(DEFAULT_PLANNERS) + (list(SENSED_PLANNERS) if known == "sensed" else [])
    out = []
    for name in names:
        refused = unsupported(name, known, sense_radius, moving)
        if refused:
            note(args, f"skipping {name}: {refused}")
        else:
            out.append(name)
    return out
