"""A training run's settings from a preset, a TOML file and single choices, merged and checked once.

:class:`TrainSettings` holds what ``qnav train``'s flags say (each field is the flag of the same
name, ``--stop-rule`` as ``stop_rule``); :func:`build_run_config` turns it into the
:class:`~qnav.learn.config.RunConfig` the run uses, in this order:

1. the defaults, or the ``config`` file's tables (:func:`~qnav.learn.config.load_run_config`);
2. the stopping rule :data:`DEFAULT_STOP_RULE` when neither the file's ``[learning]`` nor the
   preset names one (the library's own default, for ``TrainConfig()``, stays ``dq``);
3. the ``preset``'s fields (:func:`~qnav.learn.presets.apply_preset`);
4. the single choices: ``network``, ``episodes``, ``start_goal``, ``stop_rule``, ``patience``,
   ``encoder``, ``known``, and with the pipeline ``cycles``.

Every fault is one :class:`~qnav.errors.ArgumentError` line naming the flag, or the file and key.
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass
from typing import Any, Literal

from qnav.errors import ArgumentError
from qnav.fileio.reading import load_toml, read_text
from qnav.learn.config import RunConfig, load_run_config
from qnav.learn.network import WIDE
from qnav.learn.presets import apply_preset, preset
from qnav.robot.known_modes import KNOWN_MODES

#: The stopping rule of a run when neither the preset nor the config file names one: of the
#: three rules it is the one that ends training on 32x32 MovingAI maps with random starts and
#: goals (docs/measurements.md). The library's default (``QLearningConfig()``) stays ``dq``.
DEFAULT_STOP_RULE = "states"
#: The largest episode cap accepted (``episodes``, or the config file's): the per-episode
#: statistics alone take about 70 bytes an episode, so this bounds them near 0.7 GB before
#: anything is allocated.
MAX_EPISODES = 10_000_000
#: The largest ``cycles`` accepted.
MAX_CYCLES = 10_000


@dataclass(frozen=True)
class TrainSettings:
    """What a training run is asked for, before merging: ``qnav train``'s flags of the same names.

    ``config`` is a TOML file (:mod:`qnav.learn.config`), ``preset`` a name of
    :data:`qnav.learn.presets.PRESETS`; ``None`` leaves a choice to the file, the preset or the
    defaults. ``hybrid`` runs the whole pipeline (networks and hybrid cycles; a preset may ask
    for it too: :attr:`pipeline`), ``cycles`` caps its cycles, ``network`` is ``paper``
    (the ``[network]`` table's net) or ``wide`` (28-64-7 by backprop). ``known`` is the map the
    reward's path-distance potential reads (``QLearningConfig.known``: ``full`` or ``sensed``).
    """

    config: str | os.PathLike[str] | None = None
    preset: str | None = None
    episodes: int | None = None
    stop_rule: str | None = None
    patience: int | None = None
    encoder: str | None = None
    start_goal: str | None = None
    hybrid: bool = False
    cycles: int | None = None
    network: Literal["paper", "wide"] = "paper"
    known: str | None = None

    @property
    def pipeline(self) -> bool:
        """Whether the run is the whole pipeline: ``hybrid``, or a preset whose model is the pipeline's."""
        return self.hybrid or (self.preset is not None and preset(self.preset).pipeline)


def build_run_config(settings: TrainSettings) -> RunConfig:
    """The :class:`RunConfig` of ``settings``, merged in the order of the module docstring.

    Raises:
        ArgumentError: an unreadable or malformed config file, an unknown preset, or a count out
            of range (``episodes``, ``patience`` or ``cycles`` below 1, or over its maximum),
            naming the flag or the file and key.
    """
    run = load_run_config(settings.config) if settings.config else RunConfig()
    config = run.train
    if not (_names_stop_rule(settings.config) or "stop_rule" in _preset_learning(settings.preset)):
        config = dataclasses.replace(
            config, learning=dataclasses.replace(config.learning, stop_rule=DEFAULT_STOP_RULE)
        )
    config, hybrid = apply_preset(settings.preset, config, run.hybrid)
    if settings.network == "wide":
        hybrid = dataclasses.replace(hybrid, network=WIDE)
    learning = config.learning
    if settings.episodes is not None:
        _at_least_one("--episodes", settings.episodes)
        learning = dataclasses.replace(learning, episodes=settings.episodes)
    if learning.episodes > MAX_EPISODES:
        where = "--episodes" if settings.episodes is not None else f"{settings.config}: [learning] episodes"
        raise ArgumentError(f"{where}: {learning.episodes} is more than the maximum of {MAX_EPISODES:,}")
    if settings.start_goal:
        learning = dataclasses.replace(learning, start_goal=settings.start_goal)
    if settings.stop_rule:
        learning = dataclasses.replace(learning, stop_rule=settings.stop_rule)
    if settings.patience is not None:
        _at_least_one("--patience", settings.patience)
        learning = dataclasses.replace(learning, patience=settings.patience)
    if settings.known is not None:
        if settings.known not in KNOWN_MODES:
            raise ArgumentError(f"--known: {settings.known!r} is not one of {', '.join(KNOWN_MODES)}")
        learning = dataclasses.replace(learning, known=settings.known)
    if learning.known == "sensed" and not config.reward.w_geodesic > 0:
        where = "--known" if settings.known is not None else f"{settings.config}: [learning] known"
        raise ArgumentError(
            f"{where}: sensed picks the map of the reward's path-distance potential, which is off "
            "here; use --preset general or set [reward] w_geodesic above 0"
        )
    state = dataclasses.replace(config.state, encoder=settings.encoder) if settings.encoder else config.state
    if settings.pipeline and settings.cycles is not None:
        if settings.cycles > MAX_CYCLES:
            raise ArgumentError(f"--cycles: {settings.cycles} is more than the maximum of {MAX_CYCLES:,}")
        _at_least_one("--cycles", settings.cycles)
        hybrid = dataclasses.replace(hybrid, max_cycles=settings.cycles)
    return RunConfig(dataclasses.replace(config, learning=learning, state=state), hybrid)


def _at_least_one(flag: str, value: int) -> None:
    if value < 1:
        raise ArgumentError(f"{flag}: {value} must be at least 1")


def _names_stop_rule(path: str | os.PathLike[str] | None) -> bool:
    """Whether the TOML file at ``path`` sets ``[learning] stop_rule``."""
    if not path:
        return False
    learning = load_toml(read_text(path, error=ArgumentError), str(path), ArgumentError).get("learning", {})
    return isinstance(learning, dict) and "stop_rule" in learning


def _preset_learning(name: str | None) -> dict[str, Any]:
    """The ``learning`` fields that preset ``name`` sets (none for ``None``)."""
    return dict(preset(name).learning) if name is not None else {}
