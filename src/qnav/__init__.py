"""qnav: mobile-robot path planning that learns.

Q-learning over a 28-value local state under a supplied control policy (SCP), a small network
for the states the table never saw, and A* as the yardstick. See the README for the tour.

The public API is this package's root, e.g.::

    from qnav import load_map, load_model, make_planner, run_pipeline

    grid = load_map("builtin:paper-20x20")
    model = run_pipeline(grid, seed=0).model          # or load_model("builtin:general")
    plan = make_planner("hybrid", model).plan(grid, grid.start, grid.goal)

- maps: :func:`load_map`, :class:`Grid`;
- training: :func:`run_pipeline` (the paper's pipeline, a :class:`PipelineResult`),
  :func:`train_model` with :class:`TrainSettings` (a run as ``qnav train`` makes it: preset,
  config file and single choices merged by :func:`build_run_config`), the configurations
  :class:`TrainConfig`, :class:`QLearningConfig`, :class:`HybridConfig`, :class:`RunConfig`
  and :func:`load_run_config`;
- models: :func:`load_model`, :func:`save_model`, :class:`Model`;
- planning: :func:`make_planner`, :func:`planner_names`, :class:`PlanResult`;
- evaluation: :func:`compare_planners` (planners against A* on :func:`random_pairs`, an
  :class:`Evaluation`; :func:`qnav.evaluate.compare.evaluate`), :func:`run_scenarios` (a
  MovingAI ``.scen`` against A*);
- errors: :class:`QnavError` and its kinds.

Importing the package is cheap: it loads only the errors, and each other name on first use
(PEP 562), so ``import qnav`` pulls in neither numba, matplotlib, Gymnasium nor SciPy. It
registers the Gymnasium environment ``qnav/GridNav-v0`` by name (an entry-point string, at once
if Gymnasium is loaded, else as Gymnasium is imported: :mod:`qnav._register`), so
``gymnasium.make("qnav:qnav/GridNav-v0")`` works as Gymnasium documents.

Modules log to ``logging.getLogger(__name__)`` (stage starts and ends at INFO, details at DEBUG);
the package adds only a ``NullHandler`` to the ``qnav`` logger, so a program importing qnav
decides where the records go (the ``qnav`` command puts them on stderr: ``-v``, ``-vv``, ``-q``).
"""

from __future__ import annotations

import importlib
import logging
from typing import TYPE_CHECKING, Any

from qnav import _register  # noqa: F401  (registers qnav/GridNav-v0 with Gymnasium on import)
from qnav._version import __version__
from qnav.errors import (
    ArgumentError,
    InvalidPose,
    MapFormatError,
    ModelFileError,
    QnavError,
    ScenarioError,
)

if TYPE_CHECKING:  # the lazy names, for type checkers and editors
    from qnav.evaluate.compare import Evaluation, random_pairs
    from qnav.evaluate.compare import evaluate as compare_planners
    from qnav.evaluate.scenarios import run_scenarios
    from qnav.learn.config import RunConfig, load_run_config
    from qnav.learn.hybrid import HybridConfig, PipelineResult
    from qnav.learn.model import Model, load_model, save_model
    from qnav.learn.qlearning import QLearningConfig, TrainConfig
    from qnav.learn.settings import TrainSettings, build_run_config
    from qnav.planners.pipeline import TrainRun, run_pipeline, train_model
    from qnav.planners.registry import make_planner, planner_names
    from qnav.planners.result import PlanResult
    from qnav.world import Grid, load_map

logging.getLogger(__name__).addHandler(logging.NullHandler())

#: Each lazy name and the module it is read from on first use (``module:attribute`` where the
#: names differ: ``evaluate`` is the subpackage's name, so the root calls the function
#: ``compare_planners``).
_LAZY: dict[str, str] = {
    "Grid": "qnav.world",
    "load_map": "qnav.world",
    "Model": "qnav.learn.model",
    "load_model": "qnav.learn.model",
    "save_model": "qnav.learn.model",
    "TrainConfig": "qnav.learn.qlearning",
    "QLearningConfig": "qnav.learn.qlearning",
    "HybridConfig": "qnav.learn.hybrid",
    "PipelineResult": "qnav.learn.hybrid",
    "RunConfig": "qnav.learn.config",
    "load_run_config": "qnav.learn.config",
    "TrainSettings": "qnav.learn.settings",
    "build_run_config": "qnav.learn.settings",
    "run_pipeline": "qnav.planners.pipeline",
    "train_model": "qnav.planners.pipeline",
    "TrainRun": "qnav.planners.pipeline",
    "make_planner": "qnav.planners.registry",
    "planner_names": "qnav.planners.registry",
    "PlanResult": "qnav.planners.result",
    "compare_planners": "qnav.evaluate.compare:evaluate",
    "random_pairs": "qnav.evaluate.compare",
    "Evaluation": "qnav.evaluate.compare",
    "run_scenarios": "qnav.evaluate.scenarios",
}

#: The public names: the errors and the version (loaded with the package), and :data:`_LAZY`'s.
__all__ = [
    "ArgumentError",
    "Evaluation",
    "Grid",
    "HybridConfig",
    "InvalidPose",
    "MapFormatError",
    "Model",
    "ModelFileError",
    "PipelineResult",
    "PlanResult",
    "QLearningConfig",
    "QnavError",
    "RunConfig",
    "ScenarioError",
    "TrainConfig",
    "TrainRun",
    "TrainSettings",
    "__version__",
    "build_run_config",
    "compare_planners",
    "load_map",
    "load_model",
    "load_run_config",
    "make_planner",
    "planner_names",
    "random_pairs",
    "run_pipeline",
    "run_scenarios",
    "save_model",
    "train_model",
]


def __getattr__(name: str) -> Any:
    """A lazy name's object, imported on first use and kept (PEP 562)."""
    where = _LAZY.get(name)
    if where is None:
        raise AttributeError(f"module 'qnav' has no attribute {name!r}")
    module, _, attribute = where.partition(":")
    value = getattr(importlib.import_module(module), attribute or name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
