"""``qnav train``: Q-learning to convergence on one map, many maps, a folder or random maps."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

from qnav.cli.args import add_endpoint_options, add_loader_options, check_force, load_map_arg
from qnav.cli.notes import wrote
from qnav.errors import ArgumentError
from qnav.fileio.jsontext import json_text
from qnav.progress import meter_for
from qnav.world.grid import Grid
from qnav.world.load import IMAGE_SUFFIXES

if TYPE_CHECKING:
    from qnav.learn.settings import TrainSettings


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("train", help="tabular Q-learning under the SCP until the Q-table converges")
    p.add_argument(
        "--map",
        action="append",
        default=[],
        metavar="MAP",
        help="a training map, builtin:NAME, or a folder of maps; repeat for several",
    )
    p.add_argument(
        "--random-maps", type=int, default=0, metavar="N", help="also train on N random obstacle fields"
    )
    p.add_argument("--size", default="20x20", metavar="WxH", help="size of the random maps (default 20x20)")
    p.add_argument(
        "--density", type=float, default=0.2, help="obstacle density of the random maps (default 0.2)"
    )
    p.add_argument("--episodes", type=int, help="cap on training episodes (default from the config: 5000)")
    p.add_argument("--seed", type=int, default=0, help="seed of every random choice (default 0)")
    p.add_argument("--config", metavar="FILE.toml", help="settings: [state], [reward], [learning] tables")
    p.add_argument(
        "--preset",
        choices=_preset_names(),
        help="a named set of choices applied over --config, before the other flags: "
        + "; ".join(f"{name}: {text}" for name, text in _preset_help().items()),
    )
    p.add_argument(
        "--stop-rule",
        choices=_stop_rules(),
        help="when training has converged: states (no new state for 3 episodes in a row; the "
        "default unless --preset or the --config file's [learning] names a rule), policy (no new "
        "state and no changed greedy action for 3), dq (no Q-value moved by more than the "
        "tolerance 0.05 for 10; the library's default)",
    )
    p.add_argument(
        "--patience",
        type=int,
        help="unchanged episodes in a row that mean converged (default: the rule's own)",
    )
    p.add_argument(
        "--encoder",
        choices=("paper", "paper-heading", "full", "ego", "ego-near"),
        help="state key (default paper)",
    )
    p.add_argument(
        "--start-goal",
        choices=("auto", "fixed", "random"),
        help="fixed start/goal (the map's S/G or --start/--goal) or random per episode",
    )
    p.add_argument(
        "--known",
        choices=_known_modes(),
        help="the map the reward's path-distance potential reads (--preset general's): full, the "
        "true map (default), or sensed, what the robot's 5x5 window has shown it this episode, "
        "every other cell taken as free",
    )
    add_endpoint_options(p, required=False)
    p.add_argument(
        "--hybrid",
        action="store_true",
        help="then the paper's whole pipeline: the networks on the converged table and the "
        "hybrid cycles, so the model also serves the hybrid and ann planners",
    )
    p.add_argument(
        "--cycles", type=int, help="with --hybrid: cap on hybrid cycles (default: the config's [hybrid], 20)"
    )
    p.add_argument(
        "--network",
        choices=("paper", "wide"),
        default="paper",
        help="with --hybrid: the network on the table: paper (28-10-7, the [network] table's settings) "
        "or wide (beyond the paper: 28-64-7 by backprop, fitted as far as it goes)",
    )
    p.add_argument("--out", required=True, metavar="MODEL", help="model file to write (.npz)")
    p.add_argument("--curves", metavar="PNG", help="also draw the learning curves")
    p.add_argument("--force", action="store_true", help="overwrite --out / --curves if they exist")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--quiet", action="store_true", help="no progress (as -q)")
    # Loader options, shared with the other commands (no --map here: it is repeatable above).
    add_loader_options(p)
    p.set_defaults(run=run)


def _preset_names() -> list[str]:
    from qnav.learn.presets import PRESETS

    return list(PRESETS)


def _preset_help() -> dict[str, str]:
    from qnav.learn.presets import PRESETS

    return {name: p.description for name, p in PRESETS.items()}


def _known_modes() -> list[str]:
    from qnav.robot.known_modes import KNOWN_MODES

    return list(KNOWN_MODES)


def _stop_rules() -> list[str]:
    from qnav.learn.stop_rules import STOP_RULES

    return list(STOP_RULES)


def _parse_size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise ArgumentError(f"--size: {text!r} is not WxH (e.g. 20x20)") from None
    if w < 2 or h < 2:
        raise ArgumentError(f"--size: {text!r} must be at least 2x2")
    return w, h


def training_maps(args: argparse.Namespace) -> list[Grid]:
    """The maps named by ``--map`` (folders expanded) and ``--random-maps``; with neither, the
    ``--preset``'s own maps."""
    from qnav.world.generators.random_field import random_field

    grids: list[Grid] = []
    for spec in args.map:
        path = Path(spec)
        if not spec.startswith("builtin:") and path.is_dir():
            files = sorted(
                f
                for f in path.iterdir()
                if f.suffix.lower() in {".map", ".yaml", ".yml", ".txt", *IMAGE_SUFFIXES}
                and not (f.suffix.lower() == ".pgm" and f.with_suffix(".yaml").exists())
            )
            if not files:
                raise ArgumentError(f"--map: folder {path} holds no map files")
            # a folder may mix formats: each flag acts on the files whose format reads it
            grids.extend(load_map_arg(args, str(f), only_applicable=False) for f in files)
        else:
            grids.append(load_map_arg(args, spec))
    if args.random_maps < 0:
        raise ArgumentError("--random-maps must be >= 0")
    if args.random_maps > MAX_RANDOM_MAPS:
        raise ArgumentError(
            f"--random-maps: {args.random_maps} is more than the maximum of {MAX_RANDOM_MAPS:,}"
        )
    if args.random_maps:
        w, h = _parse_size(args.size)
        if not 0 <= args.density < 1:
            raise ArgumentError(f"--density: {args.density} must be in [0, 1)")
        grids.extend(
            random_field(w, h, args.density, seed=args.seed * 100_003 + i, single_component=True)
            for i in range(args.random_maps)
        )
    if not grids and args.preset is not None:  # the preset's own generated maps
        from qnav.learn.presets import preset_maps

        grids = preset_maps(args.preset, args.seed)
    if not grids:
        raise ArgumentError("give at least one --map or --random-maps N (or a --preset that names its maps)")
    return grids


#: The largest ``--random-maps`` accepted.
MAX_RANDOM_MAPS = 100_000


def run(args: argparse.Namespace) -> int:
    """Claim ``--out`` and ``--curves`` (checked, locked against a second writer), then train."""
    from qnav.fileio.writing import claim_outputs

    check_force(args.out, args.force, "--out", suffix=".npz")
    check_force(args.curves, args.force, "--curves")
    with claim_outputs([("--out", args.out), ("--curves", args.curves)], args.force):
        return _train(args)


def settings_from_args(args: argparse.Namespace) -> TrainSettings:
    """The flags' :class:`~qnav.learn.settings.TrainSettings` (merged and checked by the library)."""
    from qnav.learn.settings import TrainSettings

    return TrainSettings(
        config=args.config,
        preset=args.preset,
        episodes=args.episodes,
        stop_rule=args.stop_rule,
        patience=args.patience,
        encoder=args.encoder,
        start_goal=args.start_goal,
        hybrid=args.hybrid,
        cycles=args.cycles,
        network=args.network,
        known=args.known,
    )


def _train(args: argparse.Namespace) -> int:
    from qnav.cli.args import endpoints
    from qnav.learn.model import save_model
    from qnav.planners.pipeline import train_model

    settings = settings_from_args(args)
    grids = training_maps(args)
    start = goal = None
    if args.start or args.goal:
        if len(grids) != 1:
            raise ArgumentError("--start/--goal need exactly one training map")
        start, goal = endpoints(args, grids[0])
    meter = meter_for(enabled=not (args.log_quiet or args.quiet or args.json), prefix="train: ")
    run = train_model(grids, settings, args.seed, start=start, goal=goal, meter=meter)
    result, model = run.training, run.model
    path = save_model(model, args.out, force=args.force)
    wrote(args, path)
    if args.curves:
        from qnav.plot.curves import plot_curves
        from qnav.plot.figure import save_figure

        names = ", ".join(g.name for g in grids[:3]) + (" ..." if len(grids) > 3 else "")
        figure = plot_curves(result.stats, f"Q-learning on {names}")
        wrote(args, save_figure(figure, args.curves, force=args.force))
    summary = {**run.summary(), "preset": args.preset, "model": str(path), "maps": len(grids)}
    if args.json:
        print(json_text(summary))
        return 0
    verdict = f"converged ({result.stop_rule})" if result.converged else "did NOT converge"
    print(
        f"{verdict} after {result.episodes} episodes on {len(grids)} map(s): {result.states} states, "
        f"{result.training_collisions} collisions in training, "
        f"{summary['successes']} episodes reached the goal, {result.timeouts} hit the step budget"
    )
    print(
        f"{result.steps} steps in {result.seconds:.2f} s ({result.steps_per_second:,.0f} steps/s); "
        f"model -> {path}"
    )
    if run.pipeline is not None:
        agree = ", ".join(f"{rule} {100 * a.train:.1f}%" for rule, a in run.pipeline.agreement.items())
        print(
            f"network agreement with the table: {agree}; {len(run.pipeline.cycles)} hybrid cycles "
            f"({'stable' if run.pipeline.stable else 'cap reached'})"
        )
    return 0
