"""Planners among moving obstacles: every dynamic planner of the registry
(:func:`~qnav.planners.registry.planner_names` with ``dynamic=True``) on seeded obstacle
schedules, one robot action per time step, and the per-planner summary and table.

Every robot starts on the schedule's start with the same heading and acts once per step (a move,
a turn of 45 or 90 degrees or a reverse, or a wait), then the obstacles take their step
(:class:`~qnav.world.obstacle_schedule.ObstacleWorld`; they never move onto the robot). A robot senses
the obstacles only through its 5x5 window.

- ``hybrid`` (and ``qlearning``, ``ann``): the learned planner closed-loop, the same compiled
  drive as :meth:`~qnav.planners.learned.LearnedPlanner.plan` but in the current world
  (:meth:`~qnav.planners.learned.LearnedPlanner.run`): each step it senses its window,
  the SCP shield masks the moves into what it senses, and it ranks the rest. Loops are a pose
  entered more than ``max_revisits`` times *with the same window* (a reactive robot that meets
  the same situation again does the same thing; one that waits while obstacles pass does not
  loop). The window of an entered pose is taken in the world the robot acted in (before the
  obstacles take their step), both when a pose is counted and when the robot looks for an
  action leading somewhere new.
- ``global-local`` and ``global-rule``: the route from A* over what the robot believes of the
  static map, the policy (or the goal-seeking rule) driving to its waypoints, waiting for an
  obstacle on its way or stepping round it (:mod:`qnav.planners.global_local.walking`).
- ``astar-replan`` and ``astar-once``: the A* robots of :mod:`qnav.planners.replanning`.

Every run has the same step budget (:func:`~qnav.planners.sensed.drive_budget`: ``steps_per_side
* (width + height)``, 4 by default, or 4 steps per free cell of the map if that is more, the
budget of a drive on a map the robot learns; :func:`evaluate_dynamic` gives every robot the same
one). Waiting for an obstacle to pass costs steps, and with the map sensed so does learning it:
``4 * (width + height)`` (256 steps on a 32x32 map) ended most runs in a sensed maze. Per run (a
:class:`~qnav.planners.result.PlanResult` with ``moving`` set): success, collisions, length
(cells), its excess over the static A* optimum, replans (A* searches after the first: one per
step on which it planned again), waits, steps, turns and the reason of a failure. Per pair, whether
an obstacle alone makes it impossible for every robot
(:func:`~qnav.evaluate.feasibility.blocking_obstacle`), so that a success rate can leave out the
pairs no planner could do.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from qnav.compiling import compile_seconds
from qnav.errors import ArgumentError
from qnav.evaluate.feasibility import blocking_obstacle
from qnav.learn.model import Model
from qnav.planners.astar import AStar
from qnav.planners.learned import LearnedPlanner
from qnav.planners.registry import MovingPlanner, make_moving_planner, planner_names, planner_spec
from qnav.planners.replanning import static_optimum
from qnav.planners.result import PlanResult
from qnav.planners.sensed import drive_budget
from qnav.world.grid import Cell, Grid
from qnav.world.obstacle_schedule import ObstacleSchedule, ObstacleSpec

#: The planners the moving-obstacle comparison runs by default.
DYNAMIC_PLANNERS = ("hybrid", "global-local", "astar-replan", "astar-once")

Pair = tuple[Cell, Cell, int]


def _corner_rule(model: Model | None, corner_cutting: bool | None) -> bool:
    """The corner rule of a run: ``corner_cutting`` if given (it must agree with the model's), else
    the model's, else none (the MovingAI rule)."""
    own = None if model is None else bool(model.config.learning.corner_cutting)
    if corner_cutting is None:
        return bool(own)
    if own is not None and bool(corner_cutting) != own:
        raise ArgumentError(
            f"corner_cutting={bool(corner_cutting)} differs from the model's corner rule ({own})"
        )
    return bool(corner_cutting)


# -- any planner, many pairs ---------------------------------------------------------------


def run_dynamic(
    name: str,
    schedule: ObstacleSchedule,
    heading: int = 0,
    *,
    model: Model | None = None,
    planner: MovingPlanner | None = None,
    max_steps: int | None = None,
    astar_length: float | None = None,
    corner_cutting: bool | None = None,
    steps_per_side: int = 4,
    known: str = "full",
    settings: Mapping[str, Any] | None = None,
) -> PlanResult:
    """Run the planner called ``name`` (a dynamic planner of the registry) on ``schedule``;
    learned planners need ``model`` (or a ready ``planner``). The budget is ``max_steps``, else
    ``steps_per_side * (width + height)`` for every kind of robot; the corner rule (of the A*
    robots and of the reference) is ``corner_cutting``, else the model's, else none; ``known``
    and ``settings`` what the robot built here knows of the static map at the start and its own
    settings (:func:`~qnav.planners.registry.make_moving_planner`)."""
    names = planner_names(dynamic=True)
    if name not in names:
        raise ArgumentError(f"planner {name!r} is not one of {', '.join(names)}")
    own = model if not isinstance(planner, LearnedPlanner) else planner.model
    cc = _corner_rule(own, corner_cutting)  # a contrary rule is refused
    if planner is None:
        planner = make_moving_planner(
            name, model, corner_cutting=cc, steps_per_side=steps_per_side, known=known, settings=settings
        )
    budget = max_steps if max_steps is not None else drive_budget(schedule.grid, steps_per_side)
    return planner.run(schedule, heading, max_steps=budget, astar_length=astar_length)


def schedule_seed(seed: int, pair: int) -> int:
    """The schedule seed of pair ``pair`` in a job seeded ``seed``."""
    return 1_000_003 * int(seed) + int(pair)


def pair_schedule(
    obstacles: ObstacleSpec,
    grid: Grid,
    start: Cell,
    goal: Cell,
    seed: int,
    pair: int = 0,
    routes: AStar | None = None,
) -> ObstacleSchedule:
    """The obstacle schedule of pair number ``pair`` (``start`` to ``goal``) in a run seeded
    ``seed``: drawn from :func:`schedule_seed`, the obstacles starting on the static A* route
    (``routes``: an :class:`~qnav.planners.astar.AStar` of ``grid`` to reuse). The one builder of
    the suites, ``qnav evaluate --obstacles`` and ``qnav plan --obstacles`` (pair 0)."""
    routes = routes if routes is not None else AStar(grid)
    route = routes.plan(start, goal).path
    return obstacles.schedule(grid, start, goal, schedule_seed(seed, pair), route=route)


@dataclass
class DynamicEvaluation:
    """Planners on one map's pairs, each pair with its schedule: ``results[name][i]`` is planner
    ``name`` on ``pairs[i]`` among ``schedules[i]``; ``blocked[i]`` the index of an obstacle that
    alone makes pair ``i`` impossible for every robot
    (:func:`~qnav.evaluate.feasibility.blocking_obstacle`), else ``None``."""

    map: str
    pairs: list[Pair]
    schedules: list[ObstacleSchedule]
    results: dict[str, list[PlanResult]]
    blocked: list[int | None]

    @property
    def impossible(self) -> list[int]:
        """The pairs (indices) proven impossible."""
        return [i for i, b in enumerate(self.blocked) if b is not None]

    def summary(self) -> dict[str, dict[str, Any]]:
        """Per planner: runs, success rate, success rate on the pairs not proven impossible
        (``success_rate_possible``; ``None`` if every pair is), collisions, mean extra length and
        length ratio (over successes), mean replans, waits and steps; for a learned planner also
        who decided the steps and the shield's vetoes, over every run's steps
        (:meth:`~qnav.planners.result.Decisions.to_dict`)."""
        out = {}
        for name, rs in self.results.items():
            ok = [r for r in rs if r.success]
            possible = [r for r, b in zip(rs, self.blocked, strict=True) if b is None]
            out[name] = {
                "runs": len(rs),
                "success_rate": len(ok) / len(rs) if rs else math.nan,
                "success_rate_possible": (
                    sum(r.success for r in possible) / len(possible) if possible else None
                ),
                "collisions": sum(r.collisions for r in rs),
                "extra_length_mean": _mean([r.extra_length for r in ok]),
                "length_ratio_mean": _mean([r.length_ratio for r in ok]),
                "replans_mean": _mean([r.replans for r in rs]),
                "waits_mean": _mean([r.waits for r in rs]),
                "steps_mean": _mean([r.steps for r in ok]),
            }
            if any(r.seen is not None for r in rs):  # known = "sensed"
                out[name]["seen_mean"] = _mean([r.seen for r in rs])
            decided = [r.decisions for r in rs if r.decisions is not None]
            if decided:
                out[name].update(sum(decided[1:], decided[0]).to_dict())
        return out


def _mean(values: Sequence[float | None]) -> float | None:
    v = [x for x in values if x is not None]
    return float(np.mean(v)) if v else None


def evaluate_dynamic(
    grid: Grid,
    planners: Sequence[str],
    pairs: Sequence[Pair],
    obstacles: ObstacleSpec,
    *,
    model: Model | None = None,
    seed: int = 0,
    max_steps: int | None = None,
    progress: Callable[[int], None] | None = None,
    corner_cutting: bool | None = None,
    steps_per_side: int = 4,
    known: str = "full",
    settings: Mapping[str, Mapping[str, Any]] | None = None,
) -> DynamicEvaluation:
    """Every planner on every pair, all of them on the same schedule per pair
    (:func:`pair_schedule` of ``seed`` and the pair's index), with the same step budget
    (``max_steps``, else :func:`~qnav.planners.sensed.drive_budget`) and the same corner rule
    (``corner_cutting``, else the model's, else none), which the static A* reference follows;
    ``known``: what every robot knows of the static map at the start (``"sensed"``: nothing;
    a planner that cannot run so is refused); ``settings``: per planner, its own settings."""
    unknown = [p for p in planners if p not in planner_names(dynamic=True)]
    if unknown:
        raise ArgumentError(f"planner(s) {', '.join(unknown)} cannot run among moving obstacles")
    cc = _corner_rule(model, corner_cutting)
    budget = max_steps if max_steps is not None else drive_budget(grid, steps_per_side)
    chosen = settings or {}
    robots = {
        p: _robot(p, model, cc, steps_per_side, known, chosen.get(p)) for p in dict.fromkeys(planners)
    }
    schedules = []
    blocked: list[int | None] = []
    results: dict[str, list[PlanResult]] = {p: [] for p in planners}
    routes = AStar(grid)  # the static routes the obstacles are placed on: one search set-up per map
    for i, (s, g, h) in enumerate(pairs):
        schedule = pair_schedule(obstacles, grid, s, g, seed, i, routes)
        schedules.append(schedule)
        blocked.append(blocking_obstacle(schedule, corner_cutting=cc))
        ref = static_optimum(schedule, cc)
        for p in planners:
            c0 = compile_seconds()
            run = run_dynamic(
                p, schedule, h, model=model, planner=robots[p], max_steps=budget, astar_length=ref,
                corner_cutting=cc,
            )  # fmt: skip
            # A run's seconds never include numba's compilation (a worker's first run compiles).
            run.seconds = max(run.seconds - (compile_seconds() - c0), 0.0)
            results[p].append(run)
        if progress:
            progress(i + 1)
    return DynamicEvaluation(grid.name, list(pairs), schedules, results, blocked)


def _robot(
    name: str,
    model: Model | None,
    corner_cutting: bool,
    steps_per_side: int,
    known: str = "full",
    settings: Mapping[str, Any] | None = None,
) -> MovingPlanner | None:
    """The planner ``name`` (a dynamic one) for a whole evaluation: ``None`` for a learned one
    without a model (its runs then refuse, naming it)."""
    if planner_spec(name).needs_model and model is None:
        return None
    return make_moving_planner(
        name,
        model,
        corner_cutting=corner_cutting,
        steps_per_side=steps_per_side,
        known=known,
        settings=settings,
    )


def format_dynamic(evaluation: DynamicEvaluation) -> str:
    """The per-planner summary as a text table (beside the collisions, the share of a learned
    planner's steps whose first choice its shield refused)."""

    def pct(v: float | None) -> str:
        return "-" if v is None else f"{100 * v:.1f}%"

    def num(v: float | None, fmt: str) -> str:
        return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, fmt)

    impossible = evaluation.impossible
    lines = [
        f"{evaluation.map}: {len(evaluation.pairs)} runs among moving obstacles",
        f"{'planner':13} {'success':>8} {'possible':>8} {'collisions':>10} {'vetoes':>6} "
        f"{'extra len':>9} {'len/A*':>7} "
        f"{'replans':>7} {'waits':>6} {'steps':>6} {'seen':>6}",
    ]
    for name, s in evaluation.summary().items():
        lines.append(
            f"{name:13} {100 * s['success_rate']:>7.1f}% {pct(s['success_rate_possible']):>8} "
            f"{s['collisions']:>10} "
            f"{pct(s.get('shield_vetoes', {}).get('share')):>6} "
            f"{num(s['extra_length_mean'], '.2f'):>9} {num(s['length_ratio_mean'], '.3f'):>7} "
            f"{num(s['replans_mean'], '.2f'):>7} {num(s['waits_mean'], '.2f'):>6} "
            f"{num(s['steps_mean'], '.1f'):>6} {pct(s.get('seen_mean')):>6}"
        )
    if impossible:
        shown = ", ".join(map(str, impossible[:10])) + (", ..." if len(impossible) > 10 else "")
        lines.append(
            f"{len(impossible)} of {len(evaluation.pairs)} pairs proven impossible (an obstacle alone "
            f"blocks the only way for ever): {shown}; 'possible' is the success on the others"
        )
    return "\n".join(lines)
