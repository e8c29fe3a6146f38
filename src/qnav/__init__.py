"""qnav: mobile-robot path planning that learns.

Q-learning over a 28-value local state under a supplied control policy (SCP), a small network
for the states the table never saw, and A* as the yardstick. See the README for the tour.

Importing the package loads only the errors and the world (maps), and registers the Gymnasium
environment ``qnav/GridNav-v0`` by name (an entry-point string: the environment module and numba load on
``gymnasium.make``), so ``gymnasium.make("qnav:qnav/GridNav-v0")`` works as Gymnasium documents.

Modules log to ``logging.getLogger(__name__)`` (stage starts and ends at INFO, details at DEBUG);
the package adds only a ``NullHandler`` to the ``qnav`` logger, so a program importing qnav
decides where the records go (the ``qnav`` command puts them on stderr: ``-v``, ``-vv``, ``-q``).
"""

from __future__ import annotations

import logging

from qnav import _register  # noqa: F401  (registers qnav/GridNav-v0 with Gymnasium on import)
from qnav._version import __version__
from qnav.errors import (
    ArgumentError,
    InvalidPose,
    MapFormatError,
    ModelFileError,
    QnavError,
    ScenarioError,
)
from qnav.world import Grid, load_map

logging.getLogger(__name__).addHandler(logging.NullHandler())

__all__ = [
    "ArgumentError",
    "Grid",
    "InvalidPose",
    "MapFormatError",
    "ModelFileError",
    "QnavError",
    "ScenarioError",
    "__version__",
    "load_map",
]
