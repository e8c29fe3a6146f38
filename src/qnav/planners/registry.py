"""Every planner behind one interface, and the one registry of them.

A planner answers ``plan(grid, start, goal, heading=...) -> PlanResult``. :data:`PLANNERS` maps
each name to a :class:`PlannerSpec`: how to build it and what it needs (a trained model, which
of the model's networks), and where it runs (on a static map, among moving obstacles). The CLI's
choices, the suites, their statistics and the moving-obstacle evaluator all read it, so adding a
planner is one module plus one entry here.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

from qnav.errors import ArgumentError
from qnav.planners.global_local.settings import MOVING_SETTINGS, GlobalLocalSettings
from qnav.planners.result import PlanResult
from qnav.robot.headings import Heading
from qnav.robot.known_modes import WINDOW_RADIUS, check_known
from qnav.world.grid import Cell, Grid

# The planners themselves are imported by their factories, when one is made: the command line
# reads this table for its choices and help, and must not wait for numba and scipy to do so.
if TYPE_CHECKING:
    from qnav.learn.model import Model
    from qnav.planners.astar import AStar
    from qnav.planners.dijkstra import Dijkstra
    from qnav.planners.learned import LearnedPlanner
    from qnav.planners.sensed import WindowSensing
    from qnav.world.obstacle_schedule import ObstacleSchedule


class Planner(Protocol):
    name: str

    def plan(self, grid: Grid, start: Cell, goal: Cell, heading: int = 0) -> PlanResult: ...


class MovingPlanner(Protocol):
    """A planner that runs among moving obstacles: the learned ones
    (:meth:`~qnav.planners.learned.LearnedPlanner.run`), global-local and global-rule
    (:mod:`~qnav.planners.global_local.walking`) and the A* robots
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
            from qnav.planners.astar import AStar
            from qnav.planners.dijkstra import Dijkstra

            cls = AStar if self.name == "astar" else Dijkstra
            self._cache = {key: cls(grid, self.connectivity, self.corner_cutting)}
        return self._cache[key]

    def plan(self, grid: Grid, start: Cell, goal: Cell, heading: int | Heading = Heading.EAST) -> PlanResult:
        from qnav.robot.motion import path_turns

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
        known: what it may know of the static map at the start (``--known``), on a still map
            and among moving obstacles alike: ``"full"``, and ``"sensed"`` for a planner that
            learns the map through its window as it drives, or that sees it only through its
            window anyway (the reactive learned planners and ``rule``).
        yardstick: it is the reference lengths are judged by, so it plans on the true map
            whatever ``known`` says (``astar``).
        settings: the dataclass of its settings (``--planner-option NAME=VALUE``, a suite's
            ``[settings.NAME]``; :func:`planner_settings`), or ``None`` for none.
        fixed_window: it senses only the paper's 5x5 window (the reactive planners), so a
            ``--sense-radius`` other than 2 is refused.
        moving_settings: those of its settings its runs among moving obstacles read (the others
            are refused there rather than left unread).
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
    settings: type | None = None
    fixed_window: bool = False
    moving_settings: tuple[str, ...] = ()


def _reactive(planner: LearnedPlanner, known: str) -> LearnedPlanner | WindowSensing:
    """A reactive planner as it is, or under ``known="sensed"`` with its ``seen`` share."""
    from qnav.planners.sensed import WindowSensing

    return WindowSensing(planner) if known == "sensed" else planner


def _learned(
    name: str, model: Model, *, steps_per_side: int = 4, known: str = "full", **_: Any
) -> LearnedPlanner | WindowSensing:
    from qnav.planners.learned import LearnedPlanner

    return _reactive(LearnedPlanner(model, name, steps_per_side=steps_per_side), known)


def _rule(
    name: str,
    model: Model | None,
    *,
    corner_cutting: bool = False,
    steps_per_side: int = 4,
    known: str = "full",
    **_: Any,
) -> LearnedPlanner | WindowSensing:
    """The goal-seeking rule under a model's settings; without one, the defaults and the
    ``corner_cutting`` option."""
    from qnav.planners.learned import LearnedPlanner, untrained_model

    settings = untrained_model(corner_cutting) if model is None else model
    return _reactive(LearnedPlanner(settings, name, steps_per_side=steps_per_side), known)


def _global_local(
    name: str,
    model: Model | None,
    *,
    spacing: int = 8,
    settings: Mapping[str, Any] | None = None,
    corner_cutting: bool = False,
    known: str = "full",
    sense_radius: int = WINDOW_RADIUS,
    **_: Any,
) -> Planner:
    """``global-local`` (the model's hybrid policy drives) or ``global-rule`` (the goal-seeking
    rule drives, under a model's settings; without one, the defaults and ``corner_cutting``)."""
    from qnav.planners.global_local.planner import GlobalLocalPlanner
    from qnav.planners.learned import untrained_model

    rule = name == "global-rule"
    if rule and model is None:
        model = untrained_model(corner_cutting)
    assert model is not None  # make_planner refuses global-local without one
    local = "rule" if rule else "hybrid"
    chosen = {"spacing": spacing, **(settings or {})}
    return GlobalLocalPlanner(model, **chosen, local=local, known=known, sense_radius=sense_radius)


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
    from qnav.planners.sensed import DStarLitePlanner

    return DStarLitePlanner(known, sense_radius, connectivity, corner_cutting, steps_per_side)


def _robot(
    name: str,
    model: Model | None,
    *,
    connectivity: int = 8,
    corner_cutting: bool = False,
    known: str = "full",
    sense_radius: int = WINDOW_RADIUS,
    steps_per_side: int = 4,
    **_: Any,
) -> MovingPlanner:
    """``astar-replan`` (a static drive on what it senses, and runs among moving obstacles) or
    ``astar-once`` (runs among moving obstacles only)."""
    from qnav.planners.replanning import AStarRobot
    from qnav.planners.sensed import AStarReplanPlanner

    if name == "astar-replan":
        return AStarReplanPlanner(known, sense_radius, connectivity, corner_cutting, steps_per_side)
    return AStarRobot(name, corner_cutting, steps_per_side)


#: The reactive planners see the map only through the paper's 5x5 window, known or not.
_REACTIVE: dict[str, Any] = {"known": ("full", "sensed"), "fixed_window": True}

#: Every planner, in the order the CLI and tables list them.
PLANNERS: dict[str, PlannerSpec] = {
    spec.name: spec
    for spec in (
        PlannerSpec("hybrid", _learned, needs_model=True, networks=("network",), dynamic=True, **_REACTIVE),
        PlannerSpec("qlearning", _learned, needs_model=True, dynamic=True, **_REACTIVE),
        PlannerSpec("ann", _learned, needs_model=True, networks=("ann",), dynamic=True, **_REACTIVE),
        PlannerSpec(
            "global-local",
            _global_local,
            needs_model=True,
            networks=("network",),
            dynamic=True,
            replans=True,
            known=("full", "sensed"),
            settings=GlobalLocalSettings,
            moving_settings=MOVING_SETTINGS,
        ),
        PlannerSpec(
            "global-rule",
            _global_local,
            dynamic=True,
            replans=True,
            known=("full", "sensed"),
            settings=GlobalLocalSettings,
            moving_settings=MOVING_SETTINGS,
        ),
        PlannerSpec("rule", _rule, dynamic=True, **_REACTIVE),
        PlannerSpec("astar", _search, yardstick=True),
        PlannerSpec("dijkstra", _search),
        PlannerSpec("dstar-lite", _dstar, replans=True, known=("full", "sensed")),
        PlannerSpec("astar-replan", _robot, dynamic=True, replans=True, known=("full", "sensed")),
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
    settings: Mapping[str, Any] | None = None,
) -> Planner:
    """The planner called ``name``; learned planners need ``model`` (``model_file``, where it was
    read from, only names it in errors); ``spacing`` is ``global-local``'s cells between
    waypoints; ``known`` what it knows of the map at the start (a planner that cannot run so is
    refused, the yardstick plans on the true map anyway: :attr:`PlannerSpec.known`) and
    ``sense_radius`` its window's radius when it senses; ``settings`` the planner's own
    (:func:`planner_settings`, which checks them; a ``spacing`` among them wins)."""
    spec = planner_spec(name)
    refused = unsupported(name, known, sense_radius)
    if refused:
        raise ArgumentError(refused)
    _check_model(spec, model, model_file)
    chosen = planner_settings(name, settings or {})
    extra = {"settings": chosen} if chosen else {}
    return spec.factory(
        name,
        model,
        connectivity=connectivity,
        corner_cutting=corner_cutting,
        spacing=spacing,
        known=known,
        sense_radius=sense_radius,
        **extra,
    )


def setting_names(name: str) -> tuple[str, ...]:
    """The settings planner ``name`` takes (its :attr:`PlannerSpec.settings` fields; none: ``()``)."""
    cls = planner_spec(name).settings
    return () if cls is None else tuple(f.name for f in dataclasses.fields(cls))


def planner_settings(name: str, options: Mapping[str, Any], where: str = "") -> dict[str, Any]:
    """``options`` (setting name -> value) checked against planner ``name``'s settings: an
    unknown name, or a value its settings refuse, is an :class:`ArgumentError` naming the
    setting (prefixed by ``where``). Text values (the command line's ``NAME=VALUE``) are read
    by the setting's type first: integers, ``true``/``false``, ``none`` for an optional
    integer. Returns the checked values of the settings given."""
    prefix = f"{where}: " if where else ""
    known = setting_names(name)
    cls = planner_spec(name).settings
    for key in options:
        if key not in known:
            takes = f"its settings: {', '.join(known)}" if known else "it takes none"
            raise ArgumentError(f"{prefix}planner {name} has no setting {key!r} ({takes})")
    if cls is None or not options:
        return {}
    types = {f.name: str(f.type) for f in dataclasses.fields(cls)}
    values = {key: _read_text(value, types[key]) for key, value in options.items()}
    try:
        checked = cls(**values)
    except ArgumentError as exc:
        raise ArgumentError(f"{prefix}{exc}") from None
    return {key: getattr(checked, key) for key in values}


def _read_text(value: Any, kind: str) -> Any:
    """A command line's text ``value`` as the setting type ``kind`` says (``"int"``,
    ``"int | None"``, ``"bool"``; others stay text); a value not of the form stays as given, for
    the settings' own check to refuse, naming it."""
    if not isinstance(value, str):
        return value
    text = value.strip().lower()
    if kind == "bool" and text in ("true", "false"):
        return text == "true"
    if kind == "int | None" and text == "none":
        return None
    if kind.startswith("int"):
        try:
            return int(text)
        except ValueError:
            return value
    return value


def make_moving_planner(
    name: str,
    model: Model | None = None,
    *,
    corner_cutting: bool = False,
    steps_per_side: int = 4,
    model_file: str | None = None,
    known: str = "full",
    settings: Mapping[str, Any] | None = None,
) -> MovingPlanner:
    """The planner called ``name`` for runs among moving obstacles (:mod:`qnav.evaluate.moving`):
    learned ones need ``model``; the A* robots follow ``corner_cutting``; ``steps_per_side``
    sets the step budget of a run given none; ``known`` what it knows of the static map at the
    start (every robot senses the paper's 5x5 window there); ``settings`` the planner's own
    (checked as :func:`planner_settings` does; one its runs here do not read,
    :attr:`PlannerSpec.moving_settings`, is refused, naming those it reads)."""
    spec = planner_spec(name)
    refused = unsupported(name, known, moving=True)
    if refused:
        raise ArgumentError(refused)
    _check_model(spec, model, model_file)
    chosen = planner_settings(name, settings or {})
    unread = [key for key in chosen if key not in spec.moving_settings]
    if unread:
        reads = ", ".join(spec.moving_settings) or "none"
        raise ArgumentError(
            f"planner {name}: setting(s) {', '.join(unread)} not read among moving obstacles "
            f"(the settings it reads there: {reads})"
        )
    options = {"corner_cutting": corner_cutting, "steps_per_side": steps_per_side, "known": known}
    return spec.factory(name, model, **options, **({"settings": chosen} if chosen else {}))


def unsupported(
    name: str, known: str = "full", sense_radius: int = WINDOW_RADIUS, moving: bool = False
) -> str:
    """Why the planner ``name`` cannot run with ``known`` and ``sense_radius`` on a still map, or
    among moving obstacles with ``moving`` (one line naming the planners that can), else ``""``.
    The yardstick plans on the true map whatever ``known`` says, so it is never refused for it."""
    spec = planner_spec(name)
    check_known(known)

    def can(ok: Callable[[PlannerSpec], bool]) -> str:
        return ", ".join(s.name for s in PLANNERS.values() if ok(s))

    if moving and not spec.dynamic:
        dynamic = can(lambda s: s.dynamic)
        return f"planner {name} cannot run among moving obstacles (planners that can: {dynamic})"
    if not moving and not spec.static:
        return f"planner {name} runs only among moving obstacles (a map with obstacles)"
    if known not in spec.known and not spec.yardstick:

        def where(s: PlannerSpec) -> bool:
            return known in s.known and (s.dynamic if moving else s.static)

        return (
            f"planner {name} cannot run with --known {known}: it reads the whole map "
            f"(planners that can{' among moving obstacles' if moving else ''}: {can(where)})"
        )
    if known == "sensed" and sense_radius != WINDOW_RADIUS and (spec.fixed_window or moving):
        who = "every robot among moving obstacles senses" if moving else f"planner {name} senses"
        return f"--sense-radius {sense_radius}: {who} only the paper's 5x5 window (radius {WINDOW_RADIUS})"
    return ""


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
