"""Exception types. Every error a user can cause is a :class:`QnavError`.

The CLI prints ``str(error)`` on one line and exits with code 2, so each message names the
file or argument and the fault.
"""

from __future__ import annotations


class QnavError(Exception):
    """Base of every error qnav raises on bad input."""


class MapFormatError(QnavError):
    """A map file (or map description) is malformed, unreadable or absurd."""


class ScenarioError(QnavError):
    """A MovingAI ``.scen`` file is malformed or does not fit its map."""


class InvalidPose(QnavError):
    """A start, goal or pose lies outside the map or on a blocked cell."""


class ArgumentError(QnavError):
    """A command-line argument or function argument does not parse or is out of range."""


class ModelFileError(QnavError):
    """A saved model is truncated, foreign, of a newer format, or would be overwritten."""
