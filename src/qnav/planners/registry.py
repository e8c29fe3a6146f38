"""Every planner behind one interface: ``plan(grid, start, goal, heading=...) -> PlanResult``.

``astar`` and ``dijkstra`` need no model; ``hybrid``, ``qlearning`` and ``ann`` drive a trained
model closed-loop (:mod:`qnav.planners.learned`); ``global-local`` drives the hybrid's policy
along A*'s waypoints (:mod:`qnav.planners.global_local`).
"""

from __future__ import annotations

from typing import Protocol

from qnav.errors import ArgumentError
from qnav.learn.model import Model
from qnav.planners.astar import AStar
from qnav.planners.dijkstra import Dijkstra
from qnav.planners.global_local import NAME as GLOBAL_LOCAL
from qnav.planners.global_local import GlobalLocalPlanner
from qnav.planners.learned import PLANNER_NAMES, LearnedPlanner
from qnav.planners.result import PlanResult
from qnav.robot.headings import Heading
from qnav.robot.motion import path_turns
from qnav.world.grid import Cell, Grid

SEARCH_PLANNERS = ("astar", "dijkstra")
ALL_PLANNERS = (*PLANNER_NAMES, GLOBAL_LOCAL, *SEARCH_PLANNERS)


class Planner(Protocol):
    name: str

    def plan(self, grid: Grid, start: Cell, goal: Cell, heading: int = 0) -> PlanResult: ...


class SearchPlanner:
    """A* or Dijkstra as a :class:`Planner`; ``turns`` and ``steps`` count what a robot starting
    with ``heading`` would need to follow the path."""

    def __init__(self, name: str = "astar", connectivity: int = 8, corner_cutting: bool = False) -> None:
        if name not in SEARCH_PLANNERS:
            raise ArgumentError(f"search planner {name!r} is not one of {', '.join(SEARCH_PLANNERS)}")
        self.name = name
        self.connectivity = connectivity
        self.corner_cutting = corner_cutting
        self._cache: dict[str, AStar | Dijkstra] = {}

    def _search(self, grid: Grid) -> AStar | Dijkstra:
        key = grid.digest()
        if key not in self._cache:
            cls = AStar if self.name == "astar" else Dijkstra
            self._cache = {key: cls(grid, self.connectivity, self.corner_cutting)}
        return self._cache[key]

    def plan(self, grid: Grid, start: Cell, goal: Cell, heading: int | Heading = Heading.EAST) -> PlanResult:
        result = self._search(grid).plan(start, goal)
        if result.success:
            result.turns = path_turns(result.cells, int(heading))
            result.steps = len(result.cells) - 1 + result.turns
        return result


def make_planner(
    name: str,
    model: Model | None = None,
    *,
    connectivity: int = 8,
    corner_cutting: bool = False,
    spacing: int = 8,
    model_file: str | None = None,
) -> Planner:
    """The planner called ``name``; learned planners need ``model`` (``model_file``, where it was
    read from, only names it in errors); ``spacing`` is ``global-local``'s cells between
    waypoints."""
    if name in SEARCH_PLANNERS:
        return SearchPlanner(name, connectivity, corner_cutting)
    if name in (*PLANNER_NAMES, GLOBAL_LOCAL):
        if model is None:
            raise ArgumentError(f"planner {name} needs a trained model (--model FILE.npz)")
        _check_networks(name, model, model_file)
        return GlobalLocalPlanner(model, spacing) if name == GLOBAL_LOCAL else LearnedPlanner(model, name)
    raise ArgumentError(f"planner {name!r} is not one of {', '.join(ALL_PLANNERS)}")


def _check_networks(name: str, model: Model, model_file: str | None) -> None:
    """Refuse, naming the planner and the model file, a model without the network ``name`` needs."""
    which = f"the model {model_file}" if model_file else "this model"
    if name in ("hybrid", GLOBAL_LOCAL) and model.network is None:
        raise ArgumentError(
            f"planner {name}: {which} has no network trained on its Q-table; "
            "train it with the hybrid pipeline (qnav train --hybrid)"
        )
    if name == "ann" and model.ann is None:
        raise ArgumentError(
            f"planner ann: {which} has no ANN-only network; train it with the full pipeline (qnav demo)"
        )
