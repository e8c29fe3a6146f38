"""Planners against moving obstacles: one robot action per time step, on a seeded schedule.

Every robot starts on the schedule's start with the same heading and acts once per step (a move,
a turn of 45 or 90 degrees or a reverse, or a wait), then the obstacles take their step
(:class:`~qnav.world.obstacles.ObstacleWorld`; they never move onto the robot). A robot senses
the obstacles only through its 5x5 window.

- ``hybrid`` (and ``qlearning``, ``ann``): the learned planner closed-loop, exactly as
  :meth:`~qnav.planners.learned.LearnedPlanner.plan` drives it but in the current world: each
  step it senses its window, the SCP shield masks the moves into what it senses, and it ranks
  the rest (:meth:`~qnav.planners.learned.LearnedPlanner.ranking`). Loops are a pose entered
  more than ``max_revisits`` times *with the same window* (a reactive robot that meets the same
  situation again does the same thing; one that waits while obstacles pass does not loop). The
  window of an entered pose is taken in the world the robot acted in (before the obstacles take
  their step), both when a pose is counted and when the robot looks for an action leading
  somewhere new.
- ``astar-replan``: A* on what it knows (the static map plus the obstacles it has sensed; its
  window overwrites what it knew of those 25 cells every step). It follows its path; whenever
  the move to its next cell is blocked in what it senses (the cell, or a side cell of a diagonal
  step), it plans again from where it stands. When no path exists it forgets the obstacles
  outside its window and tries again, and failing that waits a step and retries, up to
  ``wait_budget`` waits in a row.
- ``astar-once``: its first plan (the same first plan as ``astar-replan``), followed blindly;
  the first move into an obstacle is a collision and ends the run. While it has no first plan
  (an obstacle in its window closes every path) it waits and retries, as ``astar-replan`` does.

Both A* robots turn as the learned robot does (one step per 45 or 90 degree turn, two for 135:
:func:`~qnav.robot.motion.turn_actions`), so the step counts compare. Every run has the same
step budget (``steps_per_side * (width + height)``, as the learned planners; 4 by default;
:func:`evaluate_dynamic` gives every robot the same one). Per run:
success, collisions, length (cells), its excess over the static A* optimum, replans (A*
searches after the first: one per step on which it planned again), waits, steps, turns and
the reason of a failure.
"""

from __future__ import annotations

import math
import time
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from qnav.env.live import LiveMaps
from qnav.errors import ArgumentError
from qnav.learn.dynamics import allowed, sense, transition
from qnav.learn.mapset import MapSet
from qnav.learn.model import Model
from qnav.learn.state import WINDOW_RADIUS, encode_sensed, features, goal_distance
from qnav.planners.astar import AStar
from qnav.planners.learned import PLANNER_NAMES, LearnedPlanner, Sensed
from qnav.robot.actions import Action
from qnav.robot.headings import N_HEADINGS, Heading, heading_towards
from qnav.robot.motion import DIAGONAL_COST, can_advance
from qnav.world.grid import Cell, Grid
from qnav.world.obstacles import ObstacleSchedule, ObstacleSpec

#: The planners compared on moving obstacles, and every name :func:`run_dynamic` accepts.
DYNAMIC_PLANNERS = ("hybrid", "astar-replan", "astar-once")
SEARCH_ROBOTS = ("astar-replan", "astar-once")
ALL_DYNAMIC = (*PLANNER_NAMES, *SEARCH_ROBOTS)

Pair = tuple[Cell, Cell, int]


@dataclass
class DynamicResult:
    """One run among moving obstacles.

    Attributes:
        planner: its name.
        success: reached the goal within the step budget without a collision.
        collisions: moves into an obstacle (0 for shielded planners; at most 1: it ends the run).
        length: cells driven (1 straight, sqrt 2 diagonal), also for a failed run.
        astar_length: the static map's A* optimum from start to goal.
        extra_length: ``length - astar_length`` on success, else ``None``.
        replans: A* searches after the first, one per step on which the robot planned again
            (``astar-replan``: its next move blocked, or no path yet; ``astar-once``: only while
            it waits for a first plan); 0 for the learned planners.
        waits: steps spent standing still (A* robots with no path).
        steps: actions executed (moves, turns and waits; the final stop not counted).
        turns: turn actions executed.
        reason: why it failed (``""`` on success): a tag, a colon, then details. The tags:
            ``collision`` (a move into an obstacle: ``astar-once`` driving blind, or a breach of
            the shield), ``loop`` (learned planners: a pose entered more than ``max_revisits``
            times with the same window), ``step budget`` (not arrived within the budget),
            ``blocked`` (A* robots: no path through what it knows for more than ``wait_budget``
            steps in a row) and ``not connected`` (no path on the static map at all).
        poses: ``(x, y, heading)`` at every time step, start first: ``steps + 1`` of them (a
            collision's step leaves the pose as it was).
        cells: the cells driven, start first.
        seconds: wall time of the run.
    """

    planner: str
    success: bool
    collisions: int = 0
    length: float = 0.0
    astar_length: float = math.inf
    extra_length: float | None = None
    replans: int = 0
    waits: int = 0
    steps: int = 0
    turns: int = 0
    reason: str = ""
    poses: list[tuple[int, int, int]] = field(default_factory=list)
    cells: list[Cell] = field(default_factory=list)
    seconds: float = 0.0

    @property
    def length_ratio(self) -> float | None:
        """``length / astar_length`` on success, else ``None``."""
        if not self.success or not self.astar_length or not math.isfinite(self.astar_length):
            return None
        return self.length / self.astar_length

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dictionary (poses and cells as lists)."""
        return {
            "planner": self.planner,
            "success": self.success,
            "collisions": self.collisions,
            "length": self.length,
            "astar_length": None if math.isinf(self.astar_length) else self.astar_length,
            "extra_length": self.extra_length,
            "length_ratio": self.length_ratio,
            "replans": self.replans,
            "waits": self.waits,
            "steps": self.steps,
            "turns": self.turns,
            "reason": self.reason,
            "poses": [list(p) for p in self.poses],
            "path": [list(c) for c in self.cells],
            "seconds": self.seconds,
        }


def default_budget(grid: Grid, steps_per_side: int = 4) -> int:
    """The step budget of a run: ``steps_per_side * (width + height)``, the learned planners'."""
    return steps_per_side * (grid.width + grid.height)


def _finish(res: DynamicResult, astar_length: float, reason: str, t0: float) -> DynamicResult:
    res.astar_length = astar_length
    res.reason = reason
    res.success = not reason
    extra = res.length - astar_length if res.success and math.isfinite(astar_length) else None
    res.extra_length = None if extra is None else (0.0 if abs(extra) < 1e-9 else extra)  # float dust
    res.seconds = time.perf_counter() - t0
    return res


def _static_optimum(schedule: ObstacleSchedule, corner_cutting: bool = False) -> float:
    """The static map's A* length from start to goal under the robots' corner rule."""
    return AStar(schedule.grid, corner_cutting=corner_cutting).plan(schedule.start, schedule.goal).length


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


# -- the learned robot -------------------------------------------------------------------------


def run_learned(
    planner: LearnedPlanner,
    schedule: ObstacleSchedule,
    heading: int = 0,
    max_steps: int | None = None,
    astar_length: float | None = None,
) -> DynamicResult:
    """Drive ``planner`` (hybrid, qlearning or ann) on ``schedule``, one action per step (budget:
    ``max_steps``, else the planner's ``steps_per_side`` budget); the reference ``astar_length``
    defaults to the static A* under the model's corner rule."""
    t0 = time.perf_counter()
    grid = schedule.grid
    cfg = planner.model.config
    cc = cfg.learning.corner_cutting
    maps = MapSet.build([grid], cc)
    live = LiveMaps(maps, schedule, cc)
    kind, de, ae = cfg.state.arrays()
    rp = cfg.reward.array()
    w, h_ = grid.width, grid.height
    budget = max_steps if max_steps is not None else default_budget(grid, planner.steps_per_side)
    (x, y), (gx, gy), h = schedule.start, schedule.goal, int(heading) % N_HEADINGS
    res = DynamicResult(planner.name, False, poses=[(x, y, h)], cells=[(x, y)])
    ref = _static_optimum(schedule, cc) if astar_length is None else astar_length
    key, rel, phi = sense(live.windows, 0, w, h_, x, y, h, gx, gy, kind, de, ae, rp)
    visits = Counter({(x, y, h, int(live.windows[y * w + x])): 1})
    while True:
        if (x, y) == (gx, gy):
            return _finish(res, ref, "", t0)
        if res.steps >= budget:
            return _finish(res, ref, f"step budget: {budget} steps without reaching the goal", t0)
        mask = int(allowed(live.moves, 0, w, x, y, h, rel, True))
        window = live.windows[y * w + x]
        paper_key = (
            key
            if kind == 0
            else encode_sensed(0, window, x, y, h, gx, gy, w, h_, rel, goal_distance(x, y, gx, gy), de, ae)
        )
        ranked, _ = planner.ranking(Sensed(int(key), features(int(paper_key)), mask, float(rel)))
        moves, windows = live.moves, live.windows
        outs = [
            (a, transition(moves, windows, 0, w, h_, x, y, h, a, gx, gy, phi, kind, de, ae, rp, 1.0))
            for a in ranked
        ]

        def seen(out: tuple[Any, ...]) -> int:
            x2, y2 = int(out[0]), int(out[1])
            return visits[(x2, y2, int(out[2]), int(live.windows[y2 * w + x2]))]

        fresh = [ao for ao in outs if seen(ao[1]) == 0]
        choice, out = fresh[0] if fresh else min(outs, key=lambda ao: seen(ao[1]))
        x2, y2, h2, moved, hit, _reached, key, rel, phi, _r = out
        res.steps += 1
        if hit:  # the shield's promise; counted (and the run ended) rather than hidden
            res.collisions += 1
            res.poses.append((x, y, h))  # the crash took its step; the robot stayed put
            return _finish(res, ref, f"collision: forward from {(x, y, Heading(h).name.lower())}", t0)
        x, y, h = int(x2), int(y2), int(h2)
        res.length += float(moved)
        res.turns += choice != Action.FORWARD
        state = (x, y, h, int(live.windows[y * w + x]))  # the window seen() judged it by
        if live.advance((x, y)).size:  # the obstacles moved: sense the new world
            key, rel, phi = sense(live.windows, 0, w, h_, x, y, h, gx, gy, kind, de, ae, rp)
        res.poses.append((x, y, h))
        if (x, y) != res.cells[-1]:
            res.cells.append((x, y))
        visits[state] += 1
        if visits[state] > planner.max_revisits:
            return _finish(
                res, ref, f"loop: pose {(x, y, Heading(h).name.lower())} entered {visits[state]} times", t0
            )


# -- the A* robots -----------------------------------------------------------------------------


def turn_toward(heading: int, want: int) -> Action:
    """The one turn that brings ``heading`` nearest to ``want`` (135 degrees: the 90-degree turn
    first, then the 45), so a robot needs :func:`~qnav.robot.motion.turn_actions` of them."""
    d = (int(want) - int(heading)) % N_HEADINGS
    return (
        Action.FORWARD,  # d = 0: nothing to turn
        Action.LEFT45,
        Action.LEFT90,
        Action.LEFT90,
        Action.REVERSE,
        Action.RIGHT90,
        Action.RIGHT90,
        Action.RIGHT45,
    )[d]


def _heading(x: int, y: int, cell: Cell) -> int:
    """The heading from ``(x, y)`` toward the neighbouring ``cell``."""
    return int(heading_towards(cell[0] - x, cell[1] - y))


def _sense_window(known: np.ndarray, world: np.ndarray, x: int, y: int) -> None:
    """Copy what the 5x5 window around ``(x, y)`` shows of ``world`` into ``known``."""
    r = WINDOW_RADIUS
    h, w = world.shape
    sl = (slice(max(0, y - r), min(h, y + r + 1)), slice(max(0, x - r), min(w, x + r + 1)))
    known[sl] = world[sl]


def run_astar(
    schedule: ObstacleSchedule,
    heading: int = 0,
    *,
    replan: bool = True,
    max_steps: int | None = None,
    wait_budget: int | None = None,
    astar_length: float | None = None,
    corner_cutting: bool = False,
    steps_per_side: int = 4,
) -> DynamicResult:
    """An A* robot on ``schedule``: ``astar-replan`` (``replan=True``) or ``astar-once``.

    ``max_steps``: the step budget (default :func:`default_budget` with ``steps_per_side``).
    ``wait_budget``: waits in a row allowed when no path exists (default: 4 ticks of obstacle
    motion, at least 8 steps). ``astar_length``: the reference (default: the static A* under
    ``corner_cutting``).
    """
    t0 = time.perf_counter()
    name = "astar-replan" if replan else "astar-once"
    grid = schedule.grid
    budget = max_steps if max_steps is not None else default_budget(grid, steps_per_side)
    patience = wait_budget if wait_budget is not None else max(8, 4 * schedule.period)
    world = schedule.world()
    (x, y), goal, h = schedule.start, schedule.goal, int(heading) % N_HEADINGS
    res = DynamicResult(name, False, poses=[(x, y, h)], cells=[(x, y)])
    ref = _static_optimum(schedule, corner_cutting) if astar_length is None else astar_length
    if not math.isfinite(ref):  # no waiting opens a path the walls close
        return _finish(
            res, ref, f"not connected: no path from {schedule.start} to {goal} on the map {grid.name}", t0
        )
    known = grid.free.copy()
    searches = 0

    def search() -> list[Cell] | None:
        """A* from where the robot stands on what it knows; with no path, again on the static
        map plus its window only (what it remembered elsewhere may be gone)."""
        nonlocal known, searches
        searches += 1
        if searches > 1:  # the first search is the plan, not a replan
            res.replans += 1
        for attempt in range(2):
            if attempt:
                known = grid.free.copy()
                _sense_window(known, world.free, x, y)
            plan = AStar(grid.with_free(known.copy()), corner_cutting=corner_cutting).plan((x, y), goal)
            if plan.success:
                return plan.cells
        return None

    path: list[Cell] | None = None  # once it has one, astar-once keeps it for good
    i = 0  # the robot stands on path[i]
    waited = 0
    while (x, y) != goal:
        if res.steps >= budget:
            return _finish(res, ref, f"step budget: {budget} steps without reaching the goal", t0)
        _sense_window(known, world.free, x, y)
        nxt = None if path is None else path[i + 1]
        # No plan yet (or, re-planning, none last time), or a re-planner's next move is blocked.
        if nxt is None or (replan and not can_advance(world.free, x, y, _heading(x, y, nxt), corner_cutting)):
            path, i = search(), 0
            nxt = None if path is None else path[1]
        action = Action.STOP
        if nxt is not None:
            nx, ny = nxt
            want = _heading(x, y, nxt)
            action = Action.FORWARD if h == want else turn_toward(h, want)
        res.steps += 1
        if action == Action.FORWARD:
            if not can_advance(world.free, x, y, h, corner_cutting):
                res.collisions += 1
                res.poses.append((x, y, h))  # the crash took its step; the robot stayed put
                return _finish(res, ref, f"collision: forward from {(x, y)} into {(nx, ny)}", t0)
            res.length += DIAGONAL_COST if (nx != x and ny != y) else 1.0
            x, y, i = nx, ny, i + 1
            res.cells.append((x, y))
            waited = 0
        elif action == Action.STOP:
            res.waits += 1
            waited += 1
        else:
            h = (h + action.rotation) % N_HEADINGS
            res.turns += 1
            waited = 0
        world.step((x, y))
        res.poses.append((x, y, h))
        if waited > patience:
            return _finish(res, ref, f"blocked: no path for {waited} steps in a row", t0)
    return _finish(res, ref, "", t0)


# -- any planner, many pairs ---------------------------------------------------------------


def run_dynamic(
    name: str,
    schedule: ObstacleSchedule,
    heading: int = 0,
    *,
    model: Model | None = None,
    planner: LearnedPlanner | None = None,
    max_steps: int | None = None,
    astar_length: float | None = None,
    corner_cutting: bool | None = None,
    steps_per_side: int = 4,
) -> DynamicResult:
    """Run the planner called ``name`` (one of :data:`ALL_DYNAMIC`) on ``schedule``; learned
    planners need ``model`` (or a ready ``planner``). The budget is ``max_steps``, else
    ``steps_per_side * (width + height)`` for every kind of robot; the corner rule (of the A*
    robots and of the reference) is ``corner_cutting``, else the model's, else none."""
    if name in SEARCH_ROBOTS:
        return run_astar(
            schedule,
            heading,
            replan=name == "astar-replan",
            max_steps=max_steps,
            astar_length=astar_length,
            corner_cutting=_corner_rule(model if planner is None else planner.model, corner_cutting),
            steps_per_side=steps_per_side,
        )
    if name in PLANNER_NAMES:
        if planner is None:
            if model is None:
                raise ArgumentError(f"planner {name} needs a trained model")
            planner = LearnedPlanner(model, name, steps_per_side=steps_per_side)
        _corner_rule(planner.model, corner_cutting)  # a contrary rule is refused
        budget = max_steps if max_steps is not None else default_budget(schedule.grid, steps_per_side)
        return run_learned(planner, schedule, heading, budget, astar_length)
    raise ArgumentError(f"planner {name!r} is not one of {', '.join(ALL_DYNAMIC)}")


def schedule_seed(seed: int, pair: int) -> int:
    """The schedule seed of pair ``pair`` in a job seeded ``seed``."""
    return 1_000_003 * int(seed) + int(pair)


@dataclass
class DynamicEvaluation:
    """Planners on one map's pairs, each pair with its schedule: ``results[name][i]`` is planner
    ``name`` on ``pairs[i]`` among ``schedules[i]``."""

    map: str
    pairs: list[Pair]
    schedules: list[ObstacleSchedule]
    results: dict[str, list[DynamicResult]]

    def summary(self) -> dict[str, dict[str, Any]]:
        """Per planner: runs, success rate, collisions, mean extra length and length ratio (over
        successes), mean replans, waits and steps."""
        out = {}
        for name, rs in self.results.items():
            ok = [r for r in rs if r.success]
            out[name] = {
                "runs": len(rs),
                "success_rate": len(ok) / len(rs) if rs else math.nan,
                "collisions": sum(r.collisions for r in rs),
                "extra_length_mean": _mean([r.extra_length for r in ok]),
                "length_ratio_mean": _mean([r.length_ratio for r in ok]),
                "replans_mean": _mean([r.replans for r in rs]),
                "waits_mean": _mean([r.waits for r in rs]),
                "steps_mean": _mean([r.steps for r in ok]),
            }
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
) -> DynamicEvaluation:
    """Every planner on every pair, all of them on the same schedule per pair (drawn from
    :func:`schedule_seed` of ``seed`` and the pair's index), with the same step budget
    (``max_steps``, else ``steps_per_side * (width + height)``) and the same corner rule
    (``corner_cutting``, else the model's, else none), which the static A* reference follows."""
    unknown = [p for p in planners if p not in ALL_DYNAMIC]
    if unknown:
        raise ArgumentError(f"planner(s) {', '.join(unknown)} cannot run among moving obstacles")
    cc = _corner_rule(model, corner_cutting)
    budget = max_steps if max_steps is not None else default_budget(grid, steps_per_side)
    learned = {
        p: LearnedPlanner(model, p, steps_per_side=steps_per_side)
        for p in planners
        if p in PLANNER_NAMES and model is not None
    }
    schedules = []
    results: dict[str, list[DynamicResult]] = {p: [] for p in planners}
    for i, (s, g, h) in enumerate(pairs):
        schedule = obstacles.schedule(grid, s, g, schedule_seed(seed, i), route=AStar(grid).plan(s, g).cells)
        schedules.append(schedule)
        ref = _static_optimum(schedule, cc)
        for p in planners:
            results[p].append(
                run_dynamic(
                    p,
                    schedule,
                    h,
                    model=model,
                    planner=learned.get(p),
                    max_steps=budget,
                    astar_length=ref,
                    corner_cutting=cc,
                )
            )
        if progress:
            progress(i + 1)
    return DynamicEvaluation(grid.name, list(pairs), schedules, results)


def format_dynamic(evaluation: DynamicEvaluation) -> str:
    """The per-planner summary as a text table."""

    def num(v: float | None, fmt: str) -> str:
        return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, fmt)

    lines = [
        f"{evaluation.map}: {len(evaluation.pairs)} runs among moving obstacles",
        f"{'planner':13} {'success':>8} {'collisions':>10} {'extra len':>9} {'len/A*':>7} "
        f"{'replans':>7} {'waits':>6} {'steps':>6}",
    ]
    for name, s in evaluation.summary().items():
        lines.append(
            f"{name:13} {100 * s['success_rate']:>7.1f}% {s['collisions']:>10} "
            f"{num(s['extra_length_mean'], '.2f'):>9} {num(s['length_ratio_mean'], '.3f'):>7} "
            f"{num(s['replans_mean'], '.2f'):>7} {num(s['waits_mean'], '.2f'):>6} "
            f"{num(s['steps_mean'], '.1f'):>6}"
        )
    return "\n".join(lines)
