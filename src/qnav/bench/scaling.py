"""``qnav bench scaling``: how training and planning grow with the map, from 16x16 to 512x512.

For each side, on a seeded random field (density 0.2, the largest free region kept, so any two
free cells are joined), measured in one run:

- **training rate**: steps per second of the compiled Q-learning loop with random start/goal
  and convergence switched off, for about ``steps`` steps (the episode count calibrated on a
  short probe, as in ``qnav bench train``);
- **peak memory**: the peak traced allocation (``tracemalloc``) of that same run, in MiB, and
  the size of the Q-table it grew, in states;
- **episodes to converge**: Q-learning with the default settings from one seeded random joined
  start to its goal (``start_goal="fixed"``), capped at ``episodes``; a run that hit the cap is
  reported as capped, never as converged. One pair per side, so the count swings with that
  pair's distance (reported beside it);
- **plan time**: mean seconds per plan of A* and of the ``qlearning``, ``hybrid`` and ``ann``
  planners over ``pairs`` seeded random pairs, the learned ones from a model made by
  :func:`~qnav.planners.pipeline.run_pipeline` on that map with a small fast configuration (random
  start/goal for about ``pipeline_steps`` steps, 2 hybrid cycles, 50 network epochs). Each
  planner plans one pair before the timed ones, so compiling and per-map setup are not counted.
  The learned planners' times include their failures (a loop or the step budget), so their
  success rates are reported beside them.

Each quantity's growth exponent is fitted by least squares on log-log (``scipy.stats.linregress``)
against the side and against the number of cells (side squared: the slope and its standard error
halve, R-squared is the same). The slope's standard error comes with it; it needs three points or
more (two points fit exactly and leave no residual to estimate it: NaN).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy import stats as sps

from qnav.bench.scaling_sides import DEFAULT_SIDES as DEFAULT_SIDES
from qnav.bench.scaling_sides import check_sides as check_sides
from qnav.bench.train import timed_then_traced
from qnav.errors import ArgumentError
from qnav.evaluate.compare import evaluate, random_pairs
from qnav.learn.network import NetworkConfig
from qnav.learn.qlearning import QLearningConfig, TrainConfig, train
from qnav.planners.pipeline import HybridConfig, run_pipeline
from qnav.planners.registry import make_planner
from qnav.world.generators.random_field import random_field
from qnav.world.grid import Grid

DENSITY = 0.2
PLANNERS = ("astar", "qlearning", "hybrid", "ann")


@dataclass
class PlanTiming:
    """One planner's mean time per plan on one map."""

    planner: str
    seconds_per_plan: float
    success_rate: float


@dataclass
class SizeResult:
    """Every figure measured on one map side."""

    side: int
    cells: int
    free_cells: int
    # the training-rate run
    steps: int
    train_seconds: float
    peak_mb: float
    states: int
    # episodes to converge
    episodes: int
    converged: bool
    episode_cap: int
    converge_seconds: float
    converge_distance: float  # A*'s length of the convergence run's start/goal (one pair: noisy)
    # plan time
    pairs: int
    plans: list[PlanTiming] = field(default_factory=list)
    pipeline_episodes: int = 0
    pipeline_seconds: float = 0.0
    seconds: float = 0.0  # wall time of this side, all measurements

    @property
    def steps_per_second(self) -> float:
        return self.steps / self.train_seconds if self.train_seconds > 0 else float("nan")

    @property
    def capped(self) -> bool:
        """True when the convergence run stopped at the episode cap without converging."""
        return not self.converged

    def plan(self, planner: str) -> PlanTiming | None:
        return next((p for p in self.plans if p.planner == planner), None)

    def to_dict(self) -> dict[str, object]:
        return {
            **dataclasses.asdict(self),
            "steps_per_second": self.steps_per_second,
            "capped": self.capped,
        }


@dataclass
class Fit:
    """A least-squares line through log(value) against log(side) or log(cells): value ~ x**slope.

    ``slope_stderr`` and ``intercept_stderr`` are ``scipy.stats.linregress``'s standard errors
    (NaN with two points).
    """

    quantity: str
    against: str  # "side" or "cells"
    slope: float
    intercept: float  # natural log of the prefactor
    r2: float
    points: int
    note: str = ""
    slope_stderr: float = math.nan
    intercept_stderr: float = math.nan

    def predict(self, x: np.ndarray | float) -> np.ndarray:
        return np.exp(self.intercept) * np.asarray(x, dtype=float) ** self.slope


@dataclass
class ScalingResult:
    """All sides, the fitted exponents and what the run was asked to do."""

    sides: list[int]
    steps: int
    episode_cap: int
    pairs: int
    seed: int
    sizes: list[SizeResult]
    fits: list[Fit]
    seconds: float

    def fit(self, quantity: str, against: str = "side") -> Fit | None:
        return next((f for f in self.fits if f.quantity == quantity and f.against == against), None)

    def to_dict(self) -> dict[str, object]:
        return {
            "sides": self.sides,
            "steps": self.steps,
            "episode_cap": self.episode_cap,
            "pairs": self.pairs,
            "seed": self.seed,
            "seconds": self.seconds,
            "sizes": [s.to_dict() for s in self.sizes],
            "fits": [dataclasses.asdict(f) for f in self.fits],
        }


def scaling_map(side: int, seed: int = 0) -> Grid:
    """The seeded random field of one side."""
    return random_field(side, side, density=DENSITY, seed=seed, single_component=True)


def fit_loglog(quantity: str, against: str, x: Sequence[float], y: Sequence[float]) -> Fit:
    """``log y = slope * log x + intercept`` by ``scipy.stats.linregress`` over the finite positive
    points, with the slope's and intercept's standard errors."""
    xs, ys = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    ok = np.isfinite(xs) & np.isfinite(ys) & (xs > 0) & (ys > 0)
    lx, ly = np.log(xs[ok]), np.log(ys[ok])
    n = int(ok.sum())
    if n < 2 or np.ptp(lx) == 0:
        return Fit(quantity, against, math.nan, math.nan, math.nan, n, "fewer than two usable points")
    if np.ptp(ly) == 0:  # a flat line fits exactly (linregress leaves r undefined)
        exact = 0.0 if n > 2 else math.nan
        return Fit(quantity, against, 0.0, float(ly[0]), 1.0, n, "", exact, exact)
    res = sps.linregress(lx, ly)
    unknown = n == 2  # an exact fit through two points: no residual left to estimate the error
    return Fit(
        quantity,
        against,
        float(res.slope),
        float(res.intercept),
        float(res.rvalue) ** 2,
        n,
        "",
        math.nan if unknown else float(res.stderr),
        math.nan if unknown else float(res.intercept_stderr),
    )


def _rate_run(grid: Grid, steps: int, seed: int) -> tuple[int, float, float, int, float]:
    """The training-rate run: ``(steps, seconds, peak MiB, states, steps per episode)``."""
    learning = QLearningConfig(start_goal="random", patience=1 << 30, episodes=1 << 30)
    budget = learning.step_budget(grid)
    # A short probe for the mean episode length; at most about a tenth of the run's steps.
    probe_episodes = max(5, min(200, steps // (10 * budget)))
    probe = train(grid, TrainConfig(learning=dataclasses.replace(learning, episodes=probe_episodes)), seed)
    per_episode = max(1.0, probe.steps / probe.episodes)
    config = TrainConfig(learning=dataclasses.replace(learning, episodes=max(4, round(steps / per_episode))))
    states = 0

    def run() -> tuple[int, float]:
        nonlocal states
        result = train(grid, config, seed=seed)
        states = result.states
        return result.steps, result.seconds

    n, seconds, peak = timed_then_traced(run)
    return n, seconds, peak, states, per_episode


def bench_side(
    side: int,
    steps: int = 1_000_000,
    episodes: int = 20_000,
    pairs: int = 20,
    seed: int = 0,
    pipeline_steps: int | None = None,
    progress: Callable[[str], None] | None = None,
) -> SizeResult:
    """Every measurement on the ``side`` x ``side`` map. ``pipeline_steps`` (default
    ``steps // 5``) is about how many training steps the planners' model gets."""
    say = progress or (lambda _msg: None)
    t_side = time.perf_counter()
    grid = scaling_map(side, seed)
    free_cells = int(grid.free.sum())

    say(f"{side}x{side}: training rate")
    n, train_seconds, peak, states, per_episode = _rate_run(grid, steps, seed)

    say(f"{side}x{side}: episodes to converge")
    start, goal, _ = random_pairs(grid, 1, seed + 1)[0]
    fixed = TrainConfig(learning=QLearningConfig(start_goal="fixed", episodes=episodes))
    conv = train(grid, fixed, seed, start=start, goal=goal)
    distance = make_planner("astar").plan(grid, start, goal).length

    say(f"{side}x{side}: model for the planners")
    target = steps // 5 if pipeline_steps is None else pipeline_steps
    pipeline_episodes = max(20, round(target / per_episode))
    t0 = time.perf_counter()
    pipeline = run_pipeline(
        grid,
        TrainConfig(learning=QLearningConfig(start_goal="random", episodes=pipeline_episodes)),
        HybridConfig(max_cycles=2, network=NetworkConfig(epochs=50)),
        seed,
    )
    pipeline_seconds = time.perf_counter() - t0

    say(f"{side}x{side}: plan time")
    queries = random_pairs(grid, pairs, seed + 2)
    planners = [make_planner(name, pipeline.model) for name in PLANNERS]
    s0, g0, h0 = queries[0]
    for p in planners:  # compile and build per-map structures outside the timed plans
        p.plan(grid, s0, g0, h0)
    ev = evaluate(grid, planners, queries)
    plans = [
        PlanTiming(name, ev.summaries[name].seconds_per_plan, ev.summaries[name].success_rate)
        for name in PLANNERS
    ]
    return SizeResult(
        side=side,
        cells=side * side,
        free_cells=free_cells,
        steps=n,
        train_seconds=train_seconds,
        peak_mb=peak,
        states=states,
        episodes=conv.episodes,
        converged=bool(conv.converged),
        episode_cap=episodes,
        converge_seconds=conv.seconds,
        converge_distance=float(distance),
        pairs=len(queries),
        plans=plans,
        pipeline_episodes=pipeline.training.episodes,
        pipeline_seconds=pipeline_seconds,
        seconds=time.perf_counter() - t_side,
    )


def _quantities(sizes: Sequence[SizeResult]) -> dict[str, list[float]]:
    """Each fitted quantity's values, one per size."""
    out: dict[str, list[float]] = {
        "steps_per_second": [s.steps_per_second for s in sizes],
        "episodes": [float(s.episodes) for s in sizes],
    }
    for name in PLANNERS:
        out[f"plan_seconds_{name}"] = [
            p.seconds_per_plan if (p := s.plan(name)) is not None else math.nan for s in sizes
        ]
    out["peak_mb"] = [s.peak_mb for s in sizes]
    out["states"] = [float(s.states) for s in sizes]
    return out


def fit_all(sizes: Sequence[SizeResult]) -> list[Fit]:
    """Every quantity's exponent against the side and against the cells."""
    fits = []
    for quantity, values in _quantities(sizes).items():
        for against in ("side", "cells"):
            x = [float(s.side if against == "side" else s.cells) for s in sizes]
            f = fit_loglog(quantity, against, x, values)
            if quantity == "episodes":
                capped = sum(s.capped for s in sizes)
                if capped:
                    f.note = f"{capped} of {len(sizes)} points capped (lower bounds)"
            fits.append(f)
    return fits


def bench_scaling(
    sides: Sequence[int] = DEFAULT_SIDES,
    steps: int = 1_000_000,
    episodes: int = 20_000,
    pairs: int = 20,
    seed: int = 0,
    pipeline_steps: int | None = None,
    progress: Callable[[str], None] | None = None,
) -> ScalingResult:
    """:func:`bench_side` for each side, then the fitted exponents."""
    if steps < 1000:
        raise ArgumentError(f"--steps: {steps} must be at least 1000")
    if episodes < 1:
        raise ArgumentError(f"--episodes: {episodes} must be at least 1")
    if pairs < 1:
        raise ArgumentError(f"--pairs: {pairs} must be at least 1")
    if seed < 0:
        raise ArgumentError(f"--seed: {seed} must be >= 0")
    if pipeline_steps is not None and pipeline_steps < 1:
        raise ArgumentError(f"pipeline_steps: {pipeline_steps} must be at least 1")
    ordered = check_sides(sides)
    t0 = time.perf_counter()
    sizes = [bench_side(s, steps, episodes, pairs, seed, pipeline_steps, progress) for s in ordered]
    return ScalingResult(
        ordered, steps, episodes, pairs, seed, sizes, fit_all(sizes), time.perf_counter() - t0
    )
