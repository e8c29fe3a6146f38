"""Every training configuration to and from plain dictionaries and TOML files, in one place.

A TOML file has up to five tables, each optional, whose keys are the fields of one dataclass:
``[state]`` :class:`~qnav.learn.state.StateConfig`, ``[reward]``
:class:`~qnav.learn.reward.RewardConfig` and ``[learning]``
:class:`~qnav.learn.qlearning.QLearningConfig` (together a
:class:`~qnav.learn.qlearning.TrainConfig`, the Q-learning's settings); ``[network]``
:class:`~qnav.learn.network.NetworkConfig` and ``[hybrid]``
:class:`~qnav.learn.hybrid_config.HybridConfig` (its fields but ``network``, which is the
``[network]`` table). A :class:`RunConfig` holds all five.

For example::

    [state]
    encoder = "paper"
    distance_edges = [1.5, 3, 6, 12, 24]

    [learning]
    episodes = 3000
    epsilon = 0.2

    [network]
    hidden = 12

    [hybrid]
    max_cycles = 10

Each table is checked by :func:`validate_section` against its dataclass's type hints, then by the
dataclass's own checks; every fault is a one-line :class:`~qnav.errors.ArgumentError` naming the
file, the table and the key.
"""

from __future__ import annotations

import dataclasses
import os
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from qnav.errors import ArgumentError, QnavError
from qnav.fileio.reading import load_toml, read_text
from qnav.learn.hybrid_config import HybridConfig
from qnav.learn.network import NetworkConfig
from qnav.learn.qlearning import QLearningConfig, TrainConfig
from qnav.learn.reward import RewardConfig
from qnav.learn.state import StateConfig

#: The tables of a configuration and their dataclasses, in file order.
SECTIONS: dict[str, type] = {
    "state": StateConfig,
    "reward": RewardConfig,
    "learning": QLearningConfig,
    "network": NetworkConfig,
    "hybrid": HybridConfig,
}
#: The tables of a :class:`~qnav.learn.qlearning.TrainConfig` (the Q-table's settings).
TRAIN_SECTIONS = ("state", "reward", "learning")


@dataclass(frozen=True)
class RunConfig:
    """Every setting of a training run: the Q-learning's (``train``) and the network stage's and
    hybrid cycles' (``hybrid``, whose ``network`` is the ``[network]`` table)."""

    train: TrainConfig = field(default_factory=TrainConfig)
    hybrid: HybridConfig = field(default_factory=HybridConfig)


# -- the schema --------------------------------------------------------------------------------


def validate_section(cls: type, values: Mapping[str, Any], where: str) -> dict[str, Any]:
    """The values of one TOML table for the dataclass ``cls``, checked and converted.

    ``where`` names the file and the table (``"train.toml: [learning]"``). Keys are the fields
    of ``cls`` whose type is not itself a dataclass (a nested dataclass has its own table).
    Each value must fit its field's type from :func:`typing.get_type_hints`: ``int``, ``float``,
    ``bool``, ``str``, ``tuple[float, ...]`` / ``tuple[int, ...]``, ``Literal[...]`` and
    ``X | None``. Lists become tuples and integers become floats for float fields.

    Raises:
        ArgumentError: a non-table, an unknown key or a value of the wrong type, in one line
            naming ``where`` and the key.
    """
    if not isinstance(values, Mapping):
        raise ArgumentError(f"{where} must be a table")
    hints = typing.get_type_hints(cls)
    keys = [f.name for f in dataclasses.fields(cls) if not dataclasses.is_dataclass(hints[f.name])]
    bad = sorted(set(values) - set(keys))
    if bad:
        raise ArgumentError(f"{where} has unknown key(s) {', '.join(bad)}; known: {', '.join(keys)}")
    return {key: _converted(value, hints[key], f"{where} {key}") for key, value in values.items()}


def _converted(value: Any, hint: Any, label: str) -> Any:
    """``value`` as the type ``hint``, else an :class:`ArgumentError` starting with ``label``."""
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        kinds = [a for a in args if a is not type(None)]
        if len(kinds) != 1:
            raise TypeError(f"{label}: the schema reads X | None unions only, not {hint}")
        return _converted(value, kinds[0], label)
    if origin is typing.Literal:
        if not any(value == a and type(value) is type(a) for a in args):
            raise ArgumentError(f"{label} must be one of {', '.join(map(repr, args))}, got {value!r}")
        return value
    if origin is tuple:
        item = args[0] if args else float
        if not isinstance(value, list | tuple) or not all(_fits(v, item) for v in value):
            what = "integers" if item is int else "numbers"
            raise ArgumentError(f"{label} must be a list of {what}, got {value!r}")
        return tuple(item(v) for v in value)
    if hint is bool:
        if not isinstance(value, bool):
            raise ArgumentError(f"{label} must be true or false, got {value!r}")
        return value
    if hint is int:
        if not _fits(value, int):
            raise ArgumentError(f"{label} must be an integer, got {value!r}")
        return value
    if hint is float:
        if not _fits(value, float):
            raise ArgumentError(f"{label} must be a number, got {value!r}")
        return float(value)
    if hint is str:
        if not isinstance(value, str):
            raise ArgumentError(f"{label} must be a string, got {value!r}")
        return value
    raise TypeError(f"{label}: the schema has no rule for the type {hint}")


def _fits(value: object, kind: type) -> bool:
    """True for an int (``kind`` int) or any number (``kind`` float); never for a bool."""
    allowed = int if kind is int else int | float
    return isinstance(value, allowed) and not isinstance(value, bool)


# -- dictionaries and files --------------------------------------------------------------------


def _plain(section: object) -> dict[str, Any]:
    """A section's JSON/TOML-ready values (tuples become lists; nested dataclasses left out)."""
    out = {}
    for f in dataclasses.fields(section):  # type: ignore[arg-type]
        value = getattr(section, f.name)
        if not dataclasses.is_dataclass(value):
            out[f.name] = list(value) if isinstance(value, tuple) else value
    return out


def config_to_dict(config: TrainConfig | RunConfig) -> dict[str, dict[str, Any]]:
    """A JSON/TOML-ready dictionary of ``config``: the three Q-learning tables of a
    :class:`TrainConfig`, or all five tables of a :class:`RunConfig`."""
    run = config if isinstance(config, RunConfig) else None
    train = run.train if run else config
    out = {name: _plain(getattr(train, name)) for name in TRAIN_SECTIONS}
    if run:
        out["network"] = _plain(run.hybrid.network)
        out["hybrid"] = _plain(run.hybrid)
    return out


def run_config_from_dict(
    data: Mapping[str, Any], where: str = "config", base: RunConfig | None = None
) -> RunConfig:
    """Build a :class:`RunConfig` from ``data``, starting from ``base`` (default: the defaults);
    an absent table keeps the base's values (so old model files read with the defaults).

    Unknown tables or keys and values of the wrong type raise :class:`ArgumentError` naming them.
    """
    if not isinstance(data, Mapping):
        raise ArgumentError(f"{where}: expected a table of {', '.join(f'[{s}]' for s in SECTIONS)}")
    base = base or RunConfig()
    unknown = sorted(set(data) - set(SECTIONS))
    if unknown:
        raise ArgumentError(f"{where}: unknown section(s) {', '.join(unknown)}; known: {', '.join(SECTIONS)}")
    current = {name: getattr(base.train, name) for name in TRAIN_SECTIONS}
    current |= {"network": base.hybrid.network, "hybrid": base.hybrid}
    parts = {}
    for name, cls in SECTIONS.items():
        changes = validate_section(cls, data.get(name, {}), f"{where}: [{name}]")
        if name == "hybrid":
            changes["network"] = parts["network"]
        try:
            parts[name] = dataclasses.replace(current[name], **changes)
        except QnavError as exc:
            raise ArgumentError(f"{where}: {exc}") from None
    train = TrainConfig(**{name: parts[name] for name in TRAIN_SECTIONS})
    return RunConfig(train, parts["hybrid"])


def config_from_dict(
    data: Mapping[str, Any], where: str = "config", base: TrainConfig | None = None
) -> TrainConfig:
    """The :class:`TrainConfig` of ``data`` (see :func:`run_config_from_dict`; a ``[network]``
    or ``[hybrid]`` table is checked too, and left out of the result)."""
    return run_config_from_dict(data, where, RunConfig(train=base or TrainConfig())).train


def load_run_config(path: str | os.PathLike[str], base: RunConfig | None = None) -> RunConfig:
    """Read a TOML configuration, all five tables (see the module docstring)."""
    data = load_toml(read_text(path, error=ArgumentError), str(path), ArgumentError)
    return run_config_from_dict(data, str(path), base)


def load_config(path: str | os.PathLike[str], base: TrainConfig | None = None) -> TrainConfig:
    """Read the Q-learning tables of a TOML configuration (see :func:`load_run_config`)."""
    return load_run_config(path, RunConfig(train=base or TrainConfig())).train
