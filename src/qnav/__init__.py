"""qnav: mobile-robot path planning that learns.

Q-learning over a 28-value local state under a supplied control policy (SCP), a small network
for the states the table never saw, and A* as the yardstick. See the README for the tour.

Importing the package loads only the errors and the world (maps); the Gymnasium environment
``qnav/GridNav-v0`` is registered by ``import qnav.env`` (or ``gymnasium.make("qnav.env:qnav/GridNav-v0")``,
which imports it), so that reading a map pulls in neither Gymnasium nor the compiled training loop.
"""

from __future__ import annotations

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
