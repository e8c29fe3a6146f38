"""Filling numba's cache up front (``qnav compile``): every planner's kernels, warmed on the small
map of :func:`~qnav.evaluate.timing.warm_up`, and the training loop's, on a short run there.

Each step compiles what it needs or loads it from the cache, so a second run is quick; what
one step compiled the next ones find ready (the drive's kernels are shared by the learned
planners, A*'s by global-local).
"""

from __future__ import annotations

from collections.abc import Callable

from qnav.evaluate.timing import WARM_MAP, warm_up
from qnav.learn.model import load_model
from qnav.learn.qlearning import QLearningConfig, TrainConfig, train
from qnav.planners.registry import make_planner, planner_names
from qnav.world.grid import Grid

#: The model the learned planners are warmed with (its shape is that of every trained model).
WARM_MODEL = "builtin:general"


def warm_steps() -> list[tuple[str, Callable[[], None]]]:
    """The steps of ``qnav compile``, in order: a label and what it runs."""
    model = load_model(WARM_MODEL)

    def planner(name: str) -> Callable[[], None]:
        return lambda: warm_up(make_planner(name, model))

    def training() -> None:
        config = TrainConfig(learning=QLearningConfig(episodes=50, start_goal="random"))
        train(Grid(WARM_MAP.copy(), name="warm-up"), config, seed=0)

    steps = [(f"planner {name}", planner(name)) for name in planner_names(static=True)]
    return [*steps, ("training loop", training)]
