"""Running one job of a suite: build its test map and pairs, train its model, plan every pair with
every planner, and return its record (training figures, rows, and what the figures draw).

A job is pure: the same (map, regime, seed, planners) give the same record, in this process or in
any worker, which is what lets the backends run jobs anywhere and a run resume.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from qnav.bench.suite.rows import DecisionColumns, MovingColumns, Row, SensedColumns
from qnav.bench.suite.schema import MapSpec, Regime, parse_size
from qnav.errors import ArgumentError
from qnav.planners.registry import PLANNERS
from qnav.world.grid import Cell, Grid

if TYPE_CHECKING:
    from qnav.learn.model import Model

Pair = tuple[Cell, Cell, int]


def job_map(spec: MapSpec, seed: int) -> Grid:
    """The test map of ``spec`` for ``seed``: the map file, or a seeded random field."""
    from qnav.world.generators.random_field import random_field
    from qnav.world.load import load_map

    if spec.map is not None:
        return load_map(spec.map)
    if spec.generate is not None:
        from qnav.world.generators.registry import generate_spec

        return generate_spec(spec.generate, 10_007 * seed + 17)
    w, h = parse_size(spec.random_size or "20x20", spec.label)
    return random_field(w, h, spec.random_density, seed=10_007 * seed + 17, single_component=True)


def job_pairs(spec: MapSpec, grid: Grid, seed: int) -> list[Pair]:
    """The start/goal/heading queries of ``spec`` on ``grid``: seeded random pairs (the map's own
    S and G first with ``map_pair``), or the first ``limit`` lines of a ``.scen``."""
    from qnav.evaluate.compare import random_pairs
    from qnav.world.builtin import builtin_scen_path
    from qnav.world.movingai import check_scen_fits, read_scen

    if spec.scen is None:
        pairs = random_pairs(grid, spec.pairs, seed)
        if spec.map_pair:  # the map's own start and goal first (the paper's single query)
            if grid.start is None or grid.goal is None:
                raise ArgumentError(f"{spec.label}: map_pair = true but the map stores no start and goal")
            pairs = [(grid.start, grid.goal, int(np.random.default_rng(seed).integers(8))), *pairs]
        return pairs
    path = builtin_scen_path(spec.map) if spec.scen == "builtin" else Path(spec.scen)
    if path is None:
        raise ArgumentError(f"{spec.label}: scen = 'builtin' but {spec.map} has no shipped .scen")
    lines = read_scen(path)[: spec.limit]
    check_scen_fits(lines, grid, str(path))
    headings = np.random.default_rng(seed).integers(8, size=len(lines))
    return [(s.start, s.goal, int(h)) for s, h in zip(lines, headings, strict=True)]


def _training_maps(regime: Regime, grid: Grid, seed: int) -> list[Grid]:
    from qnav.world.generators.random_field import random_field

    if regime.kind == "self":
        return [grid]
    w, h = parse_size(regime.size, regime.name)
    return [
        random_field(w, h, regime.density, seed=1_000_003 * seed + i, single_component=True)
        for i in range(regime.maps)
    ]


def _train(regime: Regime, grid: Grid, seed: int) -> tuple[Model, dict[str, Any], dict[str, list[float]]]:
    """The job's model, its training figures and its learning curves."""
    import dataclasses

    from qnav.learn.network import NetworkConfig
    from qnav.learn.presets import apply_preset
    from qnav.learn.qlearning import TrainConfig
    from qnav.planners.pipeline import HybridConfig, run_pipeline

    if regime.kind == "model":  # a trained model, the same for every job: nothing to train
        from qnav.learn.model import load_model

        model = load_model(str(regime.model))
        made = model.meta.get("training", {})
        return (
            model,
            {
                "model": str(regime.model),
                "episodes": made.get("episodes"),
                "converged": bool(made.get("converged", False)),
                "states": len(model.table),
            },
            {},
        )
    config, hybrid = apply_preset(regime.preset, TrainConfig(), HybridConfig())
    learning = dataclasses.replace(config.learning, episodes=regime.episodes, start_goal=regime.start_goal)
    config = dataclasses.replace(config, learning=learning)
    hybrid = dataclasses.replace(
        hybrid, max_cycles=regime.cycles, network=NetworkConfig(epochs=regime.epochs)
    )
    pipeline = run_pipeline(_training_maps(regime, grid, seed), config, hybrid, seed)
    t = pipeline.training
    training = {
        "episodes": t.episodes,
        "converged": t.converged,
        "stop_rule": t.stop_rule,
        "timeouts": t.timeouts,
        "states": t.states,
        "training_collisions": t.training_collisions,
        "train_seconds": t.seconds,
        "agreement_paper": pipeline.agreement["paper"].train,
        "agreement_backprop": pipeline.agreement["backprop"].train,
        "agreement_held_out_paper": pipeline.agreement["paper"].held_out,
        "agreement_held_out_backprop": pipeline.agreement["backprop"].held_out,
        "agreement_majority": pipeline.agreement_majority,
        "label_optimality": pipeline.label_optimality,
        "cycles": len(pipeline.cycles),
    }
    curves = {k: t.stats[k].tolist() for k in ("success", "steps", "return")}
    return pipeline.model, training, curves


def run_job(
    spec: MapSpec,
    regime: Regime,
    seed: int,
    planners: Sequence[str],
    settings: Mapping[str, Mapping[str, Any]] | None = None,
) -> dict[str, Any]:
    """Train one model (if a planner of this map needs one) and plan every pair with every planner
    (with its ``settings``, the suite's checked ``[settings.NAME]``);
    returns the job record with its rows, its training curves and its ``gallery`` (every planner's
    cells on pair 0), plus ``moving`` on a map with obstacles. Pure: the same arguments give the
    same result."""
    from qnav.evaluate.compare import evaluate
    from qnav.planners.registry import make_planner

    grid = job_map(spec, seed)
    pairs = job_pairs(spec, grid, seed)
    skipped = spec.skipped(planners)  # cannot run on this map with what the robot knows
    planners = spec.planners(planners)
    known, radius = spec.knowledge
    model, training = None, {}
    curves: dict[str, list[float]] = {}
    if any(PLANNERS[p].needs_model for p in planners):
        model, training, curves = _train(regime, grid, seed)
    record = {
        "status": "done",
        "map": spec.label,
        "regime": regime.name,
        "seed": seed,
        "training": training,
        **({"skipped": skipped} if skipped else {}),
    }
    if not planners:  # every planner skipped: an empty job, saying why
        gallery = {"start": list(pairs[0][0]), "goal": list(pairs[0][1]), "paths": {}}
        return {**record, "rows": [], "curves": curves, "gallery": gallery}
    if spec.obstacles is not None:
        return {
            **record,
            **_moving_job_parts(spec, regime, seed, planners, grid, pairs, model, settings),
            "curves": curves,
        }
    made = [
        make_planner(p, model, known=known, sense_radius=radius, settings=(settings or {}).get(p))
        for p in planners
    ]
    evaluation = evaluate(grid, made, pairs)
    rows = []
    for name in planners:
        for i, (res, ref, query) in enumerate(
            zip(evaluation.results[name], evaluation.reference, pairs, strict=True)
        ):
            ratio = res.length / ref.length if res.success and ref.success and ref.length > 0 else None
            astar = ref.length if ref.success else None
            # Only a re-planning planner has the column, so other suites' CSVs keep theirs.
            extra = {"replans": res.replans} if PLANNERS[name].replans else {}
            # The evaluation's timing of the plan, numba's compilation left out (not res.seconds).
            row = _row(spec, regime, name, seed, i, query, res, astar, ratio, evaluation.seconds[name][i])
            rows.append(row | extra | _decided(res) | _seen(res, spec))
    paths = {name: [list(c) for c in evaluation.results[name][0].path] for name in planners}
    return {
        **record,
        "rows": rows,
        "curves": curves,
        "gallery": {"start": list(pairs[0][0]), "goal": list(pairs[0][1]), "paths": paths},
    }


def _row(
    spec: MapSpec,
    regime: Regime,
    planner: str,
    seed: int,
    pair: int,
    query: Pair,
    res: Any,
    astar_length: float | None,
    ratio: float | None,
    seconds: float,
) -> dict[str, Any]:
    """One row of results.csv (:class:`~qnav.bench.suite.rows.Row`): one plan, or one run among
    moving obstacles, ``seconds`` its wall time without numba's compilation."""
    (sx, sy), (gx, gy), heading = query
    return Row(
        map=spec.label,
        regime=regime.name,
        planner=planner,
        seed=seed,
        pair=pair,
        start_x=sx,
        start_y=sy,
        goal_x=gx,
        goal_y=gy,
        heading=heading,
        success=int(res.success),
        length=res.length if res.success else None,
        astar_length=astar_length,
        length_ratio=ratio,
        turns=res.turns,
        steps=res.steps,
        collisions=res.collisions,
        seconds=seconds,
        reason=res.reason,
    ).as_dict()


def _seen(res: Any, spec: MapSpec) -> dict[str, Any]:
    """The :class:`~qnav.bench.suite.rows.SensedColumns` of a run that sensed the map (``known =
    "sensed"``; not the yardstick), else none (so suites without it keep their columns)."""
    sensed = spec.knowledge[0] == "sensed" and res.seen is not None
    return vars(SensedColumns(res.seen)) if sensed else {}


def _decided(res: Any) -> dict[str, Any]:
    """The :class:`~qnav.bench.suite.rows.DecisionColumns` of a result that has decisions (a
    learned planner's, ``global-local``'s), else none; ``decided_route`` only where there is a
    route follower."""
    d = res.decisions
    if d is None:
        return {}
    cells = vars(DecisionColumns(d.table, d.network, d.rule, d.escape, d.route, d.vetoes))
    return {k: v for k, v in cells.items() if not (k == "decided_route" and v is None)}


def _moving_job_parts(
    spec: MapSpec,
    regime: Regime,
    seed: int,
    planners: Sequence[str],
    grid: Grid,
    pairs: Sequence[Pair],
    model: Model | None,
    settings: Mapping[str, Mapping[str, Any]] | None = None,
) -> dict[str, Any]:
    """Run ``planners`` (with their ``settings``) on ``pairs`` among the moving obstacles of
    ``spec`` and return the parts of the job record they make:

    - ``rows``: one result row per planner and pair, with the :class:`MovingColumns`;
    - ``gallery``: every planner's cells on pair 0 (as static maps' records have it);
    - ``moving``: the run the animation shows: the pair with the longest static A* path (the
      most room for obstacles), its schedule seed, and every planner's poses and outcome.
    """
    from qnav.evaluate.moving import evaluate_dynamic, schedule_seed

    assert spec.obstacles is not None
    known = spec.knowledge[0]
    evaluation = evaluate_dynamic(
        grid, planners, pairs, spec.obstacles, model=model, seed=seed, known=known, settings=settings
    )
    rows = []
    for name in planners:
        for i, (res, query) in enumerate(zip(evaluation.results[name], pairs, strict=True)):
            ref = res.astar_length if np.isfinite(res.astar_length) else None
            extra = MovingColumns(
                replans=res.replans,
                waits=res.waits,
                extra_length=res.extra_length,
                impossible=int(evaluation.blocked[i] is not None),
            )
            row = _row(spec, regime, name, seed, i, query, res, ref, res.length_ratio, res.seconds)
            rows.append(row | vars(extra) | _decided(res) | _seen(res, spec))
    first = {name: evaluation.results[name][0] for name in planners}
    refs = [r.astar_length if np.isfinite(r.astar_length) else -1.0 for r in evaluation.results[planners[0]]]
    k = int(np.argmax(refs))
    shown = {name: evaluation.results[name][k] for name in planners}
    return {
        "rows": rows,
        "gallery": {
            "start": list(pairs[0][0]),
            "goal": list(pairs[0][1]),
            "paths": {name: [list(c) for c in r.path] for name, r in first.items()},
        },
        "moving": {
            "pair": k,
            "start": list(pairs[k][0]),
            "goal": list(pairs[k][1]),
            "heading": pairs[k][2],
            "schedule_seed": schedule_seed(seed, k),
            "poses": {name: [list(p) for p in r.poses] for name, r in shown.items()},
            "outcomes": {
                name: r.reason.split(":")[0] if r.reason else "arrived" for name, r in shown.items()
            },
        },
    }
