"""``qnav bench plan``: the per-plan wall time of the learned planners as ratios to A*'s on the
same queries, measured in the same run.

Every planner plans the same joined start/goal pairs, drawn at least a quarter of the map's
larger side apart (Euclidean). After a warm-up (every planner plans the first pairs, so every
compiled function is compiled and every per-map set-up is done), the pairs are timed round
robin: all planners on one pair, then the next, the planner that goes first turning with the
pair, so a slow phase of a shared machine falls on all of them alike; each pair goes round
``rounds`` times and its fastest plan counts (a plan is deterministic: the rounds differ only by
what else the machine did). Each plan is timed by :func:`~qnav.evaluate.timing.timed_plan`,
as ``qnav evaluate``'s ``seconds_per_plan`` is. A ratio is a planner's time over A*'s (median
over median, mean over mean): absolute times say little about a shared machine, the ratios say
how the planners compare.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass

import numpy as np

from qnav.errors import ArgumentError
from qnav.evaluate.compare import Pair, random_pairs
from qnav.evaluate.timing import timed_plan
from qnav.learn.model import Model
from qnav.planners.registry import make_planner
from qnav.world.grid import Grid

#: The planners timed, A* (the yardstick) first.
BENCH_PLANNERS = ("astar", "hybrid", "global-local", "rule")
#: The default map: a random field of this side and obstacle density.
DEFAULT_SIDE, DEFAULT_DENSITY = 256, 0.2
#: Pairs lie at least this share of the map's larger side apart.
MIN_APART = 0.25
#: Pairs planned (untimed) by every planner before the timing.
WARMUP_PAIRS = 3
#: Candidate pairs drawn per pair wanted before the draw gives up.
_DRAWS_PER_PAIR = 50


@dataclass(frozen=True)
class PlanTiming:
    """One planner's times over the pairs (each pair's fastest round): milliseconds per plan, its
    successes, and the ratios of its median and mean to A*'s in the same run."""

    planner: str
    plans: int
    successes: int
    median_ms: float
    mean_ms: float
    ratio_median: float
    ratio_mean: float

    @property
    def success_rate(self) -> float:
        return self.successes / self.plans if self.plans else math.nan


@dataclass(frozen=True)
class PlanBench:
    """A whole run: the map, the pairs' count and seed, and one :class:`PlanTiming` per planner."""

    map: str
    width: int
    height: int
    pairs: int
    seed: int
    rounds: int
    timings: tuple[PlanTiming, ...]

    def to_dict(self) -> dict[str, object]:
        return {
            "map": self.map,
            "size": f"{self.width}x{self.height}",
            "pairs": self.pairs,
            "seed": self.seed,
            "rounds": self.rounds,
            "warmup_pairs": WARMUP_PAIRS,
            "planners": {t.planner: {**asdict(t), "success_rate": t.success_rate} for t in self.timings},
        }


def far_pairs(grid: Grid, n: int, seed: int, corner_cutting: bool = False) -> list[Pair]:
    """``n`` seeded joined pairs (with start headings) at least :data:`MIN_APART` of the map's
    larger side apart; :class:`ArgumentError` if the map has too few such pairs to find."""
    apart = MIN_APART * max(grid.width, grid.height)
    drawn = random_pairs(grid, min(n * _DRAWS_PER_PAIR, 100_000), seed, corner_cutting)
    out = [p for p in drawn if math.dist(p[0], p[1]) >= apart][:n]
    if len(out) < n:
        raise ArgumentError(
            f"map {grid.name}: found {len(out)} of {n} joined pairs at least {apart:g} cells apart"
        )
    return out


def bench_plan(
    grid: Grid,
    model: Model,
    pairs: Sequence[Pair],
    planners: Sequence[str] = BENCH_PLANNERS,
    progress: Callable[[int], None] | None = None,
    seed: int = 0,
    rounds: int = 3,
) -> PlanBench:
    """Time every planner on every pair, the fastest of ``rounds`` (see the module docstring);
    ``planners`` must hold ``astar``, the yardstick; ``progress(i)`` after each timed pair;
    ``seed``, the pairs' seed, is recorded."""
    if "astar" not in planners:
        raise ArgumentError("the plan benchmark needs astar among its planners (the ratios are to it)")
    if not pairs:
        raise ArgumentError("--pairs: the plan benchmark needs at least one pair")
    if rounds < 1:
        raise ArgumentError(f"--rounds: {rounds} must be at least 1")
    made = [make_planner(name, model) for name in planners]
    for s, g, h in pairs[:WARMUP_PAIRS]:
        for p in made:
            p.plan(grid, s, g, h)
    seconds: dict[str, list[float]] = {p.name: [] for p in made}
    solved = dict.fromkeys(seconds, 0)
    for i, (s, g, h) in enumerate(pairs):
        fastest = dict.fromkeys(seconds, math.inf)
        for r in range(rounds):
            for k in range(len(made)):
                p = made[(i + r + k) % len(made)]
                result, took = timed_plan(p, grid, s, g, h)
                fastest[p.name] = min(fastest[p.name], took)
                solved[p.name] += result.success if r == 0 else 0
        for name, took in fastest.items():
            seconds[name].append(took)
        if progress:
            progress(i + 1)
    ref_median, ref_mean = statistics.median(seconds["astar"]), float(np.mean(seconds["astar"]))
    timings = []
    for name in planners:
        median, mean = statistics.median(seconds[name]), float(np.mean(seconds[name]))
        ratios = (median / ref_median, mean / ref_mean)
        timings.append(PlanTiming(name, len(pairs), solved[name], 1e3 * median, 1e3 * mean, *ratios))
    return PlanBench(grid.name, grid.width, grid.height, len(pairs), seed, rounds, tuple(timings))


def format_plan_bench(bench: PlanBench) -> str:
    """The run as a text table, one row per planner."""
    lines = [
        f"{bench.map} ({bench.width}x{bench.height}): {bench.pairs} pairs, timed round robin after "
        f"{WARMUP_PAIRS} warm-up pairs, the fastest of {bench.rounds} rounds per pair",
        f"{'planner':14} {'median ms':>10} {'mean ms':>9} {'success':>9} "
        f"{'x A* median':>12} {'x A* mean':>10}",
    ]
    for t in bench.timings:
        lines.append(
            f"{t.planner:14} {t.median_ms:>10.3f} {t.mean_ms:>9.3f} {t.successes:>4}/{t.plans:<4} "
            f"{t.ratio_median:>11.2f}x {t.ratio_mean:>9.2f}x"
        )
    return "\n".join(lines)
