"""The robot: a pose (cell + heading), the seven actions, the move rule, what it senses, and the
per-cell map arrays (static and live) that the compiled rules read.

The names below are loaded on first use (PEP 562), so that ``qnav.robot.headings`` and
``qnav.robot.actions`` can be imported (by the command line's parsers) without the compiled
move rule and numba behind it.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from qnav.robot.actions import ACTION_ROTATION, N_ACTIONS, Action
    from qnav.robot.headings import HEADING_DX, HEADING_DY, N_HEADINGS, Heading, heading_towards
    from qnav.robot.motion import (
        DIAGONAL_COST,
        Motion,
        Pose,
        StepOutcome,
        can_advance,
        path_length,
        path_turns,
        step,
        turn_actions,
        validate_path,
    )

__all__ = [
    "ACTION_ROTATION",
    "DIAGONAL_COST",
    "HEADING_DX",
    "HEADING_DY",
    "N_ACTIONS",
    "N_HEADINGS",
    "Action",
    "Heading",
    "Motion",
    "Pose",
    "StepOutcome",
    "can_advance",
    "heading_towards",
    "path_length",
    "path_turns",
    "step",
    "turn_actions",
    "validate_path",
]

_ACTIONS = ("ACTION_ROTATION", "N_ACTIONS", "Action")
_HEADINGS = ("HEADING_DX", "HEADING_DY", "N_HEADINGS", "Heading", "heading_towards")
#: Each public name and the module that defines it (the rest are the move rule's).
_HOME = {name: "qnav.robot.motion" for name in __all__} | dict.fromkeys(_ACTIONS, "qnav.robot.actions")
_HOME |= dict.fromkeys(_HEADINGS, "qnav.robot.headings")


def __getattr__(name: str) -> Any:
    home = _HOME.get(name)
    if home is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(home), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_HOME))
