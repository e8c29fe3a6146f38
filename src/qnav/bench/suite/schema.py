"""The suite file's schema: :class:`Suite`, :class:`Regime`, :class:`MapSpec`, parsed and validated.

The TOML format is described in ``docs/suites.md``. Every table is checked against its dataclass
(:func:`qnav.learn.config.validate_section`: unknown keys and values of the wrong type are one-line
errors naming the table and the key); the planner names are the registry's
(:data:`qnav.planners.registry.PLANNERS`), and which of them run on a map follows from their
``static`` and ``dynamic`` flags.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from qnav.bench.suite_names import SHIPPED
from qnav.errors import ArgumentError
from qnav.evaluate.compare import MAX_PAIRS
from qnav.fileio.reading import load_toml, read_text
from qnav.learn.config import validate_section
from qnav.planners.registry import PLANNERS, planner_settings, unsupported
from qnav.robot.known_modes import KNOWN_MODES, MAX_SENSE_RADIUS, WINDOW_RADIUS
from qnav.world.movingai import MAX_SCEN_LINES
from qnav.world.obstacle_schedule import ObstacleSpec

#: Regime kinds: train on the test map itself, or on generated maps only.
REGIME_KINDS = ("self", "generated", "model")
START_GOALS = ("auto", "fixed", "random")
#: The keys of a suite file's top level.
TOP_KEYS = (
    "name",
    "description",
    "seeds",
    "planners",
    "regimes",
    "maps",
    "report",
    "settings",
    "known",
    "sense_radius",
)
#: Extra reports a suite may ask for (``report = "generalise"``: :mod:`qnav.report.generalise`;
#: ``report = "unknown"``: :mod:`qnav.report.unknown`).
REPORTS = ("generalise", "unknown")
#: Stated maxima of a suite's counts (pairs: the evaluator's MAX_PAIRS), checked at parse so a typo
#: cannot allocate or loop for ever.
MAX_REGIME = {"episodes": 10_000_000, "cycles": 10_000, "epochs": 1_000_000, "maps": 100_000}
DEFAULT_PLANNERS = ("hybrid", "qlearning", "ann", "astar")


@dataclass(frozen=True)
class Regime:
    """How the model of a job is trained (one ``[[regimes]]`` table)."""

    name: str
    kind: str = "self"  # one of REGIME_KINDS
    episodes: int = 5000  # Q-learning episode cap
    start_goal: str = "random"  # one of START_GOALS
    cycles: int = 5  # cap on hybrid cycles
    epochs: int = 300  # network training epochs
    maps: int = 8  # with kind "generated": how many random fields
    size: str = "20x20"  # their size, "WxH"
    density: float = 0.2  # their obstacle density, in [0, 1)
    preset: str | None = None  # a training preset (qnav.learn.presets.PRESETS), under the keys above
    model: str | None = None  # with kind "model": no training, this model file or builtin:NAME


@dataclass(frozen=True)
class MapSpec:
    """One test map of a suite and where its start/goal pairs come from."""

    label: str
    map: str | None = None
    random_size: str | None = None
    random_density: float = 0.2
    pairs: int = 20
    scen: str | None = None
    limit: int | None = None
    map_pair: bool = False
    obstacles: ObstacleSpec | None = None
    generate: str | None = None  # a map kind spec, "rooms:48x48" (qnav.world.generators), seeded per seed
    known: str | None = None  # what the robot knows at the start ("full", "sensed"); None: full
    sense_radius: int | None = None  # with known = "sensed": the window's radius; None: 2 (5x5)

    @property
    def knowledge(self) -> tuple[str, int]:
        """``(known, sense_radius)`` with the defaults filled in: ``("full", 2)``."""
        return self.known or "full", WINDOW_RADIUS if self.sense_radius is None else self.sense_radius

    def planners(self, planners: Sequence[str]) -> list[str]:
        """Those of ``planners`` that run on this map: with obstacles, the ones that can drive
        among them; without, the ones that plan on a static map; and of those, the ones that
        can with what the robot knows (:meth:`skipped` says why the others cannot)."""
        return [p for p in planners if p not in self.skipped(planners)]

    def skipped(self, planners: Sequence[str]) -> dict[str, str]:
        """Those of ``planners`` that cannot run on this map, each with why in one line
        (:func:`~qnav.planners.registry.unsupported`)."""
        known, radius = self.knowledge
        moving = self.obstacles is not None
        why = {p: unsupported(p, known, radius, moving) for p in planners}
        return {p: reason for p, reason in why.items() if reason}


@dataclass(frozen=True)
class MapEntry:
    """The plain keys of one ``[[maps]]`` table, as written (a :class:`MapSpec` is what a job
    reads). Its two sub-tables, ``random = {size, density}`` (:class:`RandomField`) and
    ``obstacles = {...}`` (:class:`~qnav.world.obstacle_schedule.ObstacleSpec`), are checked on their own."""

    map: str | None = None
    generate: str | None = None
    pairs: int = 20
    scen: str | None = None
    limit: int | None = None
    label: str | None = None
    map_pair: bool = False
    known: str | None = None
    sense_radius: int | None = None


@dataclass(frozen=True)
class RandomField:
    """A map entry's ``random = {size, density}``: a seeded random field per seed."""

    size: str
    density: float = 0.2


@dataclass(frozen=True)
class Suite:
    """A parsed suite file."""

    name: str
    description: str
    seeds: tuple[int, ...]
    planners: tuple[str, ...]
    regimes: tuple[Regime, ...]
    maps: tuple[MapSpec, ...]
    source: str = ""
    report: str | None = None
    #: Per planner, its checked settings (``[settings.NAME]`` tables; none: empty).
    settings: dict[str, dict[str, Any]] = field(default_factory=dict)

    def jobs(self) -> list[tuple[MapSpec, Regime, int]]:
        """Every (map, regime, seed) of the suite, in run order."""
        return [(m, r, s) for r in self.regimes for m in self.maps for s in self.seeds]


def parse_size(text: str, where: str) -> tuple[int, int]:
    """``"WxH"`` as ``(W, H)``, both at least 4."""
    try:
        w, h = (int(v) for v in str(text).lower().split("x"))
    except ValueError:
        raise ArgumentError(f"{where}: size {text!r} is not WxH") from None
    if w < 4 or h < 4:
        raise ArgumentError(f"{where}: size {text!r} must be at least 4x4")
    return w, h


def parse_suite(text: str, where: str = "<suite>") -> Suite:
    """Parse a suite's TOML text (the format: ``docs/suites.md``)."""
    data = load_toml(text, where, ArgumentError)
    bad = sorted(set(data) - set(TOP_KEYS))
    if bad:
        raise ArgumentError(f"{where}: unknown key(s) {', '.join(bad)}; known: {', '.join(sorted(TOP_KEYS))}")
    seeds = data.get("seeds", [0])
    if not isinstance(seeds, list) or not seeds or not all(isinstance(s, int) and s >= 0 for s in seeds):
        raise ArgumentError(f"{where}: seeds must be a non-empty list of integers >= 0")
    planners = data.get("planners", list(DEFAULT_PLANNERS))
    if not isinstance(planners, list) or not planners or any(p not in PLANNERS for p in planners):
        raise ArgumentError(f"{where}: planners must be a list of {', '.join(PLANNERS)}")
    tables = data.get("regimes", [{"name": "self"}])
    regimes = [_regime(r, f"{where}: regimes[{i}]") for i, r in enumerate(tables)]
    if len({r.name for r in regimes}) != len(regimes):
        raise ArgumentError(f"{where}: regime names must differ")
    sensing = _sensing(data.get("known"), data.get("sense_radius"), where)
    maps = [_map(m, f"{where}: maps[{i}]", sensing) for i, m in enumerate(data.get("maps", []))]
    if not maps:
        raise ArgumentError(f"{where}: a suite needs at least one [[maps]] entry")
    if len({m.label for m in maps}) != len(maps):
        raise ArgumentError(f"{where}: map labels must differ (give label = ... to tell them apart)")
    for p in planners:
        # A planner no map of its kind holds is a mistake; one that cannot run with what the
        # robot knows there is skipped, and the report says so.
        if not any(PLANNERS[p].static if m.obstacles is None else PLANNERS[p].dynamic for m in maps):
            need = "a map without obstacles" if PLANNERS[p].static else "a map with obstacles = {...}"
            raise ArgumentError(f"{where}: planner {p} needs {need}")
    report = data.get("report")
    if report is not None and report not in REPORTS:
        raise ArgumentError(f"{where}: report must be one of {', '.join(REPORTS)}")
    settings = _settings(data.get("settings", {}), planners, where)
    moving = next((m.label for m in maps if m.obstacles is not None), None)
    for name, chosen in settings.items():
        unread = [k for k in chosen if k not in PLANNERS[name].moving_settings]
        if moving is not None and unread:
            raise ArgumentError(
                f"{where}: settings.{name}: {', '.join(unread)} not read among moving obstacles "
                f"(map {moving}); the settings {name} reads there: "
                f"{', '.join(PLANNERS[name].moving_settings) or 'none'}"
            )
    return Suite(
        str(data.get("name", Path(where).stem)),
        str(data.get("description", "")),
        tuple(seeds),
        tuple(dict.fromkeys(planners)),
        tuple(regimes),
        tuple(maps),
        where,
        report,
        settings,
    )


def _settings(tables: object, planners: Sequence[str], where: str) -> dict[str, dict[str, Any]]:
    """The ``[settings.NAME]`` tables: one per planner of the suite, each checked against the
    planner's settings (:func:`~qnav.planners.registry.planner_settings`)."""
    if not isinstance(tables, dict) or not all(isinstance(t, dict) for t in tables.values()):
        raise ArgumentError(f"{where}: settings must hold one table per planner, [settings.NAME]")
    out = {}
    for name, table in tables.items():
        if name not in planners:
            raise ArgumentError(f"{where}: settings.{name}: {name} is not one of the suite's planners")
        out[name] = planner_settings(name, table, f"{where}: settings.{name}")
    return out


def _regime(table: object, label: str) -> Regime:
    """One ``[[regimes]]`` table as a :class:`Regime`."""
    if not isinstance(table, dict) or "name" not in table:
        raise ArgumentError(f"{label}: needs a name")
    regime = Regime(**validate_section(Regime, table, label))
    if regime.kind not in REGIME_KINDS:
        raise ArgumentError(f"{label}: kind must be one of {', '.join(REGIME_KINDS)}")
    if (regime.kind == "model") != (regime.model is not None):
        raise ArgumentError(f"{label}: give model = ... exactly when kind = 'model'")
    if min(regime.episodes, regime.cycles, regime.maps, regime.epochs) < 1 or not 0 <= regime.density < 1:
        raise ArgumentError(f"{label}: episodes, cycles, epochs, maps must be >= 1 and density in [0, 1)")
    for key, most in MAX_REGIME.items():
        if getattr(regime, key) > most:
            raise ArgumentError(f"{label}: {key} {getattr(regime, key)} is more than the maximum of {most:,}")
    if regime.start_goal not in START_GOALS:
        raise ArgumentError(f"{label}: start_goal must be auto, fixed or random")
    parse_size(regime.size, label)
    if regime.preset is not None:
        from qnav.learn.presets import preset

        preset(regime.preset)  # an unknown name raises, listing the known ones
    return regime


def _sensing(known: object, radius: object, label: str) -> tuple[str | None, int | None]:
    """``known`` and ``sense_radius`` of a suite or a map entry, checked (``None``: unset)."""
    if known is not None and known not in KNOWN_MODES:
        raise ArgumentError(f"{label}: known must be one of {', '.join(KNOWN_MODES)}, not {known!r}")
    if radius is not None:
        if isinstance(radius, bool) or not isinstance(radius, int) or not 1 <= radius <= MAX_SENSE_RADIUS:
            raise ArgumentError(f"{label}: sense_radius must be a whole number in 1..{MAX_SENSE_RADIUS}")
        if known != "sensed":
            raise ArgumentError(f'{label}: sense_radius applies only with known = "sensed"')
    return known, radius  # type: ignore[return-value]


def _map(table: object, label: str, suite_sensing: tuple[str | None, int | None] = (None, None)) -> MapSpec:
    """One ``[[maps]]`` table as a :class:`MapSpec`; ``known`` and ``sense_radius`` default to
    the suite's (``suite_sensing``)."""
    if not isinstance(table, dict):
        raise ArgumentError(f"{label}: must be a table")
    nested = {k: table[k] for k in ("random", "obstacles") if k in table}
    entry = MapEntry(**validate_section(MapEntry, {k: v for k, v in table.items() if k not in nested}, label))
    if entry.known is not None or entry.sense_radius is not None:
        known, radius = _sensing(entry.known or suite_sensing[0], entry.sense_radius, label)
    else:
        known, radius = suite_sensing
    # A sensed entry's default label says so, so the same map known and sensed tell apart.
    tag = "-sensed" if known == "sensed" else ""
    extra_keys = {"known": known, "sense_radius": radius}
    if (entry.map is not None) + ("random" in nested) + (entry.generate is not None) != 1:
        raise ArgumentError(
            f'{label}: give exactly one of map = ..., random = {{size, density}} or generate = "KIND:WxH"'
        )
    limit_ok = entry.limit is None or 1 <= entry.limit <= MAX_SCEN_LINES
    if not 1 <= entry.pairs <= MAX_PAIRS or not limit_ok:
        raise ArgumentError(
            f"{label}: pairs must be in 1..{MAX_PAIRS} and limit in 1..{MAX_SCEN_LINES} (at most those)"
        )
    obstacles = _obstacles(nested.get("obstacles"), label)
    if "random" in nested:
        rnd = nested["random"]
        if not isinstance(rnd, dict) or "size" not in rnd:
            raise ArgumentError(f"{label}: random needs a size")
        field = RandomField(**validate_section(RandomField, rnd, f"{label}: random"))
        parse_size(field.size, label)
        name = f"random-{field.size}-{field.density:g}{tag}" if entry.label is None else entry.label
        return MapSpec(name, None, field.size, field.density, entry.pairs, obstacles=obstacles, **extra_keys)
    if entry.generate is not None:
        from qnav.world.generators.registry import parse_kind_spec

        kind, w, h, params = parse_kind_spec(entry.generate)
        extra = "".join(f"-{k}{v}" for k, v in sorted(params.items()))
        name = f"{kind}-{w}x{h}{extra}{tag}" if entry.label is None else entry.label
        return MapSpec(
            name, None, None, 0.2, entry.pairs, obstacles=obstacles, generate=entry.generate, **extra_keys
        )
    spec = str(entry.map)
    stem = spec.removeprefix("builtin:").rsplit("/", 1)[-1].rsplit(".", 1)[0]
    name = f"{stem}{tag}" if entry.label is None else entry.label
    return MapSpec(
        name, spec, None, 0.2, entry.pairs, entry.scen, entry.limit, entry.map_pair, obstacles, **extra_keys
    )


def _obstacles(value: Any, label: str) -> ObstacleSpec | None:
    """A map entry's ``obstacles = {...}`` table as an :class:`ObstacleSpec`."""
    if value is None:
        return None
    if not isinstance(value, dict):
        raise ArgumentError(f"{label}: obstacles must be a table like {{ count = 8, period = 4 }}")
    values = validate_section(ObstacleSpec, value, f"{label}: obstacles")
    try:
        return ObstacleSpec(**values)
    except ArgumentError as exc:
        raise ArgumentError(f"{label}: obstacles: {exc}") from None


def load_suite(name_or_path: str) -> Suite:
    """A shipped suite by name (:data:`SHIPPED`) or a suite file."""
    if name_or_path in SHIPPED:
        path = Path(str(resources.files("qnav") / "bench" / "suites" / f"{name_or_path}.toml"))
    else:
        path = Path(name_or_path)
        if not path.suffix:
            raise ArgumentError(
                f"--suite: {name_or_path!r} is neither a shipped suite ({', '.join(SHIPPED)}) "
                "nor a .toml file"
            )
    return parse_suite(read_text(path, error=ArgumentError), str(path))
