"""The robot: a pose (cell + heading), the seven actions, the move rule, what it senses, and the
per-cell map arrays (static and live) that the compiled rules read."""

from __future__ import annotations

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
