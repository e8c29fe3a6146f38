"""``qnav train``: Q-learning to convergence on one map, many maps, a folder or random maps."""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path
from typing import Any

from qnav.cli.args import add_endpoint_options, add_loader_options, check_force, load_map_arg
from qnav.cli.notes import wrote
from qnav.errors import ArgumentError
from qnav.progress import meter_for
from qnav.world.grid import Grid
from qnav.world.load import IMAGE_SUFFIXES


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


#: ``qnav train``'s stopping rule when neither a flag, the preset nor the config file names one:
#: of the three rules it is the one that ends training on 32x32 MovingAI maps with random starts
#: and goals (docs/measurements.md). The library's default stays ``dq``.
DEFAULT_STOP_RULE = "states"


def _names_stop_rule(path: str | None) -> bool:
    """Whether the TOML file at ``path`` sets ``[learning] stop_rule``."""
    if path is None:
        return False
    import tomllib

    with open(path, "rb") as fh:
        learning = tomllib.load(fh).get("learning", {})
    return isinstance(learning, dict) and "stop_rule" in learning


def _preset_rule(name: str | None) -> dict[str, object]:
    """The ``learning`` fields that preset ``name`` sets (none for ``None``)."""
    from qnav.learn.presets import preset

    return dict(preset(name).learning) if name is not None else {}


def _stop_rules() -> list[str]:
    from qnav.learn.qlearning import STOP_RULES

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


#: The largest ``--episodes`` (or config ``episodes``) accepted: the per-episode statistics alone
#: take about 70 bytes an episode, so this bounds them near 0.7 GB before anything is allocated.
MAX_EPISODES = 10_000_000
#: The largest ``--random-maps`` and ``--cycles`` accepted.
MAX_RANDOM_MAPS = 100_000
MAX_CYCLES = 10_000


def run(args: argparse.Namespace) -> int:
    """Claim ``--out`` and ``--curves`` (checked, locked against a second writer), then train."""
    from qnav.fileio.writing import claim_outputs

    check_force(args.out, args.force, "--out", suffix=".npz")
    check_force(args.curves, args.force, "--curves")
    with claim_outputs([("--out", args.out), ("--curves", args.curves)], args.force):
        return _train(args)


def _refuse_unjoined(grids: list[Grid], learning: Any, start: Any, goal: Any) -> None:
    """With a fixed start and goal, refuse before training if they are not joined on a map
    (training would run every episode without ever reaching the goal)."""
    import numpy as np

    from qnav.robot.map_arrays import MapSet

    mode = learning.start_goal
    given = start is not None or goal is not None
    if mode == "random" or (
        mode == "auto" and not given and not all(g.start is not None and g.goal is not None for g in grids)
    ):
        return
    for g in grids:
        s = start if start is not None else g.start
        t = goal if goal is not None else g.goal
        if s is None or t is None or s == t or not (g.is_free(s) and g.is_free(t)):
            continue  # the trainer refuses these with its own message
        m = MapSet.build([g], learning.corner_cutting)
        i = np.flatnonzero(m.free == s[1] * g.width + s[0])
        j = np.flatnonzero(m.free == t[1] * g.width + t[0])
        if i.size == 0 or j.size == 0 or not m.region_start[i[0]] <= j[0] < m.region_end[i[0]]:
            raise ArgumentError(
                f"map {g.name}: start {tuple(s)} and goal {tuple(t)} are not joined by free cells; "
                "training could never reach the goal"
            )


def _train(args: argparse.Namespace) -> int:
    from qnav.cli.args import endpoints
    from qnav.learn.config import RunConfig, load_run_config
    from qnav.learn.model import Model, save_model
    from qnav.learn.network import WIDE
    from qnav.learn.presets import apply_preset, preset
    from qnav.learn.qlearning import train

    settings = load_run_config(args.config) if args.config else RunConfig()
    config = settings.train
    if not (_names_stop_rule(args.config) or "stop_rule" in _preset_rule(args.preset)):
        config = dataclasses.replace(
            config, learning=dataclasses.replace(config.learning, stop_rule=DEFAULT_STOP_RULE)
        )
    config, hybrid_config = apply_preset(args.preset, config, settings.hybrid)
    if args.preset is not None and preset(args.preset).pipeline:
        args.hybrid = True  # the preset's model is the whole pipeline's (network, cycles)
    if args.network == "wide":
        hybrid_config = dataclasses.replace(hybrid_config, network=WIDE)
    learning = config.learning
    if args.episodes is not None:
        if args.episodes < 1:
            raise ArgumentError(f"--episodes: {args.episodes} must be at least 1")
        learning = dataclasses.replace(learning, episodes=args.episodes)
    if learning.episodes > MAX_EPISODES:
        raise ArgumentError(f"--episodes: {learning.episodes} is more than the maximum of {MAX_EPISODES:,}")
    if args.random_maps > MAX_RANDOM_MAPS:
        raise ArgumentError(
            f"--random-maps: {args.random_maps} is more than the maximum of {MAX_RANDOM_MAPS:,}"
        )
    if args.hybrid and args.cycles is not None and args.cycles > MAX_CYCLES:
        raise ArgumentError(f"--cycles: {args.cycles} is more than the maximum of {MAX_CYCLES:,}")
    if args.start_goal:
        learning = dataclasses.replace(learning, start_goal=args.start_goal)
    if args.stop_rule:
        learning = dataclasses.replace(learning, stop_rule=args.stop_rule)
    if args.patience is not None:
        if args.patience < 1:
            raise ArgumentError(f"--patience: {args.patience} must be at least 1")
        learning = dataclasses.replace(learning, patience=args.patience)
    state = dataclasses.replace(config.state, encoder=args.encoder) if args.encoder else config.state
    config = dataclasses.replace(config, learning=learning, state=state)
    grids = training_maps(args)
    start = goal = None
    if args.start or args.goal:
        if len(grids) != 1:
            raise ArgumentError("--start/--goal need exactly one training map")
        start, goal = endpoints(args, grids[0])
    _refuse_unjoined(grids, learning, start, goal)

    meter = meter_for(enabled=not (args.log_quiet or args.quiet or args.json), prefix="train: ")
    extra: dict[str, object] = {}
    if args.hybrid:
        from qnav.learn.hybrid import run_pipeline
        from qnav.planners.pipeline import hybrid_probe

        if args.cycles is not None and args.cycles < 1:
            raise ArgumentError(f"--cycles: {args.cycles} must be at least 1")
        if args.cycles is not None:
            hybrid_config = dataclasses.replace(hybrid_config, max_cycles=args.cycles)
        pipeline = run_pipeline(
            grids,
            config,
            hybrid_config,
            args.seed,
            probe_route=hybrid_probe,
            start=start,
            goal=goal,
            meter=meter,
        )
        result, model = pipeline.training, pipeline.model
        extra = {
            "agreement": {rule: a.train for rule, a in pipeline.agreement.items()},
            "agreement_held_out": {rule: a.held_out for rule, a in pipeline.agreement.items()},
            "agreement_majority": pipeline.agreement_majority,
            "label_optimality": pipeline.label_optimality,
            "network": args.network,
            "cycles": len(pipeline.cycles),
            "cycles_stable": pipeline.stable,
            "states_after_cycles": len(model.table),
        }
    else:
        with meter.stage("q-learning", learning.episodes, "episodes", until="converged") as stage:

            def progress(done: int, recent: dict[str, float]) -> None:
                stage.update(done, f"{int(recent['states'])} states, success {recent['success']:.2f}")

            result = train(grids, config, seed=args.seed, start=start, goal=goal, progress=progress)
            stage.close("converged" if result.converged else "episode cap reached")
        model = Model.from_training(result)
    if args.preset is not None:  # the model says how to make it again
        model.meta["preset"] = args.preset
    path = save_model(model, args.out, force=args.force)
    wrote(args, path)
    if args.curves:
        from qnav.plot.curves import plot_curves
        from qnav.plot.figure import save_figure

        names = ", ".join(g.name for g in grids[:3]) + (" ..." if len(grids) > 3 else "")
        figure = plot_curves(result.stats, f"Q-learning on {names}")
        wrote(args, save_figure(figure, args.curves, force=args.force))
    summary = {**result.summary(), **extra, "preset": args.preset, "model": str(path), "maps": len(grids)}
    if args.json:
        print(json.dumps(summary))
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
    if extra:
        agree = ", ".join(f"{rule} {100 * v:.1f}%" for rule, v in extra["agreement"].items())  # type: ignore[union-attr]
        print(
            f"network agreement with the table: {agree}; {extra['cycles']} hybrid cycles "
            f"({'stable' if extra['cycles_stable'] else 'cap reached'})"
        )
    return 0
