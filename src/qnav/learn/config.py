"""Training configurations to and from plain dictionaries and TOML files.

A TOML file has up to three tables, each optional, whose keys are the fields of
:class:`~qnav.learn.state.StateConfig`, :class:`~qnav.learn.reward.RewardConfig` and
:class:`~qnav.learn.qlearning.QLearningConfig`::

    [state]
    encoder = "paper"
    distance_edges = [1.5, 3, 6, 12, 24]

    [reward]
    turn_cost = 0.5

    [learning]
    episodes = 3000
    epsilon = 0.2
"""

from __future__ import annotations

import dataclasses
import os
import tomllib
import typing
from collections.abc import Mapping
from typing import Any

from qnav.errors import ArgumentError, QnavError
from qnav.fileio import read_text
from qnav.learn.qlearning import QLearningConfig, TrainConfig
from qnav.learn.reward import RewardConfig
from qnav.learn.state import StateConfig

_SECTIONS: dict[str, type] = {"state": StateConfig, "reward": RewardConfig, "learning": QLearningConfig}


def config_to_dict(config: TrainConfig) -> dict[str, dict[str, Any]]:
    """A JSON/TOML-ready dictionary of ``config`` (tuples become lists)."""
    out = {}
    for name in _SECTIONS:
        section = dataclasses.asdict(getattr(config, name))
        out[name] = {k: list(v) if isinstance(v, tuple) else v for k, v in section.items()}
    return out


def config_from_dict(
    data: dict[str, Any], where: str = "config", base: TrainConfig | None = None
) -> TrainConfig:
    """Build a :class:`TrainConfig` from ``data``, starting from ``base`` (default: the defaults).

    Unknown sections or keys and values of the wrong type raise :class:`ArgumentError` naming them.
    """
    if not isinstance(data, dict):
        raise ArgumentError(f"{where}: expected a table of [state], [reward], [learning]")
    base = base or TrainConfig()
    unknown = sorted(set(data) - set(_SECTIONS))
    if unknown:
        raise ArgumentError(
            f"{where}: unknown section(s) {', '.join(unknown)}; known: {', '.join(_SECTIONS)}"
        )
    parts = {}
    for name, cls in _SECTIONS.items():
        current = getattr(base, name)
        values = data.get(name, {})
        if not isinstance(values, dict):
            raise ArgumentError(f"{where}: [{name}] must be a table")
        fields = {f.name: f for f in dataclasses.fields(cls)}
        bad = sorted(set(values) - set(fields))
        if bad:
            raise ArgumentError(
                f"{where}: [{name}] has unknown key(s) {', '.join(bad)}; known: {', '.join(fields)}"
            )
        changes = {
            key: _checked(value, str(fields[key].type), f"{where}: [{name}] {key}")
            for key, value in values.items()
        }
        try:
            parts[name] = dataclasses.replace(current, **changes)
        except QnavError as exc:
            raise ArgumentError(f"{where}: {exc}") from None
    return TrainConfig(**parts)


def load_config(path: str | os.PathLike[str], base: TrainConfig | None = None) -> TrainConfig:
    """Read a TOML training configuration (see the module docstring)."""
    text = read_text(path, error=ArgumentError)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ArgumentError(f"{path}: not valid TOML: {exc}") from None
    return config_from_dict(data, str(path), base)


def _checked(value: Any, annotation: str, label: str) -> Any:
    """``value`` if it fits the field's annotation (as written in the dataclass), else an error."""
    if value is None and annotation.endswith("| None"):
        return None
    if annotation.startswith("tuple"):
        if not isinstance(value, list | tuple) or not all(_is_number(v) for v in value):
            raise ArgumentError(f"{label} must be a list of numbers, got {value!r}")
        return tuple(float(v) for v in value)
    if annotation == "bool":
        if not isinstance(value, bool):
            raise ArgumentError(f"{label} must be true or false, got {value!r}")
        return value
    if annotation.startswith("int"):
        if not (isinstance(value, int) and not isinstance(value, bool)):
            raise ArgumentError(f"{label} must be an integer, got {value!r}")
        return value
    if annotation == "float":
        if not _is_number(value):
            raise ArgumentError(f"{label} must be a number, got {value!r}")
        return float(value)
    if not isinstance(value, str):
        raise ArgumentError(f"{label} must be a string, got {value!r}")
    return value


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def validate_section(cls: type, values: Mapping[str, Any], where: str) -> dict[str, Any]:
    """The values of one TOML table for the dataclass ``cls``, converted (lists to tuples, ints to
    floats for float fields); an unknown key or a value that does not fit its field's type
    (by :func:`typing.get_type_hints`) raises :class:`ArgumentError` naming ``where`` and the key.

    A minimal stand-in on the suite branch; the configuration schema's own version replaces it."""
    hints = typing.get_type_hints(cls)
    known = [f.name for f in dataclasses.fields(cls)]
    bad = sorted(set(values) - set(known))
    if bad:
        raise ArgumentError(f"{where}: unknown key(s) {', '.join(bad)}; known: {', '.join(known)}")
    return {key: _fits(value, hints[key], f"{where}: {key}") for key, value in values.items()}


def _fits(value: Any, hint: Any, label: str) -> Any:
    """``value`` converted to ``hint`` (a scalar type, ``X | None`` or ``tuple[X, ...]``)."""
    args = typing.get_args(hint)
    if type(None) in args:
        if value is None:
            return None
        rest = [a for a in args if a is not type(None)]
        return _fits(value, rest[0], label)
    if typing.get_origin(hint) is tuple:
        if not isinstance(value, list | tuple):
            raise ArgumentError(f"{label} must be a list, got {value!r}")
        return tuple(_fits(v, args[0], label) for v in value)
    if hint is bool:
        if not isinstance(value, bool):
            raise ArgumentError(f"{label} must be true or false, got {value!r}")
        return value
    if hint is int:
        if not (isinstance(value, int) and not isinstance(value, bool)):
            raise ArgumentError(f"{label} must be an integer, got {value!r}")
        return value
    if hint is float:
        if not _is_number(value):
            raise ArgumentError(f"{label} must be a number, got {value!r}")
        return float(value)
    if hint is str and not isinstance(value, str):
        raise ArgumentError(f"{label} must be a string, got {value!r}")
    return value
