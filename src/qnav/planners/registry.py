"""Every planner behind one interface, and the one registry of them.

A planner answers ``plan(grid, start, goal, heading=...) -> PlanResult``. :data:`PLANNERS` maps
each name to a :class:`PlannerSpec`: how to build it and what it needs (a trained model, which
of the model's networks), and where it runs (on a static map, among moving obstacles). The CLI's
choices, the suites, their statistics and the moving-obstacle evaluator all read it, so adding a
planner is one module plus one entry here.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

from qnav.errors import ArgumentError
from qnav.learn.model import Model
from qnav.planners.astar import AStar
from qnav.planners.dijkstra import Dijkstra
from qnav.planners.global_local import GlobalLocalPlanner
from qnav.planners.learned import LearnedPlanner, untrained_model
from qnav.planners.replanning import AStarRobot
from qnav.planners.result import PlanResult
from qnav.planners.sensed import DStarLitePlanner
from qnav.robot.headings import Heading
from qnav.robot.knowledge import check_known
from qnav.robot.motion import path_turns
from qnav.robot.sensing import WINDOW_RADIUS
from qnav.world.grid import Cell, Grid
from qnav.world.obstacle_schedule import ObstacleSchedule


class Planner(Protocol):
    name: str

    def plan(self, grid: Grid, start: Cell, goal: Cell, heading: int = 0) -> PlanResult: ...


class MovingPlanner(Protocol):
    """A planner that runs among moving obstacles: the learned ones
    (:meth:`~qnav.planners.learned.LearnedPlanner.run`) and the A* robots
    (:class:`~qnav.planners.replanning.AStarRobot`)."""

    name: str

    def run(
        self,
        schedule: ObstacleSchedule,
        heading: int = 0,
        *,
        max_steps: int | None = None,
        astar_length: float | None = None,
    ) -> PlanResult: ...


class SearchPlanner:
    """A* or Dijkstra as a :class:`Planner`; ``turns`` and ``steps`` count what a robot starting
    with ``heading`` would need to follow the path."""

    def __init__(self, name: str = "astar", connectivity: int = 8, corner_cutting: bool = False) -> None:
        if name not in ("astar", "dijkstra"):
            raise ArgumentError(f"search planner {name!r} is not one of astar, dijkstra")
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
            result.turns = path_turns(result.path, int(heading))
            result.steps = len(result.path) - 1 + result.turns
        return result.on_map(grid)


#: What a factory is given: the planner's name, the model (or None) and the options
#: ``connectivity``, ``corner_cutting``, ``spacing`` and ``steps_per_side``.
Factory = Callable[..., Planner | MovingPlanner]


@dataclass(frozen=True)
class PlannerSpec:
    """One registered planner.

    Attributes:
        name: what the CLI, suites and results call it.
        factory: ``factory(name, model, **options) -> Planner`` (a :class:`MovingPlanner`
            for one that runs only among moving obstacles).
        needs_model: it drives a trained model (so a suite trains one per job).
        networks: the model's networks it needs (``"network"``: the one fitted on the Q-table;
            ``"ann"``: the ANN-only one).
        static: it plans on a static map (``plan``).
        dynamic: it can run among moving obstacles.
        replans: its results count replans (a ``replans`` column).
        known: what it may know of a static map at the start (``--known``): ``"full"``, and
            ``"sensed"`` for a planner that learns the map through its window as it drives.
        yardstick: it is the reference lengths are judged by, so it plans on the true map
            whatever ``known`` says (``astar``).
    """

    name: str
    factory: Factory
    needs_model: bool = False
    networks: tuple[str, ...] = ()
    static: bool = True
    dynamic: bool = False
    replans: bool = False
    known: tuple[str, ...] = ("full",)
    yardstick: bool = False


def _learned(name: str, model: Model, *, steps_per_side: int = 4, **_: Any) -> LearnedPlanner:
    return LearnedPlanner(model, name, steps_per_side=steps_per_side)


def _rule(
    name: str, model: Model | None, *, corner_cutting: bool = False, steps_per_side: int = 4, **_: Any
) -> LearnedPlanner:
    """The goal-seeking rule under a model's settings; without one, the defaults and the
    ``corner_cutting`` option."""
    settings = untrained_model(corner_cutting) if model is None else model
    return LearnedPlanner(settings, name, steps_per_side=steps_per_side)


def _global_local(name: str, model: Model, *, spacing: int = 8, **_: Any) -> Planner:
    return GlobalLocalPlanner(model, spacing)


def _search(name: str, model: Model | None, *, connectivity: int = 8, corner_cutting: bool = False, **_: Any):
    return SearchPlanner(name, connectivity, corner_cutting)


def _dstar(
    name: str,
    model: Model | None,
    *,
    connectivity: int = 8,
    corner_cutting: bool = False,
    known: str = "full",
    sense_radius: int = WINDOW_RADIUS,
    steps_per_side: int = 4,
    **_: Any,
) -> Planner:
    return DStarLitePlanner(known, sense_radius, connectivity, corner_cutting, steps_per_side)


def _robot(
    name: str, model: Model | None, *, corner_cutting: bool = False, steps_per_side: int = 4, **_: Any
) -> MovingPlanner:
    return AStarRobot(name, corner_cutting, steps_per_side)


#: Every planner, in the order the CLI and tables list them.
PLANNERS: dict[str, PlannerSpec] = {
    spec.name: spec
    for spec in (
        PlannerSpec("hybrid", _learned, needs_model=True, networks=("network",), dynamic=True),
        PlannerSpec("qlearning", _learned, needs_model=True, dynamic=True),
        PlannerSpec("ann", _learned, needs_model=True, networks=("ann",), dynamic=True),
        PlannerSpec("global-local", _global_local, needs_model=True, networks=("network",), replans=True),
        PlannerSpec("rule", _rule, dynamic=True),
        PlannerSpec("astar", _search, yardstick=True),
        PlannerSpec("dijkstra", _search),
        PlannerSpec("dstar-lite", _dstar, replans=True, known=("full", "sensed")),
        PlannerSpec("astar-replan", _robot, static=False, dynamic=True),
        PlannerSpec("astar-once", _robot, static=False, dynamic=True),
    )
}


def planner_names(
    *, static: bool | None = None, dynamic: bool | None = None, needs_model: bool | None = None
) -> tuple[str, ...]:
    """The registered names, in registry order, that match every filter given."""
    return tuple(
        s.name
        for s in PLANNERS.values()
        if (static is None or s.static == static)
        and (dynamic is None or s.dynamic == dynamic)
        and (needs_model is None or s.needs_model == needs_model)
    )


def planner_spec(name: str) -> PlannerSpec:
    """The spec of ``name``, else :class:`ArgumentError` listing the names."""
    try:
        return PLANNERS[name]
    except KeyError:
        raise ArgumentError(f"planner {name!r} is not one of {', '.join(PLANNERS)}") from None


#: Names of the planners that plan on a static map (``qnav plan`` / ``evaluate`` choices).
ALL_PLANNERS = planner_names(static=True)
#: The search planners (no model, no drive: A* and Dijkstra).
SEARCH_PLANNERS = tuple(n for n in ALL_PLANNERS if PLANNERS[n].factory is _search)
#: Names of the planners that run among moving obstacles.
ALL_DYNAMIC = planner_names(dynamic=True)
#: The robots among moving obstacles that follow A* (no model, no drive).
SEARCH_ROBOTS = tuple(n for n in ALL_DYNAMIC if PLANNERS[n].factory is _robot)


def make_planner(
    name: str,
    model: Model | None = None,
    *,
    connectivity: int = 8,
    corner_cutting: bool = False,
    spacing: int = 8,
    model_file: str | None = None,
    known: str = "full",
    sense_radius: int = WINDOW_RADIUS,
) -> Planner:
    """The planner called ``name``; learned planners need ``model`` (``model_file``, where it was
    read from, only names it in errors); ``spacing`` is ``global-local``'s cells between
    waypoints; ``known`` what it knows of the map at the start (a planner that cannot run so is
    refused, the yardstick plans on the true map anyway: :attr:`PlannerSpec.known`) and
    ``sense_radius`` its window's radius when it senses."""
    spec = planner_spec(name)
    if not spec.static:
        raise ArgumentError(f"planner {name} runs only among moving obstacles (a map with obstacles)")
    if check_known(known) not in spec.known and not spec.yardstick:
        can = ", ".join(s.name for s in PLANNERS.values() if known in s.known)
        raise ArgumentError(
            f"planner {name} cannot run with --known {known}: it reads the whole map "
            f"(planners that can: {can})"
        )
    _check_model(spec, model, model_file)
    return spec.factory(
        name,
        model,
        connectivity=connectivity,
        corner_cutting=corner_cutting,
        spacing=spacing,
        known=known,
        sense_radius=sense_radius,
    )


def make_moving_planner(
    name: str,
    model: Model | None = None,
    *,
    corner_cutting: bool = False,
    steps_per_side: int = 4,
    model_file: str | None = None,
) -> MovingPlanner:
    """The planner called ``name`` for runs among moving obstacles (:mod:`qnav.evaluate.dynamic`):
    learned ones need ``model``; the A* robots follow ``corner_cutting``; ``steps_per_side``
    sets the step budget of a run given none."""
    spec = planner_spec(name)
    if not spec.dynamic:
        raise ArgumentError(f"planner {name} cannot run among moving obstacles")
    _check_model(spec, model, model_file)
    return spec.factory(name, model, corner_cutting=corner_cutting, steps_per_side=steps_per_side)


#: What an error about a missing model suggests: a model of one's own or the shipped one.
MODEL_HINT = "give --model FILE.npz (from qnav train) or --model builtin:general (the shipped model)"


def _check_model(spec: PlannerSpec, model: Model | None, model_file: str | None) -> None:
    """Refuse a planner that needs a model without one, or with a model lacking its networks."""
    if spec.needs_model:
        if model is None:
            raise ArgumentError(f"planner {spec.name} needs a trained model: {MODEL_HINT}")
        _check_networks(spec, model, model_file)


def model_lacks(name: str, model: Model) -> str | None:
    """What ``model`` lacks for the planner ``name`` (``None``: nothing), in words naming the fix."""
    spec = planner_spec(name)
    if "network" in spec.networks and model.network is None:
        return "no network trained on its Q-table; train it with the hybrid pipeline (qnav train --hybrid)"
    if "ann" in spec.networks and model.ann is None:
        return "no ANN-only network; train it with the full pipeline (qnav demo)"
    return None


def _check_networks(spec: PlannerSpec, model: Model, model_file: str | None) -> None:
    """Refuse, naming the planner and the model file, a model without the network ``name`` needs."""
    lacks = model_lacks(spec.name, model)
    if lacks is not None:
        which = f"the model {model_file}" if model_file else "this model"
        raise ArgumentError(f"planner {spec.name}: {which} has {lacks}")
