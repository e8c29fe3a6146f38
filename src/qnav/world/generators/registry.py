"""The map kinds qnav can generate, by name: one registry for training, suites and ``qnav generate``.

Every generator is ``fn(width, height, seed, **params) -> Grid`` and gives exactly ``width`` x
``height`` cells whose free cells form one 4-connected region (diagonal moves need both side
cells free, so 4-connectivity is what a robot can traverse), the same map for the same seed.
A spec string names a kind, a size and parameters: ``"rooms:64x64"``, ``"maze:48x48:corridor=2"``
(parameters after further colons, or comma-separated: ``"hall:64x64:density=0.1,style=shelves"``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from qnav.errors import ArgumentError
from qnav.world.generators.corridors import corridors
from qnav.world.generators.hall import DENSITY_RANGE, HALL_STYLES, hall
from qnav.world.generators.maze import fitted_maze
from qnav.world.generators.random_field import random_map
from qnav.world.generators.rooms import rooms
from qnav.world.grid import Grid

ParamValue = int | float | bool | str | None
Generator = Callable[..., Grid]


@dataclass(frozen=True)
class Param:
    """One parameter of a kind: its type, default (``None``: drawn from the seed or fitted to
    the size), inclusive numeric range or allowed words, and a few words of help."""

    type: type
    default: ParamValue
    help: str
    low: float | None = None
    high: float | None = None
    choices: tuple[str, ...] = ()

    def check(self, name: str, value: object, where: str) -> ParamValue:
        """``value`` (a Python value or the text of one) as this parameter's type, or
        :class:`ArgumentError` naming ``where`` and ``name``."""
        if value is None:
            if self.default is None:
                return None
            raise ArgumentError(f"{where}: {name} needs a value")
        if isinstance(value, str) and self.type is not str:
            value = _from_text(value, self.type, name, where)
        if self.type is bool:
            if not isinstance(value, bool | np.bool_):
                raise ArgumentError(f"{where}: {name} {value!r} must be true or false")
            return bool(value)
        if self.type is int:
            if isinstance(value, bool | np.bool_) or not isinstance(value, int | np.integer):
                raise ArgumentError(f"{where}: {name} {value!r} must be an integer")
            value = int(value)
        elif self.type is float:
            if isinstance(value, bool | np.bool_) or not isinstance(
                value, int | float | np.integer | np.floating
            ):
                raise ArgumentError(f"{where}: {name} {value!r} must be a number")
            value = float(value)
            if not math.isfinite(value):
                raise ArgumentError(f"{where}: {name} {value} must be finite")
        elif not isinstance(value, str):
            raise ArgumentError(f"{where}: {name} {value!r} must be a word")
        if self.choices and value not in self.choices:
            raise ArgumentError(f"{where}: {name} {value!r} is not one of {', '.join(self.choices)}")
        if (self.low is not None and value < self.low) or (self.high is not None and value > self.high):
            raise ArgumentError(f"{where}: {name} {value} must be in {self.low:g}..{self.high:g}")
        return value


def _from_text(text: str, kind: type, name: str, where: str) -> ParamValue:
    word = text.strip().lower()
    if kind is bool:
        if word in ("1", "true", "yes", "on"):
            return True
        if word in ("0", "false", "no", "off"):
            return False
        raise ArgumentError(f"{where}: {name} {text!r} must be true or false")
    try:
        return int(word) if kind is int else float(word)
    except ValueError:
        noun = "an integer" if kind is int else "a number"
        raise ArgumentError(f"{where}: {name} {text!r} must be {noun}") from None


@dataclass(frozen=True)
class MapKind:
    """A generator with its name, one line of description and its parameters."""

    name: str
    build: Generator
    description: str
    params: Mapping[str, Param] = field(default_factory=dict)

    @property
    def defaults(self) -> dict[str, ParamValue]:
        """Each parameter's default (``None``: drawn from the seed or fitted to the size)."""
        return {k: p.default for k, p in self.params.items()}


MAP_KINDS: dict[str, MapKind] = {
    kind.name: kind
    for kind in (
        MapKind(
            "random",
            random_map,
            "random obstacle field, cut to its largest free region",
            {"density": Param(float, 0.2, "share of cells blocked before the cut", 0.0, 0.9)},
        ),
        MapKind(
            "rooms",
            rooms,
            "office/house floor: rooms split recursively, 1-cell walls, 1-2 doors of 1-3 cells each",
            {
                "min_room": Param(int, 6, "smallest room side in cells", 3, 64),
                "max_room": Param(int, None, "rooms longer than this are split (default: fitted)", 3, 256),
                "border": Param(bool, True, "wall round the map"),
                "furniture": Param(float, 0.3, "share of rooms with one block of furniture", 0.0, 1.0),
            },
        ),
        MapKind(
            "maze",
            fitted_maze,
            "perfect maze of 1-4 cell corridors, braided by knocking down a share of walls",
            {
                "corridor": Param(int, None, "corridor width in cells (default: 1-3 from the seed)", 1, 4),
                "loops": Param(float, 0.0, "share of inner walls knocked down", 0.0, 1.0),
            },
        ),
        MapKind(
            "corridors",
            corridors,
            "building of long crossing corridors 1-3 cells wide with dead ends and side rooms",
            {
                "max_width": Param(int, 3, "widest corridor in cells", 1, 4),
                "side_rooms": Param(
                    float, 1.0, "how many side rooms are tried (1: one per 150 cells)", 0.0, 4.0
                ),
            },
        ),
        MapKind(
            "hall",
            hall,
            "open hall with sparse pillars, warehouse shelves or blocks (5-15% obstacles)",
            {
                "density": Param(
                    float,
                    None,
                    "obstacle share of the floor (default: 0.05-0.15 from the seed)",
                    *DENSITY_RANGE,
                ),
                "style": Param(
                    str, None, "pillars, shelves or blocks (default: from the seed)", choices=HALL_STYLES
                ),
                "border": Param(bool, True, "wall round the map"),
            },
        ),
    )
}


def kind_names() -> list[str]:
    """The names of the generated map kinds, in registry order."""
    return list(MAP_KINDS)


def map_kind(name: str) -> MapKind:
    """The kind called ``name``, or :class:`ArgumentError` listing the known ones."""
    if name not in MAP_KINDS:
        raise ArgumentError(f"unknown map kind {name!r}; known kinds: {', '.join(MAP_KINDS)}")
    return MAP_KINDS[name]


def check_params(kind: MapKind, params: Mapping[str, object], where: str) -> dict[str, ParamValue]:
    """``params`` checked and converted for ``kind`` (unknown names refused, listing the known)."""
    out: dict[str, ParamValue] = {}
    for name, value in params.items():
        if name not in kind.params:
            known = ", ".join(kind.params) or "none"
            raise ArgumentError(f"{where}: {kind.name} has no parameter {name!r}; its parameters: {known}")
        out[name] = kind.params[name].check(name, value, where)
    return out


def _fmt(value: ParamValue) -> str:
    if isinstance(value, bool):
        return "on" if value else "off"
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


def generate(kind: str, width: int, height: int, seed: int = 0, **params: object) -> Grid:
    """A ``width`` x ``height`` map of ``kind`` (see :data:`MAP_KINDS`) for ``seed`` (>= 0).

    Named ``KIND-WxH[-PARAMVALUE...]-sSEED`` (e.g. ``rooms-64x64-s3``,
    ``maze-48x48-corridor2-s0``), listing the parameters given that differ from the defaults.
    """
    entry = map_kind(kind)
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ArgumentError(f"{kind}: seed {seed!r} must be an integer >= 0")
    values = check_params(entry, params, kind)
    grid = entry.build(width, height, int(seed), **values)
    if grid.shape != (height, width):  # a generator bug, never the caller's
        raise AssertionError(f"{kind} made {grid.width}x{grid.height}, not {width}x{height}")
    tags = "".join(
        f"-{name}{_fmt(value)}"
        for name, value in sorted(values.items())
        if value is not None and value != entry.params[name].default
    )
    return Grid(grid.free, name=f"{kind}-{width}x{height}{tags}-s{seed}", source=grid.source)


def parse_size(text: str, where: str) -> tuple[int, int]:
    """``"64x48"`` as ``(64, 48)`` (width, height), or :class:`ArgumentError` naming ``where``."""
    parts = text.strip().lower().split("x")
    if len(parts) != 2 or not all(p.strip().isdigit() for p in parts):
        raise ArgumentError(f"{where}: size {text!r} must be WIDTHxHEIGHT, e.g. 64x64")
    width, height = int(parts[0]), int(parts[1])
    if width < 1 or height < 1:
        raise ArgumentError(f"{where}: size {text!r} must be at least 1x1")
    return width, height


def parse_kind_spec(spec: str) -> tuple[str, int, int, dict[str, ParamValue]]:
    """``"KIND:WxH[:k=v[,k=v]...]"`` as ``(kind, width, height, params)`` with the values
    converted to the parameters' types; errors name the spec."""
    where = f"map spec {spec!r}"
    parts = [p.strip() for p in spec.split(":")]
    if len(parts) < 2 or not parts[0]:
        raise ArgumentError(f"{where}: must be KIND:WxH[:name=value,...], e.g. rooms:64x64")
    if parts[0] not in MAP_KINDS:
        raise ArgumentError(f"{where}: unknown map kind {parts[0]!r}; known kinds: {', '.join(MAP_KINDS)}")
    entry = MAP_KINDS[parts[0]]
    width, height = parse_size(parts[1], where)
    raw: dict[str, str] = {}
    for item in (i.strip() for p in parts[2:] for i in p.split(",")):
        if not item:
            continue
        name, eq, value = item.partition("=")
        if not eq or not name.strip():
            raise ArgumentError(f"{where}: {item!r} must be name=value")
        if name.strip() in raw:
            raise ArgumentError(f"{where}: {name.strip()} is given twice")
        raw[name.strip()] = value
    return entry.name, width, height, check_params(entry, raw, where)


def generate_spec(spec: str, seed: int = 0) -> Grid:
    """The map a spec string describes (see :func:`parse_kind_spec`) for ``seed``."""
    kind, width, height, params = parse_kind_spec(spec)
    return generate(kind, width, height, seed, **params)
