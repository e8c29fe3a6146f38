"""``qnav plan``: plan one start/goal query with any planner."""

from __future__ import annotations

import argparse
import math
from typing import TYPE_CHECKING, Any

from qnav.cli.args import (
    MAX_SEED,
    add_endpoint_options,
    add_known_options,
    add_map_options,
    add_obstacle_options,
    add_spacing_option,
    bounded_int,
    check_force,
    endpoints,
    file_name,
    known_args,
    load_map_arg,
    load_model_arg,
    moving_settings_arg,
    obstacle_args,
    parse_heading,
    planner_options_arg,
    spacing_arg,
)
from qnav.cli.notes import note, wrote
from qnav.errors import ArgumentError
from qnav.fileio.jsontext import json_text
from qnav.planners.registry import PLANNERS
from qnav.planners.result import PlanResult
from qnav.robot.headings import Heading
from qnav.world.grid import Cell, Grid

if TYPE_CHECKING:
    from collections.abc import Mapping

    from qnav.learn.model import Model
    from qnav.world.obstacle_schedule import ObstacleSchedule, ObstacleSpec


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("plan")
    p.add_argument(
        "--planner",
        choices=tuple(PLANNERS),
        default="astar",
        help="planner (default: astar; astar-once only with --obstacles)",
    )
    p.add_argument(
        "--model",
        type=file_name,
        metavar="MODEL",
        help="trained model (.npz) for hybrid, qlearning, ann and global-local",
    )
    add_map_options(p)
    add_endpoint_options(p, required=False)
    facing = p.add_mutually_exclusive_group()
    facing.add_argument("--heading", help="start heading, 0-7 or e/ne/n/... (default e)")
    facing.add_argument(
        "--yaw",
        type=_yaw,
        metavar="RADIANS",
        help="start yaw in the map frame (counter-clockwise from its x axis), rounded to the "
        "nearest of the 8 headings; on maps without a frame, from +x (east) as drawn",
    )
    p.add_argument("--connectivity", type=int, choices=(4, 8), default=8, help="A*: 4 or 8 (default) moves")
    p.add_argument(
        "--corner-cutting",
        action="store_true",
        help="A*: allow diagonal steps past a blocked side cell (off: the MovingAI rule)",
    )
    add_spacing_option(p)
    add_known_options(p)
    add_obstacle_options(p)
    p.add_argument(
        "--seed",
        type=bounded_int(0, MAX_SEED),
        metavar="N",
        help="with --obstacles: the seed of their schedule (default 0; pair 0 of qnav evaluate --seed N)",
    )
    p.add_argument(
        "--json",
        action="store_true",
        help="print one JSON object; on maps with a resolution length_m and path_world give the "
        "length and the path cells' centres in metres in the map frame (null on other maps)",
    )
    p.add_argument(
        "--plot",
        metavar="PNG",
        help="also draw the path to this picture (global-local: with its A* route, waypoints and replans)",
    )
    p.add_argument(
        "--compare",
        nargs="+",
        choices=tuple(PLANNERS),
        metavar="PLANNER",
        help="with --plot: also run these planners on the same query and draw every run side by "
        "side (with --known sensed: the cells each had sensed shaded in its colour)",
    )
    p.add_argument(
        "--export",
        metavar="FILE",
        help="write the path for a robot: .csv, .json or .yaml (nav_msgs/Path); metres and "
        "radians in the map frame for ROS maps, cells otherwise; or the whole run as a ROS 2 bag "
        ".mcap (/map, /plan, /robot/pose, and /obstacles with --obstacles; docs/ros.md), at 1 m a "
        "cell on maps without a resolution",
    )
    p.add_argument("--force", action="store_true", help="overwrite --plot / --export if they exist")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from qnav.learn.model import check_model_fits
    from qnav.planners.global_local import GlobalLocalResult
    from qnav.planners.registry import planner_spec, unsupported

    heading = parse_heading(args.heading or "e")
    spacing = spacing_arg(args)
    known, sense_radius = known_args(args)
    obstacles = obstacle_args(args)
    read = planner_options_arg if obstacles is None else moving_settings_arg
    settings = read(args, [args.planner]).get(args.planner)
    if args.seed is not None and obstacles is None:
        raise ArgumentError("--seed: applies only with --obstacles N (it seeds their schedule)")
    refused = unsupported(args.planner, known, sense_radius, moving=obstacles is not None)
    if refused:
        raise ArgumentError(f"--planner: {refused}")
    _check_compare(args, known, sense_radius, obstacles is not None)
    grid = load_map_arg(args)
    check_force(args.plot, args.force, "--plot")
    if args.export:
        from qnav.planners.export import FORMATS, NAMES

        suffix = "." + args.export.rsplit(".", 1)[-1].lower() if "." in args.export else ""
        if suffix not in FORMATS:
            raise ArgumentError(f"--export: {args.export}: give a name ending in {NAMES}")
        check_force(args.export, args.force, "--export", suffix=suffix)
    start, goal = endpoints(args, grid)
    if args.yaw is not None:
        heading = grid.nearest_heading(args.yaw)
    if start is None or goal is None:
        raise ArgumentError(f"--start and --goal are required: the map {grid.name} stores none")
    model = load_model_arg(args.model)
    if model is not None:
        check_model_fits(model, grid)
    schedule = None
    if obstacles is not None:
        schedule, result, blocker = _moving_run(
            args, grid, start, goal, heading, model, obstacles, known, settings
        )
        yardstick = False
    else:
        planner = _make(args, args.planner, model, known, sense_radius, spacing, settings)
        # The yardstick (astar) plans on the true map whatever --known says, and says so.
        yardstick = known not in planner_spec(args.planner).known
        result = _plan(planner, grid, start, goal, heading)
    used = "full" if yardstick else known
    if args.compare:
        _plot_compared(args, grid, start, goal, heading, model, result, known, sense_radius, spacing)
    elif args.plot and isinstance(result, GlobalLocalResult):
        from qnav.plot.figure import save_figure
        from qnav.plot.global_local import plot_global_local

        wrote(args, save_figure(plot_global_local(grid, result, start, goal), args.plot, force=args.force))
    elif args.plot:
        from qnav.plot.figure import save_figure
        from qnav.plot.map_drawing import plot_map

        verdict = (
            f"length {_length(result.length, grid, digits=2)}"
            if result.success
            else f"FAILED ({result.reason.split(':')[0]})"
        )
        figure = plot_map(
            grid,
            start=start,
            goal=goal,
            paths={args.planner: result.path},
            title=f"{args.planner} on {grid.name}: {verdict}",
        )
        wrote(args, save_figure(figure, args.plot, force=args.force))
    if args.export and not result.success:
        note(args, f"{args.export}: not written: the plan failed, there is no path to export")
    if args.export and result.success:
        from qnav.planners.export import export_path

        written = export_path(
            result, grid, args.export, start_heading=heading, force=args.force, schedule=schedule
        )
        wrote(args, written)
        if args.export.lower().endswith(".mcap") and grid.resolution is None:
            note(
                args,
                f"{args.export}: the map {grid.name} has no resolution; the bag is "
                "written at 1 m a cell, lower-left corner at (0, 0)",
            )
    if args.json:
        out = {
            "map": grid.name,
            "start": list(start),
            "goal": list(goal),
            "heading": heading,
            "yaw": args.yaw,
            "heading_yaw": grid.heading_yaw(heading),
            "known": used,
            "sense_radius": sense_radius if used == "sensed" else None,
            "yardstick": yardstick,
            **(
                {}
                if obstacles is None
                else {"obstacles": obstacles.to_dict(), "seed": args.seed or 0, "impossible": blocker}
            ),
            **result.to_dict(),
            **world_keys(result, grid),
        }
        print(json_text(out))
    elif result.moving:
        print(_moving_line(args.planner, grid, start, goal, result, blocker))
    elif result.success:
        print(
            f"{args.planner} on {grid.name}: {start} -> {goal}{_facing(args.yaw, heading, grid)}: "
            f"length {_length(result.length, grid)}, "
            f"{len(result.path)} cells, {result.steps} steps, {result.turns} turns, "
            f"{result.collisions} collisions, {result.expansions} expansions, {result.seconds * 1000:.2f} ms"
            + _decided(result)
            + _global_counts(result)
            + _sensed_counts(result)
            + (f"; the yardstick: planned on the true map, not --known {known}" if yardstick else "")
        )
    else:
        print(
            f"{args.planner} on {grid.name}: {start} -> {goal}{_facing(args.yaw, heading, grid)}: "
            f"FAILED: {result.reason}" + _decided(result) + _global_counts(result) + _sensed_counts(result)
        )
    return 0 if result.success else 1


def _make(
    args: argparse.Namespace,
    name: str,
    model: Model | None,
    known: str,
    sense_radius: int,
    spacing: int,
    settings: Mapping[str, Any] | None = None,
) -> Any:
    """Planner ``name`` under the command's connectivity, corner rule, model and knowledge."""
    from qnav.planners.registry import make_planner

    return make_planner(
        name,
        model,
        connectivity=args.connectivity,
        corner_cutting=args.corner_cutting,
        spacing=spacing,
        model_file=args.model,
        known=known,
        sense_radius=sense_radius,
        settings=settings,
    )


def _plan(planner: Any, grid: Grid, start: Cell, goal: Cell, heading: int) -> PlanResult:
    """``planner``'s plan, its ``seconds`` without compilation: the kernels are warmed on a small
    map first, and any compiling left inside the plan is taken off its time."""
    from qnav.compiling import compile_seconds
    from qnav.evaluate.timing import warm_up

    warm_up(planner)
    c0 = compile_seconds()
    result = planner.plan(grid, start, goal, heading)
    result.seconds = max(result.seconds - (compile_seconds() - c0), 0.0)
    return result


def _check_compare(args: argparse.Namespace, known: str, sense_radius: int, moving: bool) -> None:
    """Refuse a ``--compare`` that cannot be drawn: without ``--plot``, among obstacles, a
    planner named twice, or one that cannot run with these settings."""
    from qnav.planners.registry import unsupported

    if not args.compare:
        return
    if not args.plot:
        raise ArgumentError("--compare: applies only with --plot PNG (it draws the runs side by side)")
    if moving:
        raise ArgumentError("--compare: not with --obstacles (one run among moving obstacles is drawn)")
    names = [args.planner, *args.compare]
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise ArgumentError(f"--compare: {', '.join(repeated)} given more than once (with --planner)")
    for name in args.compare:
        refused = unsupported(name, known, sense_radius)
        if refused:
            raise ArgumentError(f"--compare: {refused}")


def _plot_compared(
    args: argparse.Namespace,
    grid: Grid,
    start: Cell,
    goal: Cell,
    heading: int,
    model: Model | None,
    result: PlanResult,
    known: str,
    sense_radius: int,
    spacing: int,
) -> None:
    """``--compare``: the other planners on the same query, every run drawn side by side."""
    from qnav.plot.figure import save_figure
    from qnav.plot.paths import plot_side_by_side
    from qnav.plot.sensed import plot_sensed_paths

    results = {args.planner: result}
    for name in args.compare:
        planner = _make(args, name, model, known, sense_radius, spacing)
        other = results[name] = _plan(planner, grid, start, goal, heading)
        verdict = f"length {_length(other.length, grid)}" if other.success else f"FAILED: {other.reason}"
        note(args, f"compared: {name} on {grid.name}: {start} -> {goal}: {verdict}" + _sensed_counts(other))
    if known == "sensed":
        fig = plot_sensed_paths(grid, results, start, goal, radius=sense_radius)
    else:
        fig = plot_side_by_side(grid, results, start, goal)
    wrote(args, save_figure(fig, args.plot, force=args.force))


def _moving_run(
    args: argparse.Namespace,
    grid: Grid,
    start: Cell,
    goal: Cell,
    heading: int,
    model: Model | None,
    obstacles: ObstacleSpec,
    known: str,
    settings: Mapping[str, Any] | None,
) -> tuple[ObstacleSchedule, PlanResult, int | None]:
    """``--obstacles``: the planner's run (with its ``settings``) among the schedule of the query
    (pair 0 of ``qnav evaluate --seed`` with the same obstacles), that schedule, and the obstacle
    that alone makes the query impossible for every robot (``None``: none is proven to)."""
    from qnav.evaluate.feasibility import blocking_obstacle
    from qnav.evaluate.moving import pair_schedule, run_dynamic
    from qnav.planners.registry import MODEL_HINT, planner_spec

    if args.connectivity != 8:
        raise ArgumentError("--connectivity 4: runs among moving obstacles move to all 8 neighbours")
    if planner_spec(args.planner).needs_model and model is None:
        raise ArgumentError(f"--model: planner {args.planner} needs a trained model: {MODEL_HINT}")
    schedule = pair_schedule(obstacles, grid, start, goal, args.seed or 0)
    cc = True if args.corner_cutting else None  # else the model's rule, else none
    result = run_dynamic(
        args.planner, schedule, heading, model=model, corner_cutting=cc, known=known, settings=settings
    )
    rule = bool(args.corner_cutting) or (model is not None and bool(model.config.learning.corner_cutting))
    return schedule, result, blocking_obstacle(schedule, corner_cutting=rule)


def _moving_line(
    name: str, grid: Grid, start: Cell, goal: Cell, result: PlanResult, blocker: int | None
) -> str:
    """The text line of a run among moving obstacles (``blocker``: the obstacle that makes the
    query impossible, if one is proven to)."""
    head = f"{name} on {grid.name} among moving obstacles: {start} -> {goal}: "
    counts = (
        f"{result.steps} steps, {result.turns} turns, {result.waits} waits, {result.replans} replans, "
        f"{result.collisions} collisions"
        + ("" if result.seen is None else f", saw {100 * result.seen:.1f}% of the free cells")
    )
    if not result.success:
        why = (
            ""
            if blocker is None
            else f"; no robot can: obstacle {blocker} alone blocks the only way for ever"
        )
        return head + f"FAILED: {result.reason}; {counts}{why}"
    ratio = result.length_ratio
    against = "" if ratio is None else f" ({ratio:.3f} x the static optimum {result.astar_length:.3f})"
    return head + f"length {_length(result.length, grid)}{against}, {counts}"


def _yaw(text: str) -> float:
    """An ``argparse`` type: a finite number of radians (NaN and infinities are refused)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of radians") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number of radians")
    return value


def world_keys(result: PlanResult, grid: Grid) -> dict[str, object]:
    """The JSON keys in the map's metric frame: ``length_m`` (the length in cells times the
    resolution, ``None`` on failure) and ``path_world`` (``[x, y]`` metres of each path cell's
    centre, :meth:`Grid.cell_to_world`). Both are ``None`` on a map without a resolution."""
    result.on_map(grid)
    if grid.resolution is None:
        return {"length_m": None, "path_world": None}
    return {"length_m": result.length_m, "path_world": [list(grid.cell_to_world(c)) for c in result.path]}


def _length(length: float, grid: Grid, digits: int = 6) -> str:
    """A length for text: in cells, or in metres and cells on a map with a resolution."""
    if grid.resolution is None:
        return f"{length:.{digits}f}"
    return f"{length * grid.resolution:.{digits}f} m ({length:.{digits}f} in cells)"


def _facing(yaw: float | None, heading: int, grid: Grid) -> str:
    """How ``--yaw`` was rounded, e.g. ``", yaw 0.70 rad -> heading northeast (0.785 rad)"``."""
    if yaw is None:
        return ""
    name = Heading(heading).name.lower()
    return f", yaw {yaw:.2f} rad -> heading {name} ({grid.heading_yaw(heading):.3f} rad)"


def _global_counts(result: PlanResult) -> str:
    """``global-local``'s replans and recoveries for the text line (success or not), else ""."""
    from qnav.planners.global_local import GlobalLocalResult

    if not isinstance(result, GlobalLocalResult):
        return ""
    return f"; {result.replans} replans, {result.recoveries} recoveries ({result.recovery_steps} steps); policy {100 * (result.policy_share or 0):.1f}% of steps, recovery {100 * (result.recovery_share or 0):.1f}%, alignment {100 * (result.align_share or 0):.1f}%"  # noqa: E501


def _sensed_counts(result: PlanResult) -> str:
    """A robot driving on what it knows (``dstar-lite``): its replans, the share of the map it saw
    and its length over the true optimum, for the text line; else ""."""
    if result.seen is None:
        return ""
    ratio = result.length_ratio
    against = "" if ratio is None else f", {ratio:.3f} x the true optimum {result.astar_length:.3f}"
    return f"; {result.replans} replans, saw {100 * result.seen:.1f}% of the free cells{against}"


def _decided(result: PlanResult) -> str:
    """Who decided the steps and the shield's vetoes for the text line (learned planners and
    ``global-local``), else ""."""
    d = result.decisions
    if d is None or not d.steps:
        return ""
    shares = ", ".join(f"{k} {100 * v:.1f}%" for k, v in d.shares().items() if v is not None)
    return f"; decided: {shares}; shield vetoes {d.vetoes} ({100 * (d.veto_share() or 0):.1f}%)"
