"""Training entry points: the paper's pipeline with its probe route driven by the hybrid planner
(:func:`run_pipeline`), and a whole training run from :class:`~qnav.learn.settings.TrainSettings`
(:func:`train_model`, what ``qnav train`` calls). Learning itself
(:func:`qnav.learn.hybrid.train_pipeline`) knows no planner; this module hands it one.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from qnav.errors import ArgumentError
from qnav.learn.config import RunConfig
from qnav.learn.hybrid import HybridConfig, PipelineResult, train_pipeline
from qnav.learn.model import Model
from qnav.learn.qlearning import QLearningConfig, TrainConfig, TrainResult, train
from qnav.learn.settings import TrainSettings, build_run_config
from qnav.planners.learned import LearnedPlanner
from qnav.planners.result import PlanResult
from qnav.progress import Meter, chosen_meter
from qnav.robot.map_arrays import MapSet
from qnav.world.grid import Cell, Grid

log = logging.getLogger(__name__)

__all__ = ["HybridConfig", "PipelineResult", "TrainRun", "hybrid_probe", "run_pipeline", "train_model"]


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
    """The paper's whole pipeline on ``grids``, all from ``seed``: Q-learning to convergence, the
    networks on the converged table, the hybrid cycles (each plans its probe route with the
    hybrid planner, :func:`hybrid_probe`) and the ANN-only network. See
    :func:`qnav.learn.hybrid.train_pipeline`.

    ``progress`` is told each stage's name as it starts. ``meter`` counts within the stages: by
    default as ``INFO`` log records (stage starts and counts; show them with
    ``logging.basicConfig(level=logging.INFO)``); ``meter=True`` draws a bar on a terminal
    stderr, status lines on any other (:func:`~qnav.progress.meter_for`); or pass a meter."""
    return train_pipeline(
        grids,
        config,
        hybrid,
        seed,
        probe_route=hybrid_probe,
        start=start,
        goal=goal,
        progress=progress,
        meter=None if meter is None else chosen_meter(meter, "pipeline: "),  # None: its own log
    )


@dataclass
class TrainRun:
    """What :func:`train_model` made: the model, the Q-learning's figures, and the pipeline's
    (``None`` for Q-learning alone)."""

    model: Model
    training: TrainResult
    pipeline: PipelineResult | None
    network: str

    def summary(self) -> dict[str, object]:
        """The figures ``qnav train --json`` prints (but ``preset``, ``model`` and ``maps``):
        the Q-learning's, and with the pipeline its agreements, label optimality and cycles."""
        out = self.training.summary()
        p = self.pipeline
        if p is not None:
            out |= {
                "agreement": {rule: a.train for rule, a in p.agreement.items()},
                "agreement_held_out": {rule: a.held_out for rule, a in p.agreement.items()},
                "agreement_majority": p.agreement_majority,
                "label_optimality": p.label_optimality,
                "network": self.network,
                "cycles": len(p.cycles),
                "cycles_stable": p.stable,
                "states_after_cycles": len(self.model.table),
            }
        return out


def train_model(
    grids: Grid | Sequence[Grid],
    settings: TrainSettings | None = None,
    seed: int = 0,
    *,
    start: Cell | None = None,
    goal: Cell | None = None,
    meter: Meter | bool | None = None,
) -> TrainRun:
    """A training run as ``qnav train`` makes it: the settings merged
    (:func:`~qnav.learn.settings.build_run_config`), a fixed start and goal checked to be joined,
    then Q-learning alone or (``settings.pipeline``) :func:`run_pipeline`. The model's ``meta``
    names the preset, so the model says how to make it again. ``meter`` as for
    :func:`run_pipeline` (by default ``INFO`` log records; ``True``: a bar or status lines).

    Raises:
        ArgumentError: bad settings (naming the flag, or the file and key), or a fixed start and
            goal that no free path joins on a map.
    """
    grids = [grids] if isinstance(grids, Grid) else list(grids)
    settings = settings or TrainSettings()
    run: RunConfig = build_run_config(settings)
    config = run.train
    refuse_unjoined(grids, config.learning, start, goal)
    pipeline = None
    if settings.pipeline:
        pipeline = run_pipeline(grids, config, run.hybrid, seed, start=start, goal=goal, meter=meter)
        result, model = pipeline.training, pipeline.model
    else:
        episodes = config.learning.episodes
        with chosen_meter(meter, "train: ", log).stage(
            "q-learning", episodes, "episodes", until="converged"
        ) as stage:

            def progress(done: int, recent: dict[str, float]) -> None:
                stage.update(done, f"{int(recent['states'])} states, success {recent['success']:.2f}")

            result = train(grids, config, seed=seed, start=start, goal=goal, progress=progress)
            stage.close("converged" if result.converged else "episode cap reached")
        model = Model.from_training(result)
    if settings.preset is not None:
        model.meta["preset"] = settings.preset
    return TrainRun(model, result, pipeline, settings.network)


def refuse_unjoined(
    grids: Sequence[Grid], learning: QLearningConfig, start: Cell | None, goal: Cell | None
) -> None:
    """With a fixed start and goal, refuse before training if they are not joined on a map
    (training would run every episode without ever reaching the goal).

    Raises:
        ArgumentError: naming the map, the start and the goal.
    """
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
