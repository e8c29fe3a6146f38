"""The paper's pipeline (:func:`qnav.learn.hybrid.run_pipeline`) with its probe route driven by
the hybrid planner: what training callers use, so that learning itself knows no planner."""

from __future__ import annotations

from collections.abc import Callable, Sequence

from qnav.learn.hybrid import HybridConfig, PipelineResult
from qnav.learn.hybrid import run_pipeline as learn_pipeline
from qnav.learn.model import Model
from qnav.learn.qlearning import TrainConfig
from qnav.planners.learned import LearnedPlanner
from qnav.planners.result import PlanResult
from qnav.progress import Meter, meter_for
from qnav.world.grid import Cell, Grid

__all__ = ["HybridConfig", "PipelineResult", "hybrid_probe", "run_pipeline"]


def hybrid_probe(model: Model, grid: Grid, start: Cell, goal: Cell) -> PlanResult:
    """The probe route of a hybrid cycle: the hybrid planner from ``start`` (facing east) to ``goal``."""
    return LearnedPlanner(model, "hybrid").plan(grid, start, goal)


def run_pipeline(
    grids: Grid | Sequence[Grid],
    config: TrainConfig | None = None,
    hybrid: HybridConfig | None = None,
    seed: int = 0,
    *,
    start: Cell | None = None,
    goal: Cell | None = None,
    progress: Callable[[str], None] | None = None,
    meter: Meter | bool | None = None,
) -> PipelineResult:
    """:func:`qnav.learn.hybrid.run_pipeline` with :func:`hybrid_probe` as its probe route.

    Progress: by default ``INFO`` log records (stage starts and counts; show them with
    ``logging.basicConfig(level=logging.INFO)``); ``meter=True`` draws a bar on a terminal
    stderr, status lines on any other (:func:`~qnav.progress.meter_for`); or pass a meter."""
    chosen = meter_for(prefix="pipeline: ") if meter is True else meter or None
    return learn_pipeline(
        grids,
        config,
        hybrid,
        seed,
        probe_route=hybrid_probe,
        start=start,
        goal=goal,
        progress=progress,
        meter=chosen,
    )
