"""Every planner on every start/goal pair, measured against A* on the same pair.

Per planner: success rate, mean and median ratio of path length to A*'s (over the pairs the
planner solved; in metres too on a map with a resolution), turns, steps, collisions, wall time
per plan (:func:`~qnav.evaluate.timing.timed_plan`, as ``qnav bench plan`` times it), and why
the failures failed; for
the learned planners (and ``global-local``) also who decided the steps and the shield's vetoes,
pooled over every pair's steps, solved or not (:class:`~qnav.planners.result.Decisions`).
Pairs come from a ``.scen`` file or are drawn (joined, seeded); each pair also gets a seeded
start heading, the same for every planner.
"""

from __future__ import annotations

import math
import statistics
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from qnav.errors import ArgumentError
from qnav.evaluate.timing import timed_plan, warm_up
from qnav.planners.registry import Planner, SearchPlanner
from qnav.planners.result import Decisions, PlanResult
from qnav.world.components import free_regions
from qnav.world.grid import Cell, Grid

Pair = tuple[Cell, Cell, int]  # start, goal, start heading


#: The most start/goal pairs one evaluation draws (each is planned by every planner).
MAX_PAIRS = 100_000
#: The largest seed of the pairs (numpy takes any integer >= 0; results tables hold int64).
MAX_SEED = 2**63 - 1


def random_pairs(grid: Grid, n: int, seed: int = 0, corner_cutting: bool = False) -> list[Pair]:
    """``n`` seeded start/goal pairs of distinct joined free cells, each with a start heading."""
    if n < 1:
        raise ArgumentError(f"--pairs: {n} must be at least 1")
    if n > MAX_PAIRS:
        raise ArgumentError(f"--pairs: {n} is more than the limit of {MAX_PAIRS}")
    if not 0 <= seed <= MAX_SEED:
        raise ArgumentError(f"--seed: {seed} must be in 0..{MAX_SEED}")
    labels, _ = free_regions(grid.free, corner_cutting)
    cells = grid.free_cells()
    sizes = np.bincount(labels.ravel())
    ok = sizes[labels[cells[:, 1], cells[:, 0]]] >= 2
    cells = cells[ok]
    if len(cells) == 0:
        raise ArgumentError(f"map {grid.name}: no two free cells are joined, so no pair can be drawn")
    rng = np.random.default_rng(seed)
    out: list[Pair] = []
    while len(out) < n:
        a = cells[rng.integers(len(cells))]
        same = cells[labels[cells[:, 1], cells[:, 0]] == labels[a[1], a[0]]]
        b = same[rng.integers(len(same))]
        if (a == b).all():
            continue
        out.append(((int(a[0]), int(a[1])), (int(b[0]), int(b[1])), int(rng.integers(8))))
    return out


@dataclass
class PlannerSummary:
    """One planner's figures over all pairs."""

    planner: str
    pairs: int
    successes: int = 0
    length_ratio_mean: float | None = None
    length_ratio_median: float | None = None
    length_median: float | None = None  # cells, over the solved pairs
    length_m: float | None = None  # the same median in metres (maps with a resolution)
    astar_length_m: float | None = None  # A*'s median in metres over the same pairs
    turns_mean: float | None = None
    steps_mean: float | None = None
    collisions: int = 0
    seconds_per_plan: float = 0.0  # mean wall time of plan() per pair
    failures: dict[str, int] = field(default_factory=dict)
    decisions: Decisions | None = None  # summed over every pair (None: a planner without any)
    replans_mean: float = 0.0  # over every pair (a re-planning planner's repairs, else 0)
    seen_mean: float | None = None  # share of the free cells sensed, over every pair (known sensed)

    @property
    def success_rate(self) -> float:
        return self.successes / self.pairs if self.pairs else float("nan")

    def to_dict(self) -> dict[str, object]:
        return {
            "planner": self.planner,
            "pairs": self.pairs,
            "successes": self.successes,
            "success_rate": self.success_rate,
            "length_ratio_mean": self.length_ratio_mean,
            "length_ratio_median": self.length_ratio_median,
            "length_median": self.length_median,
            "length_m": self.length_m,
            "astar_length_m": self.astar_length_m,
            "turns_mean": self.turns_mean,
            "steps_mean": self.steps_mean,
            "collisions": self.collisions,
            "seconds_per_plan": self.seconds_per_plan,
            "failures": self.failures,
            "replans_mean": self.replans_mean,
            "seen_mean": self.seen_mean,
            **({} if self.decisions is None else self.decisions.to_dict()),
        }


@dataclass
class Evaluation:
    """All planners on one map. ``results[name][i]`` is planner ``name`` on ``pairs[i]``, and
    ``seconds[name][i]`` the wall time of that plan."""

    map: str
    pairs: list[Pair]
    results: dict[str, list[PlanResult]]
    reference: list[PlanResult]
    summaries: dict[str, PlannerSummary]
    resolution: float | None = None  # metres per cell (ROS maps), else None
    seconds: dict[str, list[float]] = field(default_factory=dict)

    def to_dict(self) -> dict[str, object]:
        return {
            "map": self.map,
            "pairs": len(self.pairs),
            "resolution": self.resolution,
            "planners": {k: v.to_dict() for k, v in self.summaries.items()},
        }


def _summarise(
    name: str,
    results: Sequence[PlanResult],
    reference: Sequence[PlanResult],
    seconds: Sequence[float],
    resolution: float | None,
) -> PlannerSummary:
    s = PlannerSummary(name, len(results))
    s.seconds_per_plan = float(np.mean(seconds)) if len(seconds) else 0.0
    ratios, turns, steps, lengths, optima = [], [], [], [], []
    reasons: Counter[str] = Counter()
    for r, ref in zip(results, reference, strict=True):
        s.collisions += r.collisions
        if r.decisions is not None:
            s.decisions = r.decisions if s.decisions is None else s.decisions + r.decisions
        if r.success:
            s.successes += 1
            lengths.append(r.length)
            if ref.success:
                optima.append(ref.length)
            if ref.success and ref.length > 0:
                ratios.append(r.length / ref.length)
            turns.append(r.turns)
            steps.append(r.steps)
        else:
            reasons[r.reason.split(":")[0] or "failed"] += 1
    if ratios:
        s.length_ratio_mean = float(np.mean(ratios))
        s.length_ratio_median = float(statistics.median(ratios))
    if turns:
        s.turns_mean = float(np.mean(turns))
        s.steps_mean = float(np.mean(steps))
    if lengths:
        s.length_median = float(statistics.median(lengths))
        if resolution is not None:
            s.length_m = s.length_median * resolution
            s.astar_length_m = float(statistics.median(optima)) * resolution if optima else None
    s.failures = dict(reasons)
    s.replans_mean = float(np.mean([r.replans for r in results])) if results else 0.0
    seen = [r.seen for r in results if r.seen is not None]
    s.seen_mean = float(np.mean(seen)) if seen else None
    return s


def evaluate(
    grid: Grid,
    planners: Sequence[Planner],
    pairs: Sequence[Pair],
    progress: Callable[[int], None] | None = None,
) -> Evaluation:
    """Plan every pair with every planner (interleaved: all planners on one pair, then the next)
    and with A* (the yardstick), timing each plan. Each planner first plans once on a small map
    (:func:`~qnav.evaluate.timing.warm_up`), so no timed plan pays for compiling or for loading
    compiled code from the cache."""
    astar = SearchPlanner("astar")
    reference = [astar.plan(grid, s, g, h) for s, g, h in pairs]
    for p in planners:
        warm_up(p)
    results: dict[str, list[PlanResult]] = {p.name: [] for p in planners}
    seconds: dict[str, list[float]] = {p.name: [] for p in planners}
    for i, (s, g, h) in enumerate(pairs):
        for p in planners:
            result, took = timed_plan(p, grid, s, g, h)
            results[p.name].append(result)
            seconds[p.name].append(took)
        if progress:
            progress(i + 1)
    res = grid.resolution
    summaries = {name: _summarise(name, rs, reference, seconds[name], res) for name, rs in results.items()}
    return Evaluation(grid.name, list(pairs), results, reference, summaries, res, seconds)


def decision_columns(d: Decisions | None) -> str:
    """The shield's veto rate and who decided (shares of the steps) as table cells: ``vetoes``,
    ``table``, ``net``, ``rule``, ``escape``, ``route`` (``-`` where a planner has none)."""

    def pct(v: float | None) -> str:
        return "-" if v is None else f"{100 * v:.1f}%"

    shares = {} if d is None else d.shares()
    cells = [pct(None if d is None else d.veto_share())]
    cells += [pct(shares.get(k)) for k in ("table", "network", "rule", "escape", "route")]
    return " ".join(f"{c:>6}" for c in cells)


#: The header of :func:`decision_columns`.
DECISION_HEADER = " ".join(f"{h:>6}" for h in ("vetoes", "table", "net", "rule", "escape", "route"))


def format_table(evaluation: Evaluation) -> str:
    """The summaries as a text table: beside the collisions (0 for every shielded planner, the
    shield's guarantee) the share of steps whose first choice the shield refused, then who
    decided the steps; on a map with a resolution also the median lengths in metres (the
    planner's and A*'s over the pairs the planner solved); where a planner sensed the map, its
    mean replans and share of the free cells seen."""
    metres = evaluation.resolution is not None
    sensed = any(s.seen_mean is not None for s in evaluation.summaries.values())
    head = (
        f"{'planner':12} {'success':>9} {'len/A* mean':>11} {'median':>7} "
        + (f"{'median m':>9} {'A* m':>9} " if metres else "")
        + f"{'turns':>7} {'steps':>7} {'collisions':>10} {DECISION_HEADER} {'ms/plan':>8} "
        + (f"{'replans':>7} {'seen':>6} " if sensed else "")
        + " failures"
    )
    where = f" ({evaluation.resolution:g} m per cell)" if metres else ""
    lines = [f"{evaluation.map}{where}: {len(evaluation.pairs)} start/goal pairs", head]

    def num(v: float | None, fmt: str) -> str:
        return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, fmt)

    def seen(v: float | None) -> str:
        return "-" if v is None else f"{100 * v:.1f}%"

    for s in evaluation.summaries.values():
        fails = ", ".join(f"{k} {v}" for k, v in sorted(s.failures.items())) or "-"
        lines.append(
            f"{s.planner:12} {s.successes:>4}/{s.pairs:<4} {num(s.length_ratio_mean, '.3f'):>11} "
            f"{num(s.length_ratio_median, '.3f'):>7} "
            + (f"{num(s.length_m, '.2f'):>9} {num(s.astar_length_m, '.2f'):>9} " if metres else "")
            + f"{num(s.turns_mean, '.1f'):>7} "
            f"{num(s.steps_mean, '.1f'):>7} "
            f"{s.collisions:>10} {decision_columns(s.decisions)} {s.seconds_per_plan * 1000:>8.2f} "
            + (f"{s.replans_mean:>7.2f} {seen(s.seen_mean):>6} " if sensed else "")
            + f" {fails}"
        )
    return "\n".join(lines)
