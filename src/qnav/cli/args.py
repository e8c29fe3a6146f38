"""Argument types and shared options of the ``qnav`` commands."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from qnav.errors import ArgumentError, InvalidPose
from qnav.robot.headings import Heading
from qnav.world.builtin import PREFIX, builtin_entry
from qnav.world.formats import cli_options, loader_options
from qnav.world.grid import Cell, Grid
from qnav.world.load import load_map, sniff_kind

if TYPE_CHECKING:
    from qnav.learn.model import Model
    from qnav.world.obstacle_schedule import ObstacleSpec


#: The largest seed any option takes (numpy's generators take any integer >= 0; this keeps
#: seeds to what fits a signed 64-bit field in results tables).
MAX_SEED = 2**63 - 1


def bounded_int(low: int, high: int) -> Callable[[str], int]:
    """An ``argparse`` type: an integer in ``low..high`` (inclusive), else a one-line usage error
    naming the range (negative, huge, NaN, empty and non-numeric values alike)."""

    def parse(text: str) -> int:
        try:
            value = int(text.strip())
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"{value} must be at least {low} (range {low}..{high})")
        if value > high:
            raise argparse.ArgumentTypeError(f"{value} is more than the limit of {high}")
        return value

    parse.__name__ = "integer"  # argparse names the type in its messages
    return parse


def file_name(text: str) -> str:
    """An ``argparse`` type: a file name that is not empty (``""`` would name the current folder)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("the file name is empty")
    return text


file_name.__name__ = "file name"


def add_seed_option(parser: argparse.ArgumentParser, help: str) -> None:
    """``--seed N``: an integer in ``0..MAX_SEED`` (default 0)."""
    parser.add_argument("--seed", type=bounded_int(0, MAX_SEED), default=0, metavar="N", help=help)


def parse_cell(text: str, option: str) -> Cell:
    """``"X,Y"`` (integers, column then row) as a cell."""
    parts = text.replace(" ", "").split(",")
    try:
        if len(parts) != 2:
            raise ValueError
        return (int(parts[0]), int(parts[1]))
    except ValueError:
        raise ArgumentError(f"{option}: {text!r} is not X,Y with two integers (column,row)") from None


def parse_point(text: str, option: str) -> tuple[float, float]:
    """``"X,Y"`` in metres as a point."""
    parts = text.replace(" ", "").split(",")
    try:
        if len(parts) != 2:
            raise ValueError
        point = (float(parts[0]), float(parts[1]))
    except ValueError:
        raise ArgumentError(f"{option}: {text!r} is not X,Y with two numbers (metres)") from None
    if not all(math.isfinite(v) for v in point):
        raise ArgumentError(f"{option}: {text!r} is not a finite point")
    return point


def add_map_options(parser: argparse.ArgumentParser, required: bool = True) -> None:
    """``--map`` and the loader options."""
    parser.add_argument(
        "--map",
        required=required,
        metavar="MAP",
        help="map file (.map, .yaml, .txt, image, .mcap bag) or builtin:NAME (see 'qnav maps')",
    )
    add_loader_options(parser)


def add_loader_options(parser: argparse.ArgumentParser) -> None:
    """The "map loading" flags, one per CLI option of the map formats' registry
    (:func:`qnav.world.formats.cli_options`): ``--swamp``, ``--water``, ``--unknown-free``, ..."""
    group = parser.add_argument_group("map loading")
    # Every flag defaults to None, so a flag the user gave can be told from one left out (a flag
    # given for a format that does not read it is refused, not ignored: load_map_arg).
    for option in cli_options():
        if option.words is not None:
            group.add_argument(option.flag, choices=option.words, default=None, help=option.help)
        elif option.metavar is not None:
            group.add_argument(option.flag, metavar=option.metavar, default=None, help=option.help)
        elif isinstance(option.default, bool):
            group.add_argument(option.flag, action="store_true", default=None, help=option.help)
        else:
            group.add_argument(option.flag, type=float, default=None, help=option.help)


def loader_kwargs(args: argparse.Namespace) -> dict[str, object]:
    """The map readers' keyword options from the flags of :func:`add_loader_options`, each
    checked against its bounds (a one-line :class:`ArgumentError` naming the flag)."""
    out: dict[str, object] = {}
    for option in cli_options():
        value = getattr(args, option.dest, None)
        if value is None:  # not given: the reader's default
            out[option.keyword] = option.default
            continue
        if option.words is not None:
            value = value == option.words[0]
        if option.bounds is not None:
            low, high = option.bounds
            if not low < value <= high:
                raise ArgumentError(f"{option.flag}: {value} must be in ({low:g}, {high:g}]")
        out[option.keyword] = value
    return out


def load_map_arg(args: argparse.Namespace, spec: str | None = None, *, only_applicable: bool = True) -> Grid:
    """Load the map named by ``--map`` (or ``spec``) with the loader options in ``args``; with
    ``only_applicable``, a loader flag given for a map whose format does not read it is an
    :class:`ArgumentError` naming the flag (it would be ignored)."""
    name = spec if spec is not None else args.map
    grid = load_map(name, **loader_kwargs(args))
    if not only_applicable:
        return grid
    kind = builtin_entry(name).kind if str(name).startswith(PREFIX) else sniff_kind(Path(name))
    for option in cli_options():
        if getattr(args, option.dest, None) is not None and option.keyword not in loader_options()[kind]:
            takes = sorted(k for k, names in loader_options().items() if option.keyword in names)
            raise ArgumentError(
                f"{option.flag}: does not apply to {name}, a {kind} map "
                f"(it applies to {', '.join(takes)} maps)"
            )
    return grid


#: The most cells between the global-local planner's waypoints.
MAX_SPACING = 1 << 20


def add_spacing_option(parser: argparse.ArgumentParser) -> None:
    """``--spacing K``: the global-local planner's cells between waypoints."""
    parser.add_argument(
        "--spacing",
        type=int,
        default=None,
        metavar="K",
        help="global-local: cells between waypoints, at least 1 (default 8)",
    )
    parser.add_argument(
        "--planner-option",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="a planner setting, repeatable; global-local: spacing, stall_budget (or none: per "
        "leg), max_replans, steps_per_side, max_revisits, recover, waypoints (sight, fixed, "
        "clearance), align and shortest (true/false); among moving obstacles spacing, "
        "stall_budget, max_revisits, align and shortest",
    )


def moving_settings_arg(args: argparse.Namespace, names: Sequence[str]) -> dict[str, dict[str, Any]]:
    """Among moving obstacles (``--obstacles``): ``--planner-option`` (as
    :func:`planner_options_arg`) and ``--spacing`` for each of the planners ``names`` that takes
    them. A setting a planner's runs there do not read is refused when the planner is made
    (:func:`~qnav.planners.registry.make_moving_planner`), rather than silently unread."""
    from qnav.planners.registry import setting_names

    out = planner_options_arg(args, names)
    if args.spacing is not None:
        for name in names:
            if "spacing" in setting_names(name):
                out.setdefault(name, {})["spacing"] = spacing_arg(args)
    return out


def planner_options_arg(args: argparse.Namespace, names: Sequence[str]) -> dict[str, dict[str, Any]]:
    """``--planner-option NAME=VALUE`` for each of the planners ``names``: the checked settings
    of each planner that takes them. An option no planner among ``names`` takes, a malformed
    one, one given twice, or ``spacing`` both here and as ``--spacing``, is refused."""
    from qnav.planners.registry import planner_settings, setting_names

    options: dict[str, str] = {}
    for text in args.planner_option:
        key, sep, value = text.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ArgumentError(f"--planner-option: {text!r} is not NAME=VALUE")
        if key in options:
            raise ArgumentError(f"--planner-option: {key} given more than once")
        if key == "spacing" and args.spacing is not None:
            raise ArgumentError("--planner-option: spacing given twice (here and as --spacing)")
        options[key] = value
    out: dict[str, dict[str, Any]] = {}
    for key, value in options.items():
        takers = [n for n in names if key in setting_names(n)]
        if not takers:
            having = [f"{n}: {', '.join(setting_names(n))}" for n in names if setting_names(n)]
            known = f" ({'; '.join(having)})" if having else ""
            raise ArgumentError(
                f"--planner-option {key}: none of the planners {', '.join(names)} has a setting "
                f"{key!r}{known}"
            )
        for name in takers:
            out.setdefault(name, {})[key] = value
    return {name: planner_settings(name, given, "--planner-option") for name, given in out.items()}


def spacing_arg(args: argparse.Namespace) -> int:
    """``--spacing`` (default 8), refused below 1 whichever planner runs (a value no planner
    could use is a mistake even where it goes unused)."""
    if args.spacing is None:
        return 8
    if args.spacing < 1:
        raise ArgumentError(f"--spacing: {args.spacing} must be at least 1")
    if args.spacing > MAX_SPACING:
        raise ArgumentError(f"--spacing: {args.spacing} is more than the limit of {MAX_SPACING}")
    return int(args.spacing)


def add_known_options(parser: argparse.ArgumentParser) -> None:
    """``--known full|sensed`` and ``--sense-radius R``: what the robot knows of the map."""
    from qnav.robot.known_modes import KNOWN_MODES, MAX_SENSE_RADIUS, WINDOW_RADIUS

    parser.add_argument(
        "--known",
        choices=KNOWN_MODES,
        default="full",
        help="full: the planner reads the whole map (default); sensed: the robot starts knowing "
        "nothing and learns the map through its window as it drives (dstar-lite; astar stays "
        "the yardstick on the true map)",
    )
    parser.add_argument(
        "--sense-radius",
        type=bounded_int(1, MAX_SENSE_RADIUS),
        metavar="R",
        help=f"with --known sensed: the window's radius, (2R+1)x(2R+1) cells (default {WINDOW_RADIUS}: 5x5)",
    )


def known_args(args: argparse.Namespace) -> tuple[str, int]:
    """``(known, sense_radius)`` from :func:`add_known_options`' flags; ``--sense-radius`` without
    ``--known sensed`` is refused (it would be ignored)."""
    from qnav.robot.known_modes import WINDOW_RADIUS

    if args.sense_radius is not None and args.known != "sensed":
        raise ArgumentError("--sense-radius: applies only with --known sensed")
    return args.known, WINDOW_RADIUS if args.sense_radius is None else int(args.sense_radius)


def add_obstacle_options(parser: argparse.ArgumentParser) -> None:
    """``--obstacles N --motion KIND --period P``: moving obstacles, the suites' kinds, seeded by
    ``--seed`` and starting on the static A* route (as a suite's ``obstacles = {...}``)."""
    from qnav.world.obstacle_schedule import MAX_COUNT, SCHEDULE_KINDS

    group = parser.add_argument_group("moving obstacles")
    group.add_argument(
        "--obstacles",
        type=bounded_int(1, MAX_COUNT),
        metavar="N",
        help="run among N moving obstacles, seeded by --seed, starting on the static A* route",
    )
    group.add_argument(
        "--motion",
        choices=SCHEDULE_KINDS,
        help="with --obstacles: blink (appear and vanish in place), walk (a random walk), patrol "
        "(back and forth along a line) or mixed (one of the three per obstacle; the default)",
    )
    group.add_argument(
        "--period",
        type=bounded_int(1, 1_000_000),
        metavar="P",
        help="with --obstacles: robot steps between two obstacle moves (default 4)",
    )


def obstacle_args(args: argparse.Namespace) -> ObstacleSpec | None:
    """The :class:`~qnav.world.obstacle_schedule.ObstacleSpec` of :func:`add_obstacle_options`' flags, or
    ``None`` without ``--obstacles``; ``--motion`` or ``--period`` alone is refused (it would be
    ignored)."""
    from qnav.world.obstacle_schedule import ObstacleSpec

    if args.obstacles is None:
        for flag, value in (("--motion", args.motion), ("--period", args.period)):
            if value is not None:
                raise ArgumentError(f"{flag}: applies only with --obstacles N")
        return None
    return ObstacleSpec(
        count=args.obstacles,
        period=4 if args.period is None else args.period,
        kind=args.motion or "mixed",
    )


def add_endpoint_options(parser: argparse.ArgumentParser, required: bool) -> None:
    """``--start``, ``--goal`` and ``--world``."""
    parser.add_argument("--start", required=required, metavar="X,Y", help="start cell (column,row)")
    parser.add_argument("--goal", required=required, metavar="X,Y", help="goal cell (column,row)")
    parser.add_argument(
        "--world",
        action="store_true",
        help="ROS maps: --start/--goal are metres in the map frame, not cells",
    )


def endpoints(args: argparse.Namespace, grid: Grid) -> tuple[Cell | None, Cell | None]:
    """The start and goal cells from ``args`` (metres converted when ``--world``), each checked
    to be a free cell of ``grid``; the map's own start/goal where an option is absent."""
    out: list[Cell | None] = []
    for option, value, fallback in (
        ("--start", args.start, grid.start),
        ("--goal", args.goal, grid.goal),
    ):
        if value is None:
            out.append(fallback)
            continue
        if args.world:
            if grid.resolution is None:
                raise ArgumentError(f"--world: the map {grid.name} has no metric frame; give cells")
            out.append(world_cell(grid, parse_point(value, option), option))
        else:
            out.append(_cell_arg(grid, value, option))
    return out[0], out[1]


def _cell_arg(grid: Grid, text: str, option: str) -> Cell:
    """``--start``/``--goal`` as a free cell; a value that reads as metres (``1.5,2``, or cells
    outside a metric map) says to add ``--world``."""
    metres = f"; for metres in the map frame of {grid.name}, add --world"
    try:
        cell = parse_cell(text, option)
    except ArgumentError:
        try:
            parse_point(text, option)
        except ArgumentError:
            raise ArgumentError(f"{option}: {text!r} is not X,Y with two integers (column,row)") from None
        if grid.resolution is None:
            raise ArgumentError(
                f"{option}: {text!r} is not X,Y with two integers (column,row); "
                f"the map {grid.name} has no metric frame, so give cells"
            ) from None
        raise ArgumentError(f"{option}: {text!r} is not X,Y with two integers (column,row){metres}") from None
    if grid.resolution is not None and not grid.in_bounds(cell):
        try:
            grid.require_free(cell, option)
        except InvalidPose as exc:
            raise InvalidPose(f"{exc}{metres}") from None
    return grid.require_free(cell, option)


def world_cell(grid: Grid, point: tuple[float, float], option: str) -> Cell:
    """The free cell of ``grid`` holding ``point`` (metres); errors speak of metres and cells."""
    where = f"{option} ({point[0]:g},{point[1]:g}) m"
    try:
        cell = grid.world_to_cell(point)
    except OverflowError:  # so far out that the cell index is infinite
        cell = None
    if cell is None or not grid.in_bounds(cell):
        ox, oy, yaw = grid.origin or (0.0, 0.0, 0.0)
        turned = f", turned {yaw:g} rad" if yaw else ""
        raise InvalidPose(
            f"{where} is outside the map {grid.name}: {grid.width}x{grid.height} cells of "
            f"{grid.resolution:g} m from its lower-left corner at ({ox:g},{oy:g}) m{turned}"
        )
    return grid.require_free(cell, f"{where} -> cell")


def check_force(path: str | None, force: bool, option: str, suffix: str = ".png") -> None:
    """Refuse early, before any work, to write anywhere but a file name ending in ``suffix``
    (pictures are always PNG), or over an existing file without ``--force``."""
    import os

    if not path:
        return
    # The pictures are always PNG; a .jpg or .pdf name would get PNG bytes under a false name.
    kind = "PNG pictures" if suffix == ".png" else f"{suffix} files"
    if not path.lower().endswith(suffix):
        raise ArgumentError(f"{option}: {path}: qnav writes {kind}; give a name ending in {suffix}")
    if os.path.isdir(path):
        raise ArgumentError(f"{option}: {path} is a folder; give a file name ending in {suffix}")
    if os.path.exists(path) and not force:
        raise ArgumentError(f"{option}: {path} exists; pass --force to overwrite it")


HEADING_NAMES = {h.name.lower(): int(h) for h in Heading} | {
    "e": 0,
    "ne": 1,
    "n": 2,
    "nw": 3,
    "w": 4,
    "sw": 5,
    "s": 6,
    "se": 7,
}


def parse_heading(text: str) -> int:
    """A heading: 0-7 (counter-clockwise from east) or a name (``east``, ``ne``, ...)."""
    key = text.strip().lower()
    if key in HEADING_NAMES:
        return HEADING_NAMES[key]
    if key.isdigit() and 0 <= int(key) < 8:
        return int(key)
    raise ArgumentError(f"--heading: {text!r} is not 0-7 or one of e, ne, n, nw, w, sw, s, se")


def load_model_arg(path: str | None) -> Model | None:
    """The model named by ``--model``, or ``None``."""
    if path is None:
        return None
    from qnav.learn.model import load_model

    return load_model(path)
